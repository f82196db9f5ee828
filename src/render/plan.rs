//! The plan view of one grid of a result: the false-colour field drawn as the grid cells it
//! is, isolines at round values (marching squares, [`contour`]) with labels, the strip outlines
//! with ids and classes, the luminaires with their street-side mark, the observers, a scale
//! bar, the x/y arrows, a legend with unit, min, max and average, and a title with the area's
//! metrics. x runs to the right (along the road), y up (across), as in the result frame
//! (`calc::CONVENTIONS`).

use std::fmt::Write;

use crate::calc::{Evaluation, Grid};
use crate::render::colormap::{ColorMap, Scale};
use crate::render::contour;
use crate::render::svg::{self, esc, n, text};
use crate::scheme::{Direction, Scheme, StripKind, k_span};

/// A quantity that has a grid in a result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Road luminance L per observer, cd/m² (carriageways; EN 13201-3 §2).
    Luminance,
    /// Horizontal illuminance E_h, lx.
    Eh,
    /// Hemispherical illuminance E_hs, lx.
    Ehs,
    /// Semicylindrical illuminance E_sc, curved face towards +x / −x, lx.
    EscPosX,
    EscNegX,
    /// Vertical illuminance E_v on planes facing +x / −x, lx.
    EvPosX,
    EvNegX,
}

impl Quantity {
    pub const ALL: [Quantity; 7] = [
        Self::Luminance,
        Self::Eh,
        Self::Ehs,
        Self::EscPosX,
        Self::EscNegX,
        Self::EvPosX,
        Self::EvNegX,
    ];

    /// The name used in queries and file names.
    pub fn name(self) -> &'static str {
        match self {
            Self::Luminance => "luminance",
            Self::Eh => "eh",
            Self::Ehs => "ehs",
            Self::EscPosX => "esc_pos_x",
            Self::EscNegX => "esc_neg_x",
            Self::EvPosX => "ev_pos_x",
            Self::EvNegX => "ev_neg_x",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|q| q.name() == s)
    }

    /// Symbol as printed (plain text).
    pub fn symbol(self) -> &'static str {
        match self {
            Self::Luminance => "L",
            Self::Eh => "E_h",
            Self::Ehs => "E_hs",
            Self::EscPosX => "E_sc (+x)",
            Self::EscNegX => "E_sc (−x)",
            Self::EvPosX => "E_v (+x)",
            Self::EvNegX => "E_v (−x)",
        }
    }

    /// Long name for titles.
    pub fn title(self) -> &'static str {
        match self {
            Self::Luminance => "road luminance L",
            Self::Eh => "horizontal illuminance E_h",
            Self::Ehs => "hemispherical illuminance E_hs",
            Self::EscPosX => "semicylindrical illuminance E_sc, facing +x",
            Self::EscNegX => "semicylindrical illuminance E_sc, facing −x",
            Self::EvPosX => "vertical illuminance E_v, facing +x",
            Self::EvNegX => "vertical illuminance E_v, facing −x",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Self::Luminance => "cd/m²",
            _ => "lx",
        }
    }

    /// Unit in ASCII for CSV headers.
    pub fn unit_ascii(self) -> &'static str {
        match self {
            Self::Luminance => "cd_per_m2",
            _ => "lx",
        }
    }
}

/// Which picture: the grid of `quantity` on the strip `area` (observer index for luminance;
/// None = the observer with the lowest Uo), drawn with `colormap`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanSpec {
    pub area: String,
    pub quantity: Quantity,
    pub observer: Option<usize>,
    pub colormap: ColorMap,
}

/// Why a picture cannot be drawn; `param` names the request parameter at fault
/// (`area`, `quantity`, `observer`).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanError {
    pub param: &'static str,
    pub message: String,
}

impl PlanError {
    pub fn new(param: &'static str, message: impl Into<String>) -> Self {
        Self {
            param,
            message: message.into(),
        }
    }
}

