//! Photometry pictures: the polar intensity curve in the planes C0–C180, C90–C270 and the plane
//! of I_max (cd/klm of the reference flux, with the cd of the file beside), and the isocandela
//! diagram on the (C, γ) map. I(C, γ) comes from the photometry's own interpolation
//! (`Photometry::intensity`, STANDARDS.md §3.2).

use std::fmt::Write;
use std::sync::Arc;

use crate::calc::Grid;
use crate::photometry::Photometry;
use crate::render::colormap::{ColorMap, Scale};
use crate::render::contour;
use crate::render::svg::{self, esc, n, text};

/// The flux the cd/klm values refer to: the rated lamp flux when the file states one (relative
/// photometry), else the luminaire flux integrated from the table (absolute photometry), lm.
pub fn reference_flux(p: &Photometry) -> f64 {
    p.meta
        .lamp_flux_lm
        .filter(|f| *f > 0.0)
        .unwrap_or_else(|| p.derived().flux_lm)
}

fn curve(p: &Photometry, c: f64) -> Vec<(f64, f64)> {
    // signed angle: γ in plane C on the right (0…180), the opposite plane on the left
    let mut v = Vec::with_capacity(362);
    for k in 0..=360 {
        let g = k as f64 * 0.5;
        v.push((g, p.intensity(c.rem_euclid(360.0), g)));
    }
    for k in (0..=360).rev() {
        let g = k as f64 * 0.5;
        v.push((-g, p.intensity((c + 180.0).rem_euclid(360.0), g)));
    }
    v
}

/// The polar curve SVG, `size` × `size` + legend, user units px.
pub fn polar_svg(p: &Photometry) -> String {
    let d = p.derived();
    let flux = reference_flux(p);
    let per_klm = if flux > 0.0 { 1000.0 / flux } else { 1.0 };
    let imax = d.imax_cd * per_klm;
    let (w, h) = (520.0, 600.0);
    let (cx, cy, r) = (260.0, 300.0, 210.0);
    let step = svg::nice_step(imax.max(1e-9), 4.0);
    let rmax = (imax / step).ceil().max(1.0) * step;
    let mut o = String::new();
    svg::open(&mut o, w, h);
    o.push_str("<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>");
    let name = if p.meta.luminaire.is_empty() {
        "luminaire".to_string()
    } else {
        p.meta.luminaire.clone()
    };
    let _ = write!(
        o,
        "<text x=\"20\" y=\"24\" font-size=\"14\" font-weight=\"bold\">{}</text>",
        esc(&name)
    );
    text(
        &mut o,
        20.0,
        42.0,
        11.0,
        "start",
        &format!(
            "I_max = {:.0} cd ({:.0} cd/klm) at C {:.0}°, γ {:.1}°; cd/klm of {:.0} lm",
            d.imax_cd, imax, d.imax_c_deg, d.imax_gamma_deg, flux
        ),
    );
    o.push_str("<g id=\"polar-grid\" fill=\"none\" stroke=\"#bbbbbb\" stroke-width=\"0.8\">");
    let mut ring = step;
    while ring <= rmax + 1e-9 {
        let rr = r * ring / rmax;
        let _ = write!(o, "<circle cx=\"{cx}\" cy=\"{cy}\" r=\"{}\"/>", n(rr));
        ring += step;
    }
    for k in 0..12 {
        let a = (k as f64 * 30.0).to_radians();
        let _ = write!(
            o,
            "<line x1=\"{cx}\" y1=\"{cy}\" x2=\"{}\" y2=\"{}\"/>",
            n(cx + r * a.sin()),
            n(cy + r * a.cos())
        );
    }
    o.push_str("</g>");
    let mut ring = step;
    while ring <= rmax + 1e-9 {
        let rr = r * ring / rmax;
        text(
            &mut o,
            cx + 3.0,
            cy + rr - 3.0,
            9.0,
            "start",
            &format!(
                "{} ({} cd)",
                svg::label(ring, 3),
                svg::label(ring / per_klm, 3)
            ),
        );
        ring += step;
    }
    for k in [0, 30, 60, 90, 120, 150, 180] {
        let a = (k as f64).to_radians();
        let (x, y) = (cx + (r + 14.0) * a.sin(), cy + (r + 14.0) * a.cos() + 4.0);
        text(&mut o, x, y, 10.0, "middle", &format!("{k}°"));
        if k != 0 && k != 180 {
            text(&mut o, 2.0 * cx - x, y, 10.0, "middle", &format!("{k}°"));
        }
    }
    let cmax = d.imax_c_deg.rem_euclid(180.0);
    let planes = [
        (0.0, "#d62728", "", "C0–C180"),
        (90.0, "#1f77b4", "8 4", "C90–C270"),
        (cmax, "#2ca02c", "2 3", "plane of I_max"),
    ];
    for (k, (c, col, dash, label)) in planes.iter().enumerate() {
        let mut dpath = String::new();
        for (i, (g, v)) in curve(p, *c).into_iter().enumerate() {
            let a = g.to_radians();
            let rr = r * v * per_klm / rmax;
            let _ = write!(
                dpath,
                "{}{} {}",
                if i == 0 { "M" } else { "L" },
                n(cx + rr * a.sin()),
                n(cy + rr * a.cos())
            );
        }
        let _ = write!(
            o,
            "<path id=\"plane-{k}\" d=\"{dpath}Z\" fill=\"none\" stroke=\"{col}\" stroke-width=\"1.8\" \
             stroke-dasharray=\"{dash}\"/>"
        );
        let ly = h - 64.0 + 18.0 * k as f64;
        let _ = write!(
            o,
            "<line x1=\"30\" y1=\"{}\" x2=\"70\" y2=\"{}\" stroke=\"{col}\" stroke-width=\"2\" stroke-dasharray=\"{dash}\"/>",
            n(ly - 4.0),
            n(ly - 4.0)
        );
        let name = if k == 2 {
            format!("{label}: C{:.0}–C{:.0}", c, (c + 180.0).rem_euclid(360.0))
        } else {
            label.to_string()
        };
        text(&mut o, 78.0, ly, 11.0, "start", &name);
    }
    text(
        &mut o,
        w - 20.0,
        h - 28.0,
        10.0,
        "end",
        "right: plane C, left: C + 180°; γ from nadir (down)",
    );
    text(
        &mut o,
        w - 20.0,
        h - 12.0,
        10.0,
        "end",
        "rings in cd/klm (cd)",
    );
    o.push_str("</svg>");
    o
}

