//! The report of one evaluated scheme, as a list of blocks (headings, paragraphs, tables,
//! pictures) rendered twice: as one self-contained HTML page (inline SVG and CSS, A4 print
//! rules) and as A4 SVG pages that [`raster::pdf`] turns into a PDF. Every number printed is
//! read from the engine structs the JSON result is made of (`Evaluation`, `AreaCompliance`,
//! `EnergyReport`), formatted by [`value`]; nothing is recomputed here.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::calc::{Control, Evaluation};
use crate::compliance::{AreaCompliance, EnergyReport};
use crate::render::plan::{self, PlanSpec, Quantity, fmt_sig, kind_name};
use crate::render::raster::{self, RasterError};
use crate::render::svg::{self, esc, n, text};
use crate::render::{ColorMap, polar, view};
use crate::scheme::{Scheme, StripKind};

/// What a report shows.
pub struct ReportInput<'a> {
    pub name: Option<&'a str>,
    pub scheme: &'a Scheme,
    pub ev: &'a Evaluation,
    pub compliance: &'a [AreaCompliance],
    pub energy: Option<&'a EnergyReport>,
    pub luminaires_per_pole: f64,
    /// The result's warnings, as the JSON result lists them.
    pub warnings: &'a [String],
    pub version: &'a str,
}

/// One piece of the report.
#[derive(Debug, Clone)]
pub enum Block {
    Title(String),
    Heading(String),
    Para(String),
    /// Header row and rows; a cell starting with `PASS`/`FAIL` is coloured.
    Table(Vec<String>, Vec<Vec<String>>),
    /// An SVG drawing with its size in user units.
    Picture(String, f64, f64),
    PageBreak,
}

/// A value as the report prints it: 2 decimals below 10, 1 below 100, none above (the same
/// rule as the plan titles, [`plan::fmt_sig`]).
pub fn value(v: f64) -> String {
    fmt_sig(v)
}

fn size_of(svg: &str) -> (f64, f64) {
    let get = |k: &str| -> f64 {
        svg.find(&format!(" {k}=\""))
            .and_then(|i| {
                let s = &svg[i + k.len() + 3..];
                s.split('"').next().and_then(|v| v.parse().ok())
            })
            .unwrap_or(100.0)
    };
    (get("width"), get("height"))
}

fn picture(svg: String) -> Block {
    let (w, h) = size_of(&svg);
    Block::Picture(svg, w, h)
}

/// The blocks of the report (observer views are computed here; `control` can stop them).
pub fn blocks(r: &ReportInput<'_>, control: &Control<'_>) -> Option<Vec<Block>> {
    let mut b = Vec::new();
    let title = r.name.unwrap_or("Road lighting scheme");
    b.push(Block::Title(title.to_string()));
    b.push(Block::Para(format!(
        "roadlux {} — EN 13201-3 calculation, EN 13201-2 compliance, EN 13201-5 energy indicators. \
         All values maintained unless stated; lengths in m, luminance in cd/m², illuminance in lx.",
        r.version
    )));
    summary(&mut b, r);
    b.push(Block::Heading("Cross-section".into()));
    b.push(picture(cross_section_svg(r.scheme)));
    luminaire_table(&mut b, r);
    photometry(&mut b, r);
    for a in r.compliance {
        area(&mut b, r, a, control)?;
    }
    energy(&mut b, r);
    b.push(Block::Heading("Conventions".into()));
    b.push(Block::Para(r.ev.conventions.to_string()));
    let ru = &r.ev.rules;
    b.push(Block::Para(format!(
        "Field from x = {} m, length {} m, N = {} points along (D = {} m); I-table interpolation {}; \
         r-table beyond its range: {}; I-table beyond: {}; TI observer step {} m over {} positions.",
        n(ru.field_x0),
        n(ru.field_length_m),
        ru.n,
        n(ru.d_m),
        ru.i_table_interpolation,
        ru.r_table_beyond,
        ru.i_table_beyond,
        n(ru.ti_step_m),
        ru.ti_positions
    )));
    b.push(Block::Heading("Warnings".into()));
    if r.warnings.is_empty() {
        b.push(Block::Para("None.".into()));
    }
    for w in r.warnings {
        b.push(Block::Para(format!("• {w}")));
    }
    Some(b)
}