/// A grid chosen from an evaluation, with its title and metric line.
#[derive(Debug, Clone)]
pub struct Selected<'a> {
    pub strip: usize,
    pub grid: &'a Grid,
    pub observer: Option<usize>,
    pub title: String,
    pub metrics: String,
}

/// Index of the strip named `id`.
pub fn strip_index(scheme: &Scheme, id: &str) -> Result<usize, PlanError> {
    scheme
        .strips
        .iter()
        .position(|s| s.id == id)
        .ok_or_else(|| {
            let ids: Vec<&str> = scheme.strips.iter().map(|s| s.id.as_str()).collect();
            PlanError::new(
                "area",
                format!(
                    "no strip `{id}` in the profile (strips: {})",
                    ids.join(", ")
                ),
            )
        })
}

/// The grid of `spec` in `ev`, or the parameter at fault.
pub fn select<'a>(
    scheme: &Scheme,
    ev: &'a Evaluation,
    spec: &PlanSpec,
) -> Result<Selected<'a>, PlanError> {
    let strip = strip_index(scheme, &spec.area)?;
    let st = &scheme.strips[strip];
    let class = st
        .class
        .as_deref()
        .map(|c| format!(" ({c})"))
        .unwrap_or_default();
    if spec.quantity != Quantity::Luminance && spec.observer.is_some() {
        return Err(PlanError::new(
            "observer",
            "an observer applies to the luminance only",
        ));
    }
    if spec.quantity == Quantity::Luminance {
        let cw = ev
            .carriageways
            .iter()
            .find(|c| c.strip == strip)
            .ok_or_else(|| {
                PlanError::new(
                    "area",
                    format!(
                        "`{}` is a {}: luminance is computed on carriageways only",
                        st.id,
                        kind_name(st.kind)
                    ),
                )
            })?;
        let o = match spec.observer {
            Some(o) if o < cw.observers.len() => o,
            Some(o) => {
                return Err(PlanError::new(
                    "observer",
                    format!(
                        "observer {o} does not exist: `{}` has {} observers (0–{})",
                        st.id,
                        cw.observers.len(),
                        cw.observers.len().saturating_sub(1)
                    ),
                ));
            }
            None => cw.worst.uo_observer,
        };
        let Some(ob) = cw.observers.get(o) else {
            return Err(PlanError::new(
                "area",
                format!("`{}` has no observers", st.id),
            ));
        };
        let m = &ob.metrics;
        let mut line = format!(
            "Lav = {} cd/m², Uo = {:.2}, Ul = {}",
            fmt_sig(m.lav),
            m.uo,
            m.ul.map(|u| format!("{u:.2}"))
                .unwrap_or_else(|| "–".into())
        );
        if let Some(ti) = ob.ti.as_ref().and_then(|t| t.ti) {
            let _ = write!(line, ", TI = {ti:.1} %");
        }
        let _ = write!(line, "  (maintained, observer {o})");
        return Ok(Selected {
            strip,
            grid: &ob.grid,
            observer: Some(o),
            title: format!(
                "{}{class}: {}, observer {o}",
                st.id,
                Quantity::Luminance.title()
            ),
            metrics: line,
        });
    }
    let si =
        ev.strips.iter().find(|s| s.strip == strip).ok_or_else(|| {
            PlanError::new("area", format!("`{}` has no illuminance grid", st.id))
        })?;
    let g = &si.grids;
    let m = &si.metrics;
    let (grid, metrics) = match spec.quantity {
        Quantity::Eh => (
            &g.eh,
            format!(
                "Eav = {} lx, Emin = {} lx, Emax = {} lx, Uo = {:.2}",
                fmt_sig(m.eav),
                fmt_sig(m.emin),
                fmt_sig(m.emax),
                m.uo
            ),
        ),
        Quantity::Ehs => (
            &g.ehs,
            format!(
                "E_hs,av = {} lx, E_hs,min = {} lx, Uo = {:.2}",
                fmt_sig(m.ehs_av),
                fmt_sig(m.ehs_min),
                m.ehs_uo
            ),
        ),
        Quantity::EscPosX => (
            &g.esc_facing_pos_x,
            format!("E_sc,min = {} lx", fmt_sig(m.esc_min_facing_pos_x)),
        ),
        Quantity::EscNegX => (
            &g.esc_facing_neg_x,
            format!("E_sc,min = {} lx", fmt_sig(m.esc_min_facing_neg_x)),
        ),
        Quantity::EvPosX => (
            &g.ev_facing_pos_x,
            format!("E_v,min = {} lx", fmt_sig(m.ev_min_facing_pos_x)),
        ),
        Quantity::EvNegX => (
            &g.ev_facing_neg_x,
            format!("E_v,min = {} lx", fmt_sig(m.ev_min_facing_neg_x)),
        ),
        Quantity::Luminance => unreachable!("handled above"),
    };
    Ok(Selected {
        strip,
        grid,
        observer: None,
        title: format!("{}{class}: {}", st.id, spec.quantity.title()),
        metrics: format!("{metrics}  (maintained)"),
    })
}