/// The intensity on a (C, γ) map: C 0–360° in 5° steps, γ 0–180° in 2.5° steps, cd.
pub fn intensity_map(p: &Photometry) -> Grid {
    let x: Arc<[f64]> = (0..=72).map(|k| k as f64 * 5.0).collect();
    let y: Arc<[f64]> = (0..=72).map(|k| k as f64 * 2.5).collect();
    let mut values = Vec::with_capacity(x.len() * y.len());
    for &c in x.iter() {
        for &g in y.iter() {
            values.push(p.intensity(c % 360.0, g));
        }
    }
    Grid { x, y, values }
}

/// The isocandela diagram: false colour of I(C, γ) with isocandela lines at round cd values,
/// C along x (0–360°), γ down (0° nadir at the top … 180°).
pub fn isocandela_svg(p: &Photometry) -> String {
    let g = intensity_map(p);
    let scale = Scale::new(ColorMap::Viridis, 0.0, g.max().max(1e-9), 8.0);
    let (left, top, pw, ph) = (60.0, 50.0, 720.0, 360.0);
    let (w, h) = (left + pw + 30.0, top + ph + 90.0);
    let px = |c: f64, gm: f64| (left + c / 360.0 * pw, top + gm / 180.0 * ph);
    let mut o = String::new();
    svg::open(&mut o, w, h);
    o.push_str("<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>");
    let _ = write!(
        o,
        "<text x=\"{left}\" y=\"24\" font-size=\"14\" font-weight=\"bold\">Isocandela diagram: {}</text>",
        esc(&p.meta.luminaire)
    );
    o.push_str("<g id=\"cells\" shape-rendering=\"crispEdges\">");
    let (dx, dy) = (5.0 / 360.0 * pw, 2.5 / 180.0 * ph);
    for (i, &c) in g.x.iter().enumerate() {
        for (j, &gm) in g.y.iter().enumerate() {
            let (x, y) = px(c, gm);
            let _ = write!(
                o,
                "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
                n((x - dx / 2.0).max(left)),
                n((y - dy / 2.0).max(top)),
                n(dx.min(left + pw - x + dx / 2.0)),
                n(dy.min(top + ph - y + dy / 2.0)),
                scale.hex(g.at(i, j))
            );
        }
    }
    o.push_str("</g><g id=\"isolines\" fill=\"none\" stroke=\"#111111\" stroke-width=\"1\">");
    for &lv in &scale.levels {
        let mut d = String::new();
        for line in contour::isolines(&g, lv) {
            for (k, q) in line.iter().enumerate() {
                let (x, y) = px(q[0], q[1]);
                let _ = write!(d, "{}{} {}", if k == 0 { "M" } else { "L" }, n(x), n(y));
            }
        }
        if !d.is_empty() {
            let _ = write!(
                o,
                "<path id=\"iso-{}\" d=\"{d}\"/>",
                svg::label_fixed(lv, scale.step)
            );
        }
    }
    o.push_str("</g>");
    let _ = write!(
        o,
        "<rect x=\"{left}\" y=\"{top}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"#000000\"/>"
    );
    for c in (0..=360).step_by(45) {
        let (x, _) = px(c as f64, 0.0);
        text(
            &mut o,
            x,
            top + ph + 16.0,
            10.0,
            "middle",
            &format!("C {c}°"),
        );
    }
    for gm in (0..=180).step_by(30) {
        let (_, y) = px(0.0, gm as f64);
        text(
            &mut o,
            left - 6.0,
            y + 4.0,
            10.0,
            "end",
            &format!("γ {gm}°"),
        );
    }
    let ly = top + ph + 40.0;
    for k in 0..100 {
        let v = scale.hi * (k as f64 + 0.5) / 100.0;
        let _ = write!(
            o,
            "<rect x=\"{}\" y=\"{ly}\" width=\"4.1\" height=\"12\" fill=\"{}\"/>",
            n(left + 4.0 * k as f64),
            scale.hex(v)
        );
    }
    text(
        &mut o,
        left + 410.0,
        ly + 10.0,
        11.0,
        "start",
        &format!(
            "I (cd): 0 … {:.0}, isocandela lines every {} cd",
            scale.hi,
            svg::label(scale.step, 3)
        ),
    );
    o.push_str("</svg>");
    o
}