fn summary(b: &mut Vec<Block>, r: &ReportInput<'_>) {
    b.push(Block::Heading("Result per area".into()));
    let rows = r
        .compliance
        .iter()
        .map(|a| {
            let c = &a.check;
            let fails: Vec<&str> = c
                .criteria
                .iter()
                .filter(|k| k.counts && !k.pass)
                .map(|k| k.criterion)
                .collect();
            vec![
                a.strip_id.clone(),
                kind_name(r.scheme.strips[a.strip].kind).to_string(),
                format!("{} {}", c.standard_id, c.class),
                if c.pass {
                    "PASS".to_string()
                } else {
                    format!("FAIL ({})", fails.join(", "))
                },
            ]
        })
        .collect();
    b.push(Block::Table(
        vec![
            "area".into(),
            "kind".into(),
            "class".into(),
            "result".into(),
        ],
        rows,
    ));
}

fn luminaire_table(b: &mut Vec<Block>, r: &ReportInput<'_>) {
    b.push(Block::Heading("Luminaires".into()));
    let head = [
        "row",
        "photometry",
        "y",
        "x₀",
        "spacing",
        "height",
        "tilt",
        "rotation",
        "MF",
        "fΦ",
        "power",
    ]
    .map(String::from)
    .to_vec();
    let rows =
        r.ev.rows
            .iter()
            .zip(&r.scheme.rows)
            .map(|(u, row)| {
                vec![
                    u.origin.clone(),
                    u.photometry.clone(),
                    format!("{} m", n(u.y_m)),
                    format!("{} m", n(u.x_offset_m)),
                    format!("{} m", n(u.spacing_m)),
                    format!("{} m", n(u.height_m)),
                    format!("{}°", n(row.spec.tilt_deg)),
                    format!("{}°", n(u.rotation_deg)),
                    format!("{}", n(u.maintenance_factor)),
                    format!("{}", n(u.flux_factor)),
                    format!("{} W", n(u.power_w)),
                ]
            })
            .collect();
    b.push(Block::Table(head, rows));
    b.push(Block::Para(
        "y: light centre across the road from the first strip's outer edge; x₀: position of \
         luminaire 0 along the road; tilt raises the street side; rotation: azimuth of the \
         file's C0 from +x; MF maintenance factor; fΦ flux factor."
            .into(),
    ));
}

fn photometry(b: &mut Vec<Block>, r: &ReportInput<'_>) {
    let mut seen = BTreeMap::new();
    for row in &r.scheme.rows {
        let p = &row.spec.photometry;
        let key = format!("{:p}", std::sync::Arc::as_ptr(p));
        seen.entry(key).or_insert_with(|| p.clone());
    }
    for p in seen.values() {
        let d = p.derived();
        b.push(Block::Heading(format!("Photometry: {}", p.meta.luminaire)));
        b.push(Block::Para(format!(
            "{} {}; flux {:.0} lm (reference for cd/klm {:.0} lm); I_max {:.0} cd at C {:.0}°, γ {:.1}°; \
             I70 {:.0} cd, I80 {:.0} cd, I90 {:.0} cd{}.",
            p.meta.manufacturer,
            p.meta.luminaire,
            d.flux_lm,
            polar::reference_flux(p),
            d.imax_cd,
            d.imax_c_deg,
            d.imax_gamma_deg,
            d.i70_cd,
            d.i80_cd,
            d.i90_cd,
            d.lor.map(|l| format!(", LOR {:.2}", l)).unwrap_or_default()
        )));
        b.push(picture(polar::polar_svg(p)));
    }
}