/// Points of the grid `spec` asks for, predicted from the scheme before any evaluation
/// (N × points across: luminance points of the lanes, or the strip's illuminance points,
/// STANDARDS.md §4.2); refused over [`crate::render::MAX_PLAN_POINTS`] naming `area`.
pub fn check_size(scheme: &Scheme, spec: &PlanSpec) -> Result<(), PlanError> {
    let strip = strip_index(scheme, &spec.area)?;
    let st = &scheme.strips[strip];
    let across = if spec.quantity == Quantity::Luminance {
        crate::calc::luminance_points_across(st, &scheme.rules).len()
    } else {
        crate::scheme::illuminance_n_across(st.width(), &scheme.rules)
    };
    let pts = scheme.field.n.saturating_mul(across);
    if pts > crate::render::MAX_PLAN_POINTS {
        return Err(PlanError::new(
            "area",
            format!(
                "the grid of `{}` has {pts} points, more than the {} a picture draws",
                st.id,
                crate::render::MAX_PLAN_POINTS
            ),
        ));
    }
    Ok(())
}

/// Three significant digits at least, two decimals at most below 100.
pub fn fmt_sig(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

pub fn kind_name(k: StripKind) -> &'static str {
    match k {
        StripKind::Carriageway => "carriageway",
        StripKind::Footway => "footway",
        StripKind::CycleTrack => "cycle track",
        StripKind::Median => "median",
        StripKind::Verge => "verge",
        StripKind::ParkingLane => "parking lane",
    }
}

/// Where the plan's metres land in the drawing: px = left + (x − x0)·s, py = top + (y1 − y)·s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// px per m.
    pub s: f64,
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
    pub left: f64,
    pub top: f64,
    pub width: f64,
    pub height: f64,
}

impl Layout {
    pub fn px(&self, x: f64, y: f64) -> (f64, f64) {
        (
            self.left + (x - self.x0) * self.s,
            self.top + (self.y1 - y) * self.s,
        )
    }
    fn plan_w(&self) -> f64 {
        (self.x1 - self.x0) * self.s
    }
    fn plan_h(&self) -> f64 {
        (self.y1 - self.y0) * self.s
    }
}

const LEFT: f64 = 120.0;
const RIGHT: f64 = 200.0;
const TOP: f64 = 58.0;
const BOTTOM: f64 = 120.0;
const PLAN_W: f64 = 860.0;
const PLAN_H_MAX: f64 = 420.0;

