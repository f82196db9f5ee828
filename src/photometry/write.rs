//! Writers: the model back to IES LM-63-2002 and to EULUMDAT.
//!
//! Both write the unfolded table (no symmetry folding), so every reader — including Radiance's
//! ies2rad, which mirrors 90–270 files wrongly — sees the same full distribution. Numbers are
//! printed with 4 decimals (trailing zeros dropped): a read → write → read round trip keeps
//! every intensity to 0.00005 cd (IES) or 0.00005 cd/klm (EULUMDAT).

use std::fmt::Write as _;

use super::model::{Photometry, SourceFormat};

fn num(v: f64) -> String {
    let mut s = format!("{v:.4}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" { "0".into() } else { s }
}

/// Shortest representation that reads back to the same f64 (angles, fluxes, factors: these
/// must survive exactly, e.g. two γ angles 1e-5° apart must not print alike).
fn exact(v: f64) -> String {
    if v == 0.0 { "0".into() } else { format!("{v}") }
}

fn one_line(s: &str) -> String {
    let t: String = s
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    t.trim().chars().take(200).collect()
}

fn push_list(out: &mut String, vals: impl Iterator<Item = f64>, fmt: fn(f64) -> String) {
    for (k, v) in vals.enumerate() {
        if k > 0 {
            out.push(if k % 10 == 0 { '\n' } else { ' ' });
        }
        out.push_str(&fmt(v));
    }
    out.push('\n');
}

fn source_name(f: SourceFormat) -> &'static str {
    match f {
        SourceFormat::Ies => "IES",
        SourceFormat::Eulumdat => "EULUMDAT",
        SourceFormat::Analytic => "an analytic distribution",
    }
}

/// The photometry as an IES LM-63-2002 file: TILT=NONE, photometric type C, metres, the full
/// 0°–360° set of horizontal angles (closing plane included), candela multiplier 1.
///
/// Relative vs absolute: when the model has a lamp flux (relative photometry) the file is
/// relative (`lamps`, `lumens per lamp` = lamp flux / lamps); otherwise it is absolute
/// (lumens = −1). In both cases the candela values are the model's, in cd. The ballast factor of
/// the source (not applied to the table) is written back in its field; tilt factors already
/// applied are part of the values.
pub fn write_ies(p: &Photometry) -> String {
    let t = &p.table;
    let m = &p.meta;
    let mut o = String::new();
    o.push_str("IESNA:LM-63-2002\n");
    let _ = writeln!(o, "[TEST] roadlux export");
    let _ = writeln!(o, "[TESTLAB] unknown");
    let _ = writeln!(o, "[ISSUEDATE] unknown");
    let _ = writeln!(o, "[MANUFAC] {}", one_line(&m.manufacturer));
    if !m.luminaire.is_empty() {
        let _ = writeln!(o, "[LUMINAIRE] {}", one_line(&m.luminaire));
    }
    let _ = writeln!(
        o,
        "[OTHER] written by roadlux from {} data, intensities in cd for the luminaire as rated",
        source_name(p.format)
    );
    o.push_str("TILT=NONE\n");
    let relative = !m.absolute_photometry && m.lamp_flux_lm.is_some_and(|f| f > 0.0);
    let lamps = m.lamp_count.unwrap_or(1).max(1);
    let per_lamp = if relative {
        m.lamp_flux_lm.unwrap_or(0.0) / lamps as f64
    } else {
        -1.0
    };
    let [length, width, height] = m.dimensions_m.unwrap_or([0.0; 3]);
    let _ = writeln!(
        o,
        "{} {} 1 {} {} 1 2 {} {} {}",
        if relative { lamps } else { 1 },
        exact(per_lamp),
        t.gamma_angles().len(),
        t.c_angles().len(),
        num(width),
        num(length),
        num(height)
    );
    let _ = writeln!(
        o,
        "{} 1 {}",
        exact(m.ballast_factor.unwrap_or(1.0)),
        num(m.input_watts.unwrap_or(0.0))
    );
    push_list(&mut o, t.gamma_angles().iter().copied(), exact);
    push_list(&mut o, t.c_angles().iter().copied(), exact);
    let ng = t.gamma_angles().len();
    for plane in t.values().chunks(ng) {
        push_list(&mut o, plane.iter().copied(), num);
    }
    o
}