fn area(
    b: &mut Vec<Block>,
    r: &ReportInput<'_>,
    a: &AreaCompliance,
    control: &Control<'_>,
) -> Option<()> {
    b.push(Block::PageBreak);
    let c = &a.check;
    let kind = r.scheme.strips[a.strip].kind;
    b.push(Block::Heading(format!(
        "{} ({}) — {} {}: {}",
        a.strip_id,
        kind_name(kind),
        c.standard_id,
        c.class,
        if c.pass { "PASS" } else { "FAIL" }
    )));
    let rows = c
        .criteria
        .iter()
        .map(|k| {
            vec![
                k.criterion.to_string(),
                k.value.map(value).unwrap_or_else(|| "–".into()),
                format!("{} {}", k.op.symbol(), value(k.required)),
                k.unit.to_string(),
                if !k.counts {
                    "info".into()
                } else if k.pass {
                    "PASS".into()
                } else {
                    "FAIL".into()
                },
                k.margin
                    .map(|m| format!("{:+.0} %", m * 100.0))
                    .unwrap_or_default(),
                k.worst_observer.map(|o| o.to_string()).unwrap_or_default(),
            ]
        })
        .collect();
    b.push(Block::Table(
        [
            "criterion",
            "value",
            "required",
            "unit",
            "result",
            "margin",
            "worst observer",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    ));
    for note in &c.notes {
        b.push(Block::Para(format!("Note: {note}")));
    }
    let mut quantities = vec![Quantity::Eh];
    if kind == StripKind::Carriageway {
        quantities.insert(0, Quantity::Luminance);
    }
    for q in quantities {
        let spec = PlanSpec {
            area: a.strip_id.clone(),
            quantity: q,
            observer: None,
            colormap: ColorMap::Viridis,
        };
        if let Ok(s) = plan::plan_svg(r.scheme, r.ev, &spec) {
            b.push(picture(s));
        }
    }
    if kind == StripKind::Carriageway {
        let spec = view::ViewSpec {
            area: a.strip_id.clone(),
            width: 480,
            height: 200,
            ..view::ViewSpec::default()
        };
        match view::observer_view(r.scheme, r.ev, &spec, control) {
            Ok(Some(v)) => {
                b.push(picture(view::svg(&v)));
            }
            Ok(None) => return None,
            Err(_) => {}
        }
    }
    Some(())
}

fn energy(b: &mut Vec<Block>, r: &ReportInput<'_>) {
    b.push(Block::Heading("Energy (EN 13201-5)".into()));
    let Some(e) = r.energy else {
        b.push(Block::Para(
            "Energy indicators not formed (see warnings).".into(),
        ));
        return;
    };
    let t = &e.total;
    b.push(Block::Table(
        ["indicator", "value", "unit"].map(String::from).to_vec(),
        vec![
            vec![
                "D_P power density".into(),
                format!("{:.4}", t.dp),
                "W/(lx·m²)".into(),
            ],
            vec![
                "D_E annual energy".into(),
                format!("{:.3}", t.de),
                "Wh/m² per year".into(),
            ],
            vec![
                "power per km".into(),
                format!("{:.0}", t.w_per_km),
                "W/km".into(),
            ],
            vec![
                "poles per km".into(),
                format!("{:.1}", t.poles_per_km),
                "1/km".into(),
            ],
            vec![
                "luminaires per km".into(),
                format!("{:.1}", t.luminaires_per_km),
                "1/km".into(),
            ],
            vec![
                "energy per km".into(),
                format!("{:.0}", t.kwh_per_km_year),
                "kWh/(km·year)".into(),
            ],
        ],
    ));
    let periods: Vec<String> = e
        .assumptions
        .profile
        .periods
        .iter()
        .map(|p| format!("{} h at {} %", n(p.hours), n(p.power_fraction * 100.0)))
        .collect();
    b.push(Block::Para(format!(
        "Assumptions: {}; standby {} W for {} h; {} luminaire(s) per pole; lit areas: {}.",
        periods.join(", "),
        n(e.assumptions.profile.standby_power_w),
        n(e.standby_hours),
        n(r.luminaires_per_pole),
        e.arrangements
            .iter()
            .flat_map(|a| a.areas.iter())
            .map(|a| format!("{} ({} m², Ē {} lx)", a.name, n(a.area_m2), value(a.eav_lx)))
            .collect::<Vec<_>>()
            .join(", ")
    )));
    for note in &e.notes {
        b.push(Block::Para(format!("Note: {note}")));
    }
}

/// The cross-section: strips as bands with their widths, the luminaires at their height.
pub fn cross_section_svg(s: &Scheme) -> String {
    let y0 = s.strips.first().map(|x| x.y0).unwrap_or(0.0);
    let mut y1 = s.strips.last().map(|x| x.y1).unwrap_or(1.0);
    let mut lo = y0;
    let mut hmax: f64 = 1.0;
    for r in &s.rows {
        lo = lo.min(r.spec.y_m - 1.0);
        y1 = y1.max(r.spec.y_m + 1.0);
        hmax = hmax.max(r.spec.height_m);
    }
    let (w, h) = (700.0, 250.0);
    let k = (620.0 / (y1 - lo)).min(170.0 / hmax);
    let gx = |y: f64| 40.0 + (y - lo) * k;
    let ground = 200.0;
    let mut o = String::new();
    svg::open(&mut o, w, h);
    o.push_str("<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>");
    for st in &s.strips {
        let fill = match st.kind {
            StripKind::Carriageway => "#777777",
            StripKind::Median | StripKind::Verge => "#8fbf6f",
            _ => "#c8c8c8",
        };
        let _ = write!(
            o,
            "<rect x=\"{}\" y=\"{ground}\" width=\"{}\" height=\"10\" fill=\"{fill}\" stroke=\"#000000\" stroke-width=\"0.6\"/>",
            n(gx(st.y0)),
            n(st.width() * k)
        );
        let (a, bx) = (gx(st.y0), gx(st.y1));
        let _ = write!(
            o,
            "<line x1=\"{}\" y1=\"222\" x2=\"{}\" y2=\"222\" stroke=\"#000000\" stroke-width=\"0.8\"/>\
             <line x1=\"{}\" y1=\"216\" x2=\"{}\" y2=\"228\" stroke=\"#000000\"/>\
             <line x1=\"{}\" y1=\"216\" x2=\"{}\" y2=\"228\" stroke=\"#000000\"/>",
            n(a),
            n(bx),
            n(a),
            n(a),
            n(bx),
            n(bx)
        );
        text(
            &mut o,
            (a + bx) / 2.0,
            236.0,
            10.0,
            "middle",
            &format!("{} m", n(st.width())),
        );
        text(&mut o, (a + bx) / 2.0, 248.0, 9.0, "middle", &st.id);
        if let Some(c) = &st.class {
            text(&mut o, (a + bx) / 2.0, ground - 4.0, 9.0, "middle", c);
        }
    }
    for (i, r) in s.rows.iter().enumerate() {
        let x = gx(r.spec.y_m);
        let top = ground - r.spec.height_m * k;
        let _ = write!(
            o,
            "<line x1=\"{0}\" y1=\"{ground}\" x2=\"{0}\" y2=\"{1}\" stroke=\"#333333\" stroke-dasharray=\"4 3\"/>\
             <circle cx=\"{0}\" cy=\"{1}\" r=\"5\" fill=\"#ffdd33\" stroke=\"#000000\"/>",
            n(x),
            n(top)
        );
        text(
            &mut o,
            x + 8.0,
            top - 4.0 + 12.0 * (i % 2) as f64,
            10.0,
            "start",
            &format!(
                "row {i}: H = {} m, y = {} m",
                n(r.spec.height_m),
                n(r.spec.y_m)
            ),
        );
    }
    text(
        &mut o,
        40.0,
        16.0,
        11.0,
        "start",
        "Cross-section (y across the road, to scale; heights to the same scale)",
    );
    o.push_str("</svg>");
    o
}

/// The report as one self-contained HTML page.
pub fn html(blocks: &[Block]) -> String {
    let mut o = String::from(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">",
    );
    let title = blocks
        .iter()
        .find_map(|b| match b {
            Block::Title(t) => Some(t.as_str()),
            _ => None,
        })
        .unwrap_or("roadlux report");
    let _ = write!(o, "<title>{}</title>", esc(title));
    o.push_str(
        "<style>\
         @page{size:A4;margin:16mm 14mm}\
         body{font-family:'DejaVu Sans',Verdana,sans-serif;font-size:10.5pt;color:#111;max-width:190mm;margin:auto;padding:8px}\
         h1{font-size:18pt;margin:0 0 6px}h2{font-size:13pt;margin:18px 0 6px;border-bottom:1px solid #999}\
         table{border-collapse:collapse;margin:6px 0;font-size:9.5pt}\
         th,td{border:1px solid #bbb;padding:2px 6px;text-align:left}th{background:#eee}\
         td.pass{color:#0a6b1f;font-weight:bold}td.fail{color:#b00020;font-weight:bold}\
         figure{margin:8px 0;break-inside:avoid}figure svg{max-width:100%;height:auto}\
         .pb{break-before:page}\
         @media print{.pb{page-break-before:always}}\
         </style></head><body>",
    );
    for b in blocks {
        match b {
            Block::Title(t) => {
                let _ = write!(o, "<h1>{}</h1>", esc(t));
            }
            Block::Heading(t) => {
                let _ = write!(o, "<h2>{}</h2>", esc(t));
            }
            Block::Para(t) => {
                let _ = write!(o, "<p>{}</p>", esc(t));
            }
            Block::Table(head, rows) => {
                o.push_str("<table><thead><tr>");
                for h in head {
                    let _ = write!(o, "<th>{}</th>", esc(h));
                }
                o.push_str("</tr></thead><tbody>");
                for r in rows {
                    o.push_str("<tr>");
                    for c in r {
                        let class = if c.starts_with("PASS") {
                            " class=\"pass\""
                        } else if c.starts_with("FAIL") {
                            " class=\"fail\""
                        } else {
                            ""
                        };
                        let _ = write!(o, "<td{class}>{}</td>", esc(c));
                    }
                    o.push_str("</tr>");
                }
                o.push_str("</tbody></table>");
            }
            Block::Picture(s, _, _) => {
                let _ = write!(o, "<figure>{s}</figure>");
            }
            Block::PageBreak => o.push_str("<div class=\"pb\"></div>"),
        }
    }
    o.push_str("</body></html>");
    o
}

/// A4 at 96 user units per inch: 794 × 1123.
const PAGE_W: f64 = 794.0;
const PAGE_H: f64 = 1123.0;
const MARGIN: f64 = 50.0;

struct Pages {
    done: Vec<String>,
    cur: String,
    y: f64,
    number: usize,
}

impl Pages {
    fn new() -> Self {
        let mut p = Pages {
            done: Vec::new(),
            cur: String::new(),
            y: 0.0,
            number: 0,
        };
        p.start();
        p
    }
    fn start(&mut self) {
        self.number += 1;
        self.cur.clear();
        svg::open(&mut self.cur, PAGE_W, PAGE_H);
        self.cur
            .push_str("<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>");
        self.y = MARGIN;
    }
    fn finish(&mut self) {
        text(
            &mut self.cur,
            PAGE_W - MARGIN,
            PAGE_H - 24.0,
            9.0,
            "end",
            &format!("page {}", self.number),
        );
        self.cur.push_str("</svg>");
        self.done.push(std::mem::take(&mut self.cur));
    }
    fn need(&mut self, h: f64) {
        if self.y + h > PAGE_H - MARGIN && self.y > MARGIN + 1.0 {
            self.finish();
            self.start();
        }
    }
}

/// Splits text into lines of at most `max` characters at spaces.
fn wrap(s: &str, max: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut cur = String::new();
    for w in s.split(' ') {
        if !cur.is_empty() && cur.chars().count() + 1 + w.chars().count() > max {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur.push_str(w);
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

/// The report as A4 SVG pages.
pub fn pages(blocks: &[Block]) -> Vec<String> {
    let mut p = Pages::new();
    let cw = PAGE_W - 2.0 * MARGIN;
    for b in blocks {
        match b {
            Block::Title(t) => {
                p.need(34.0);
                let _ = write!(
                    p.cur,
                    "<text x=\"{MARGIN}\" y=\"{}\" font-size=\"22\" font-weight=\"bold\">{}</text>",
                    n(p.y + 22.0),
                    esc(t)
                );
                p.y += 36.0;
            }
            Block::Heading(t) => {
                p.need(44.0);
                p.y += 10.0;
                let _ = write!(
                    p.cur,
                    "<text x=\"{MARGIN}\" y=\"{}\" font-size=\"15\" font-weight=\"bold\">{}</text>\
                     <line x1=\"{MARGIN}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#999999\"/>",
                    n(p.y + 15.0),
                    esc(t),
                    n(p.y + 20.0),
                    n(PAGE_W - MARGIN),
                    n(p.y + 20.0)
                );
                p.y += 28.0;
            }
            Block::Para(t) => {
                for line in wrap(t, 112) {
                    p.need(15.0);
                    text(&mut p.cur, MARGIN, p.y + 11.0, 11.0, "start", &line);
                    p.y += 15.0;
                }
                p.y += 4.0;
            }
            Block::Table(head, rows) => table(&mut p, cw, head, rows),
            Block::Picture(s, w, h) => {
                let scale = (cw / w).min(1.0).min((PAGE_H - 2.0 * MARGIN) / h);
                let (dw, dh) = (w * scale, h * scale);
                p.need(dh + 8.0);
                let inner = s.find('>').map(|i| &s[i + 1..]).unwrap_or("");
                let inner = inner.strip_suffix("</svg>").unwrap_or(inner);
                let _ = write!(
                    p.cur,
                    "<svg x=\"{MARGIN}\" y=\"{}\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\">{inner}</svg>",
                    n(p.y),
                    n(dw),
                    n(dh),
                    n(*w),
                    n(*h)
                );
                p.y += dh + 8.0;
            }
            Block::PageBreak => {
                if p.y > MARGIN + 1.0 {
                    p.finish();
                    p.start();
                }
            }
        }
    }
    p.finish();
    p.done
}

fn table(p: &mut Pages, cw: f64, head: &[String], rows: &[Vec<String>]) {
    let cols = head.len().max(1);
    // column widths from the longest cell (characters), scaled to the content width
    let mut chars = vec![3usize; cols];
    for r in std::iter::once(head).chain(rows.iter().map(|r| r.as_slice())) {
        for (k, c) in r.iter().enumerate().take(cols) {
            chars[k] = chars[k].max(c.chars().count().min(60));
        }
    }
    let total: usize = chars.iter().sum();
    let fs = (cw / (total as f64 * 6.2 + cols as f64 * 8.0) * 10.0).clamp(7.0, 10.0);
    let widths: Vec<f64> = chars
        .iter()
        .map(|c| cw * *c as f64 / total as f64)
        .collect();
    let rh = fs * 1.7;
    let row = |p: &mut Pages, cells: &[String], header: bool| {
        p.need(rh);
        let mut x = MARGIN;
        if header {
            let _ = write!(
                p.cur,
                "<rect x=\"{MARGIN}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#eeeeee\"/>",
                n(p.y),
                n(cw),
                n(rh)
            );
        }
        for (k, c) in cells.iter().enumerate().take(cols) {
            let fill = if c.starts_with("PASS") {
                "#0a6b1f"
            } else if c.starts_with("FAIL") {
                "#b00020"
            } else {
                "#111111"
            };
            let max = ((widths[k] - 6.0) / (fs * 0.6)).max(3.0) as usize;
            let shown: String = if c.chars().count() > max {
                c.chars()
                    .take(max.saturating_sub(1))
                    .chain(std::iter::once('…'))
                    .collect()
            } else {
                c.clone()
            };
            let _ = write!(
                p.cur,
                "<text x=\"{}\" y=\"{}\" font-size=\"{}\" fill=\"{fill}\"{}>{}</text>",
                n(x + 3.0),
                n(p.y + rh * 0.7),
                n(fs),
                if header { " font-weight=\"bold\"" } else { "" },
                esc(&shown)
            );
            x += widths[k];
        }
        let _ = write!(
            p.cur,
            "<line x1=\"{MARGIN}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#bbbbbb\"/>",
            n(p.y + rh),
            n(MARGIN + cw),
            n(p.y + rh)
        );
        p.y += rh;
    };
    row(p, head, true);
    for r in rows {
        row(p, r, false);
    }
    p.y += 8.0;
}

/// The report as a PDF.
pub fn pdf(blocks: &[Block]) -> Result<Vec<u8>, RasterError> {
    raster::pdf(&pages(blocks))
}