/// The layout of the plan of `scheme` (the whole cross-section, the field ± 5 %).
pub fn layout(scheme: &Scheme) -> Layout {
    let f = &scheme.field;
    let pad = 0.05 * f.length;
    let (x0, x1) = (f.x0 - pad, f.x1() + pad);
    let mut y0 = scheme.strips.first().map(|s| s.y0).unwrap_or(0.0);
    let mut y1 = scheme.strips.last().map(|s| s.y1).unwrap_or(1.0);
    for r in &scheme.rows {
        y0 = y0.min(r.spec.y_m - 0.5);
        y1 = y1.max(r.spec.y_m + 0.5);
    }
    let s = (PLAN_W / (x1 - x0)).min(PLAN_H_MAX / (y1 - y0).max(1e-9));
    let (w, h) = ((x1 - x0) * s, (y1 - y0) * s);
    Layout {
        s,
        x0,
        x1,
        y0,
        y1,
        left: LEFT,
        top: TOP,
        width: LEFT + w.max(PLAN_W * 0.6) + RIGHT,
        height: TOP + h + BOTTOM,
    }
}

/// Cell edges around grid points: mid-way between neighbours, half a spacing beyond the ends.
pub fn cell_edges(c: &[f64]) -> Vec<f64> {
    let k = c.len();
    let mut e = Vec::with_capacity(k + 1);
    if k == 0 {
        return e;
    }
    if k == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    e.push(c[0] - (c[1] - c[0]) / 2.0);
    for w in c.windows(2) {
        e.push((w[0] + w[1]) / 2.0);
    }
    e.push(c[k - 1] + (c[k - 1] - c[k - 2]) / 2.0);
    e
}

/// The scale of a grid: min..max of its values, about 8 round levels.
pub fn scale_of(grid: &Grid, map: ColorMap) -> Scale {
    let (lo, hi) = (grid.min(), grid.max());
    Scale::new(map, lo, hi, 8.0)
}

/// The plan SVG of `spec`.
pub fn plan_svg(scheme: &Scheme, ev: &Evaluation, spec: &PlanSpec) -> Result<String, PlanError> {
    let sel = select(scheme, ev, spec)?;
    let pts = sel.grid.values.len();
    if pts > crate::render::MAX_PLAN_POINTS {
        return Err(PlanError::new(
            "area",
            format!(
                "the grid has {pts} points, more than the {} a picture draws",
                crate::render::MAX_PLAN_POINTS
            ),
        ));
    }
    let l = layout(scheme);
    let scale = scale_of(sel.grid, spec.colormap);
    let mut o = String::with_capacity(64 * pts + 8192);
    svg::open(&mut o, l.width, l.height);
    o.push_str("<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>");
    title(&mut o, &l, &sel);
    strips_background(&mut o, scheme, &l);
    cells(&mut o, sel.grid, &l, &scale);
    isolines(&mut o, sel.grid, &l, &scale);
    strip_outlines(&mut o, scheme, &l);
    luminaires(&mut o, scheme, ev, &l);
    observers(&mut o, scheme, ev, &l, sel.strip, sel.observer);
    scale_bar(&mut o, &l);
    arrows(&mut o, &l);
    legend(&mut o, &l, &scale, sel.grid, spec.quantity);
    o.push_str("</svg>");
    Ok(o)
}

fn title(o: &mut String, l: &Layout, sel: &Selected<'_>) {
    let _ = write!(
        o,
        "<text x=\"{}\" y=\"22\" font-size=\"15\" font-weight=\"bold\">{}</text>",
        n(l.left),
        esc(&sel.title)
    );
    text(o, l.left, 42.0, 12.5, "start", &sel.metrics);
}

fn strips_background(o: &mut String, scheme: &Scheme, l: &Layout) {
    for st in &scheme.strips {
        let (x, y) = l.px(l.x0, st.y1);
        let fill = match st.kind {
            StripKind::Carriageway => "#d9d9d9",
            StripKind::Median | StripKind::Verge => "#e4eadc",
            _ => "#ececec",
        };
        let _ = write!(
            o,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{fill}\"/>",
            n(x),
            n(y),
            n(l.plan_w()),
            n(st.width() * l.s)
        );
    }
}