/// The photometry as an EULUMDAT file: Isym 0 (Isym 1 for a rotationally symmetric table) with
/// the distinct C-planes 0° ≤ C < 360°, Dc/Dg given when the angles are equidistant (else 0),
/// one lamp set.
///
/// Relative photometry: the lamp set carries the model's lamp flux and lamp count, cd/klm =
/// cd × 1000 / lamp flux, LORL from the integrated flux. Absolute photometry: lamp count −1, the
/// set's flux is the integrated luminaire flux and LORL = 100 %.
pub fn write_ldt(p: &Photometry) -> String {
    let t = &p.table;
    let m = &p.meta;
    let d = p.derived();
    let c = t.c_angles();
    let g = t.gamma_angles();
    let ng = g.len();
    let rotational = c.len() == 2;
    let mc = if rotational { 1 } else { c.len() - 1 };
    let step = |v: &[f64]| -> f64 {
        if v.len() < 2 {
            return 0.0;
        }
        let s = v[1] - v[0];
        let ok = v
            .windows(2)
            .all(|w| ((w[1] - w[0]) - s).abs() < 1e-9 * s.max(1.0));
        if ok && v[0] == 0.0 { s } else { 0.0 }
    };
    let dc = if rotational { 0.0 } else { step(&c[..mc]) };
    let dg = step(g);
    let relative = !m.absolute_photometry && m.lamp_flux_lm.is_some_and(|f| f > 0.0);
    let flux = if relative {
        m.lamp_flux_lm.unwrap_or(1000.0)
    } else if d.flux_lm > 0.0 {
        d.flux_lm
    } else {
        1000.0
    };
    let lorl = if relative {
        d.flux_lm / flux * 100.0
    } else {
        100.0
    };
    let dff = if d.flux_lm > 0.0 {
        d.downward_flux_lm / d.flux_lm * 100.0
    } else {
        0.0
    };
    let [length, width, height] = m.dimensions_m.unwrap_or([0.0; 3]);
    let count: i64 = if relative {
        m.lamp_count.unwrap_or(1).max(1) as i64
    } else {
        -1
    };
    let (lamp_type, cct, cri) = m.lamp_sets.first().map_or_else(
        || ("unknown".to_string(), String::new(), String::new()),
        |s| {
            (
                one_line(&s.lamp_type),
                one_line(&s.colour_temperature),
                one_line(&s.colour_rendering),
            )
        },
    );
    let mut o = String::new();
    let mut line = |s: String| {
        o.push_str(&s);
        o.push('\n');
    };
    line(one_line(&m.manufacturer));
    line(if rotational { "1" } else { "3" }.into());
    line(if rotational { "1" } else { "0" }.into());
    line(mc.to_string());
    line(exact(dc));
    line(ng.to_string());
    line(exact(dg));
    line("roadlux export".into());
    line(one_line(&m.luminaire));
    line(String::new());
    line(String::new());
    line(format!("written by roadlux from {}", source_name(p.format)));
    line(num(length * 1000.0));
    line(num(width * 1000.0));
    line(num(height * 1000.0));
    for _ in 0..6 {
        line("0".into());
    }
    line(num(dff));
    line(num(lorl));
    line("1".into());
    line(num(m.tilt_during_measurement_deg));
    line("1".into());
    line(count.to_string());
    line(lamp_type);
    line(exact(flux));
    line(cct);
    line(cri);
    line(num(m.input_watts.unwrap_or(0.0)));
    for _ in 0..10 {
        line("0".into());
    }
    for &ci in &c[..mc] {
        line(exact(ci));
    }
    for &gi in g {
        line(exact(gi));
    }
    let k = 1000.0 / flux;
    for plane in t.values().chunks(ng).take(mc) {
        for &v in plane {
            line(num(v * k));
        }
    }
    o
}