fn cells(o: &mut String, g: &Grid, l: &Layout, scale: &Scale) {
    let ex = cell_edges(&g.x);
    let ey = cell_edges(&g.y);
    o.push_str("<g id=\"cells\" shape-rendering=\"crispEdges\">");
    for i in 0..g.x.len() {
        for j in 0..g.y.len() {
            let (px0, py1) = l.px(ex[i], ey[j + 1]);
            let (px1, py0) = l.px(ex[i + 1], ey[j]);
            let _ = write!(
                o,
                "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
                n(px0),
                n(py1),
                n(px1 - px0 + 0.02),
                n(py0 - py1 + 0.02),
                scale.hex(g.at(i, j))
            );
        }
    }
    o.push_str("</g>");
}

/// Label boxes already placed (px), to keep labels apart.
struct Placed(Vec<[f64; 4]>);

impl Placed {
    fn free(&self, b: [f64; 4]) -> bool {
        self.0
            .iter()
            .all(|a| b[0] > a[2] || b[2] < a[0] || b[1] > a[3] || b[3] < a[1])
    }
}

fn isolines(o: &mut String, g: &Grid, l: &Layout, scale: &Scale) {
    let mut placed = Placed(Vec::new());
    o.push_str("<g id=\"isolines\" fill=\"none\">");
    for &level in &scale.levels {
        let lines = contour::isolines(g, level);
        if lines.is_empty() {
            continue;
        }
        let label = svg::label_fixed(level, scale.step);
        let mut d = String::new();
        for line in &lines {
            for (k, p) in line.iter().enumerate() {
                let (x, y) = l.px(p[0], p[1]);
                let _ = write!(d, "{}{} {}", if k == 0 { "M" } else { "L" }, n(x), n(y));
            }
        }
        let _ = write!(
            o,
            "<path id=\"iso-{label}\" d=\"{d}\" stroke=\"#111111\" stroke-opacity=\"0.8\" \
             stroke-width=\"1.1\"/>"
        );
        for line in &lines {
            label_line(o, l, line, &label, &mut placed);
        }
    }
    o.push_str("</g>");
}

/// One label on a polyline long enough to carry it, at the first free spot of its middle,
/// quarter and three-quarter points; a white halo keeps it readable on any colour.
fn label_line(
    o: &mut String,
    l: &Layout,
    line: &contour::Polyline,
    label: &str,
    placed: &mut Placed,
) {
    let len_px = contour::length(line) * l.s;
    let w = 7.0 * label.len() as f64 + 6.0;
    if len_px < w * 2.5 {
        return;
    }
    for frac in [0.5, 0.3, 0.7, 0.15, 0.85] {
        let (x, y) = point_at(line, frac);
        let (px, py) = l.px(x, y);
        let b = [px - w / 2.0, py - 7.0, px + w / 2.0, py + 7.0];
        if placed.free(b) {
            placed.0.push(b);
            let _ = write!(
                o,
                "<text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"middle\" \
                 dominant-baseline=\"central\" fill=\"#111111\" stroke=\"#ffffff\" \
                 stroke-width=\"3\" paint-order=\"stroke\">{}</text>",
                n(px),
                n(py),
                esc(label)
            );
            return;
        }
    }
}

fn point_at(line: &contour::Polyline, frac: f64) -> (f64, f64) {
    let total = contour::length(line);
    let mut want = total * frac;
    for w in line.windows(2) {
        let seg = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
        if want <= seg && seg > 0.0 {
            let t = want / seg;
            return (
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            );
        }
        want -= seg;
    }
    let p = line.last().copied().unwrap_or([0.0, 0.0]);
    (p[0], p[1])
}

fn strip_outlines(o: &mut String, scheme: &Scheme, l: &Layout) {
    o.push_str("<g id=\"strips\">");
    for st in &scheme.strips {
        let (x, y) = l.px(l.x0, st.y1);
        let _ = write!(
            o,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#333333\" \
             stroke-width=\"1\"/>",
            n(x),
            n(y),
            n(l.plan_w()),
            n(st.width() * l.s)
        );
        if st.kind == StripKind::Carriageway {
            for j in 1..st.lanes {
                let yy = st.y0 + j as f64 * st.lane_width();
                let (a, b) = l.px(l.x0, yy);
                let _ = write!(
                    o,
                    "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#ffffff\" \
                     stroke-width=\"1.5\" stroke-dasharray=\"12 9\" stroke-opacity=\"0.8\"/>",
                    n(a),
                    n(b),
                    n(a + l.plan_w()),
                    n(b)
                );
            }
        }
        let (_, cy) = l.px(l.x0, (st.y0 + st.y1) / 2.0);
        let lx = l.left + l.plan_w() + 52.0;
        let class = st.class.as_deref().unwrap_or("no class");
        let two = st.width() * l.s >= 26.0;
        let dy = if two { -1.0 } else { 4.0 };
        text(o, lx, cy + dy, 11.0, "start", &st.id);
        if two {
            text(
                o,
                lx,
                cy + 12.0,
                10.0,
                "start",
                &format!(
                    "{} · {class} · {} m",
                    kind_name(st.kind),
                    svg::n(st.width())
                ),
            );
        }
    }
    o.push_str("</g>");
}

fn luminaires(o: &mut String, scheme: &Scheme, ev: &Evaluation, l: &Layout) {
    o.push_str("<g id=\"luminaires\">");
    for (r, used) in scheme.rows.iter().zip(&ev.rows) {
        let (k0, k1) = k_span(&r.spec, l.x0, l.x1);
        if k1 < k0 || k1 - k0 > 400 {
            continue;
        }
        let a = used.street_side_azimuth_deg.to_radians();
        for k in k0..=k1 {
            let x = r.spec.x_offset_m + k as f64 * r.spec.spacing_m;
            let (px, py) = l.px(x, r.spec.y_m);
            let (qx, qy) = (px + 14.0 * a.cos(), py - 14.0 * a.sin());
            let _ = write!(
                o,
                "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#000000\" stroke-width=\"2\"/>\
                 <circle cx=\"{}\" cy=\"{}\" r=\"5\" fill=\"#ffdd33\" stroke=\"#000000\" stroke-width=\"1.2\"/>",
                n(px),
                n(py),
                n(qx),
                n(qy),
                n(px),
                n(py)
            );
        }
    }
    o.push_str("</g>");
}

fn observers(
    o: &mut String,
    scheme: &Scheme,
    ev: &Evaluation,
    l: &Layout,
    strip: usize,
    chosen: Option<usize>,
) {
    let Some(cw) = ev.carriageways.iter().find(|c| c.strip == strip) else {
        return;
    };
    let _ = scheme;
    o.push_str("<g id=\"observers\">");
    for (k, ob) in cw.observers.iter().enumerate() {
        let obs = &ob.observer;
        let (_, py) = l.px(l.x0, obs.y);
        let pos = obs.direction == Direction::PosX;
        let edge = if pos {
            l.left - 8.0
        } else {
            l.left + l.plan_w() + 8.0
        };
        let s = if pos { 1.0 } else { -1.0 };
        let fill = if chosen == Some(k) {
            "#d62728"
        } else {
            "#555555"
        };
        let _ = write!(
            o,
            "<path d=\"M{} {} L{} {} L{} {} Z\" fill=\"{fill}\"/>",
            n(edge),
            n(py),
            n(edge - s * 14.0),
            n(py - 6.0),
            n(edge - s * 14.0),
            n(py + 6.0)
        );
        let label = format!("obs {k}, x = {} m", svg::n(obs.x));
        let anchor = if pos { "end" } else { "start" };
        text(
            o,
            edge - s * 18.0,
            py + 4.0,
            10.0,
            anchor,
            if pos { &label } else { "" },
        );
        if !pos {
            text(o, edge + 2.0, py - 8.0, 9.0, "start", &format!("obs {k}"));
        }
    }
    o.push_str("</g>");
}

fn scale_bar(o: &mut String, l: &Layout) {
    let span = l.x1 - l.x0;
    let len = svg::nice_step(span, 4.0);
    let y = l.top + l.plan_h() + 28.0;
    let x = l.left;
    let w = len * l.s;
    let _ = write!(
        o,
        "<g id=\"scale-bar\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"5\" fill=\"#000000\"/>\
         <rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"5\" fill=\"#ffffff\" stroke=\"#000000\"/>",
        n(x),
        n(y),
        n(w / 2.0),
        n(x + w / 2.0),
        n(y),
        n(w / 2.0)
    );
    text(o, x, y + 18.0, 10.0, "middle", "0");
    text(
        o,
        x + w,
        y + 18.0,
        10.0,
        "middle",
        &format!("{} m", svg::n(len)),
    );
    text(
        o,
        x + w + 30.0,
        y + 6.0,
        10.0,
        "start",
        &format!("scale 1 : {:.0} at 96 dpi", 1.0 / (l.s * 0.0254 / 96.0)),
    );
    o.push_str("</g>");
}

fn arrows(o: &mut String, l: &Layout) {
    let x = l.left + l.plan_w() + 60.0;
    let y = l.top + l.plan_h() + 50.0;
    let _ = write!(
        o,
        "<g id=\"axes\" stroke=\"#000000\" stroke-width=\"1.5\" fill=\"#000000\">\
         <line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\"/><path d=\"M{2} {3} L{4} {1} L{2} {5} Z\"/>\
         <line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{6}\"/><path d=\"M{7} {6} L{0} {8} L{9} {6} Z\"/></g>",
        n(x),
        n(y),
        n(x + 36.0),
        n(y - 4.0),
        n(x + 44.0),
        n(y + 4.0),
        n(y - 36.0),
        n(x - 4.0),
        n(y - 44.0),
        n(x + 4.0),
    );
    text(o, x + 50.0, y + 4.0, 11.0, "start", "x");
    text(o, x + 8.0, y - 38.0, 11.0, "start", "y");
}

fn legend(o: &mut String, l: &Layout, scale: &Scale, g: &Grid, q: Quantity) {
    let x0 = l.left;
    let w = (l.plan_w() * 0.6).clamp(280.0, 520.0);
    let y = l.top + l.plan_h() + 76.0;
    let h = 14.0;
    o.push_str("<g id=\"legend\" shape-rendering=\"crispEdges\">");
    let steps = 120;
    for k in 0..steps {
        let v = scale.lo + (scale.hi - scale.lo) * (k as f64 + 0.5) / steps as f64;
        let _ = write!(
            o,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
            n(x0 + w * k as f64 / steps as f64),
            n(y),
            n(w / steps as f64 + 0.05),
            n(h),
            scale.hex(v)
        );
    }
    let _ = write!(
        o,
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#000000\"/>",
        n(x0),
        n(y),
        n(w),
        n(h)
    );
    let dec = svg::decimals_of(scale.step);
    let every = ((scale.levels.len() as f64 * 42.0 / w).ceil() as usize).max(1);
    for (k, &lv) in scale.levels.iter().enumerate() {
        let px = x0 + w * scale.t(lv);
        let _ = write!(
            o,
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#000000\"/>",
            n(px),
            n(y + h),
            n(px),
            n(y + h + 4.0)
        );
        if k % every == 0 {
            text(o, px, y + h + 15.0, 10.0, "middle", &format!("{lv:.dec$}"));
        }
    }
    o.push_str("</g>");
    let mean = g.mean();
    text(
        o,
        x0,
        y - 6.0,
        11.0,
        "start",
        &format!(
            "{} ({})   min {}   max {}   mean {}   isolines every {} {}   colour map {}",
            q.symbol(),
            q.unit(),
            fmt_sig(scale.lo),
            fmt_sig(scale.hi),
            fmt_sig(mean),
            svg::label(scale.step, 3),
            q.unit(),
            scale.map.name()
        ),
    );
}
