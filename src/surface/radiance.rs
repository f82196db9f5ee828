//! Radiance data files holding r-tables, as consumed by the `plasdata` material of the 2004
//! Radiance-workshop talk and by RoadRad (`tables/SOURCES.md`, `../shared/photometry/SOURCES.md`).
//!
//! Layout (Radiance reference manual, "data files"): the number of dimensions N, then per
//! dimension either `beg end n` (n evenly spaced values) or `0 0 n` followed by n explicit values,
//! then the data, first dimension slowest. For r-tables N = 3 with dimensions α (degrees), ε
//! (degrees, converted here to tan ε) and β (degrees), or N = 2 with ε and β (taken as α = 1°).
//! Data are r × 10⁴ (RoadRad `r-table.cal`: `refl(v) = v / (10000·cos³ε)`).
//!
//! RoadRad pads the α axis with all-zero planes at 0° and 90° so that Radiance's own linear
//! interpolation in α scales r towards 0 away from 1°. They carry no measurement: by default
//! they are dropped (and listed in [`RTable::dropped_padding_alpha`] and the notes), or kept
//! with [`RadianceOptions::keep_padding_planes`] for parity with Radiance.

use super::csv::MAX_AXIS;
use super::text::{Cursor, Token, fmt_e4, lines, shorten, tokens};
use super::{AlphaPlane, RTable, SurfaceParseError};

/// Options of [`read_radiance_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RadianceOptions {
    /// Keep all-zero planes at the ends of the α axis (Radiance parity) instead of dropping them.
    pub keep_padding_planes: bool,
}

/// One axis as read, with the decimal resolution of each value (for tan ε recovery).
struct Axis {
    values: Vec<f64>,
    /// Half a unit of the last printed decimal of each value (degrees).
    half_ulp: Vec<f64>,
    line: usize,
}

fn read_axis(c: &mut Cursor, what: &str) -> Result<Axis, SurfaceParseError> {
    let line = c.line();
    let (beg, _) = c.number(&format!("the start of the {what} axis"))?;
    let (end, _) = c.number(&format!("the end of the {what} axis"))?;
    let (n, nt) = c.count(&format!("the number of {what} values"), MAX_AXIS)?;
    if beg == 0.0 && end == 0.0 {
        if n > c.remaining() {
            return Err(SurfaceParseError::new(
                nt.line,
                format!(
                    "{n} explicit {what} values announced, only {} value(s) follow in the file",
                    c.remaining()
                ),
            ));
        }
        let mut values = Vec::with_capacity(n);
        let mut half_ulp = Vec::with_capacity(n);
        for i in 0..n {
            let (v, t) = c.number_with(|| format!("{what} value {}", i + 1))?;
            values.push(v);
            half_ulp.push(half_unit(t));
        }
        Ok(Axis {
            values,
            half_ulp,
            line,
        })
    } else {
        let values: Vec<f64> = if n == 1 {
            vec![beg]
        } else {
            (0..n)
                .map(|i| beg + (end - beg) * i as f64 / (n - 1) as f64)
                .collect()
        };
        Ok(Axis {
            half_ulp: vec![1e-12; n],
            values,
            line,
        })
    }
}

/// Half a unit in the last decimal place printed (degrees), e.g. `14.04` → 0.005.
fn half_unit(t: Token) -> f64 {
    let s = t.text;
    if s.contains(['e', 'E']) {
        return 1e-12;
    }
    match s.split_once('.') {
        Some((_, frac)) => 0.5 * 10f64.powi(-(frac.len() as i32)),
        None => 0.5,
    }
}

/// tan ε from ε in degrees printed with resolution ±`half_ulp`: the coarsest "round" value
/// (a multiple of 1/2, 1/4, 1/10, 1/20, 1/100 or 1/1000) that the printed ε cannot tell apart
/// from the exact tan, else the plain tan. 14.04° → 0.25, 85.24° → 12 (the standard grid as
/// printed in the RoadRad files); a first-order error bound d(tan ε) = (1 + tan²ε)·dε.
fn tan_from_degrees(eps_deg: f64, half_ulp: f64) -> f64 {
    let t = eps_deg.to_radians().tan();
    let bound = 1.5 * half_ulp.to_radians() * (1.0 + t * t) + 4.0 * f64::EPSILON * t.abs();
    for g in [2.0, 4.0, 10.0, 20.0, 100.0, 1000.0] {
        let c = (t * g).round() / g;
        if (c - t).abs() <= bound {
            return c;
        }
    }
    t
}

/// Read a Radiance data file r-table, dropping all-zero α padding planes.
pub fn read_radiance(text: &str) -> Result<RTable, SurfaceParseError> {
    read_radiance_with(text, &RadianceOptions::default())
}

/// Read a Radiance data file r-table.
pub fn read_radiance_with(text: &str, opts: &RadianceOptions) -> Result<RTable, SurfaceParseError> {
    let lines = lines(text);
    let last_line = lines.last().map(|l| l.0).unwrap_or(1);
    let mut c = Cursor::new(tokens(&lines, true), last_line);
    let (ndim, nt) = c.count("the number of dimensions", 3)?;
    let mut notes = Vec::new();
    let alpha = match ndim {
        3 => Some(read_axis(&mut c, "α")?),
        2 => {
            notes.push("2-D Radiance data file (ε, β): taken as the α = 1° table".to_string());
            None
        }
        _ => {
            return Err(SurfaceParseError::new(
                nt.line,
                format!(
                    "an r-table data file has 3 dimensions (α, ε, β) or 2 (ε, β), found {ndim}"
                ),
            ));
        }
    };
    let eps = read_axis(&mut c, "ε")?;
    let beta = read_axis(&mut c, "β")?;

    if let Some(a) = &alpha
        && (a.values.iter().any(|v| !(0.0..=90.0).contains(v))
            || a.values.windows(2).any(|w| w[1] <= w[0]))
    {
        return Err(SurfaceParseError::new(
            a.line,
            "α values must be strictly ascending within [0°, 90°]",
        ));
    }
    if eps.values.iter().any(|v| !(0.0..90.0).contains(v))
        || eps.values.windows(2).any(|w| w[1] <= w[0])
    {
        return Err(SurfaceParseError::new(
            eps.line,
            "ε values must be strictly ascending within [0°, 90°)",
        ));
    }
    if eps.values.len() < 2 {
        return Err(SurfaceParseError::new(
            eps.line,
            "an r-table needs at least 2 ε values",
        ));
    }
    if beta.values.iter().any(|v| !(0.0..=180.0).contains(v))
        || beta.values.windows(2).any(|w| w[1] <= w[0])
    {
        return Err(SurfaceParseError::new(
            beta.line,
            "β values must be strictly ascending within [0°, 180°]",
        ));
    }
    let mut tan: Vec<f64> = eps
        .values
        .iter()
        .zip(&eps.half_ulp)
        .map(|(&e, &h)| tan_from_degrees(e, h))
        .collect();
    if tan.windows(2).any(|w| w[1] <= w[0]) {
        // Rounding merged two rows: keep the plain tangents.
        tan = eps.values.iter().map(|e| e.to_radians().tan()).collect();
    } else if tan
        .iter()
        .zip(&eps.values)
        .any(|(&t, &e)| t != e.to_radians().tan())
    {
        notes.push(
            "ε (degrees) converted to tan ε and rounded to the round value its printed precision \
             allows (e.g. 14.04° → 0.25)"
                .to_string(),
        );
    }

    let alphas = alpha
        .as_ref()
        .map(|a| a.values.clone())
        .unwrap_or(vec![1.0]);
    let (nt_, nb) = (tan.len(), beta.values.len());
    let per_plane = nt_ * nb;
    let total = per_plane * alphas.len();
    let data_line = c.line();
    if total > c.remaining() {
        return Err(SurfaceParseError::new(
            data_line,
            format!(
                "{} α × {nt_} ε × {nb} β = {total} values expected from line {data_line}, the file has {}",
                alphas.len(),
                c.remaining()
            ),
        ));
    }
    let mut planes = Vec::with_capacity(alphas.len());
    for &a in &alphas {
        let mut r = Vec::with_capacity(per_plane);
        for k in 0..per_plane {
            let (it, ib) = (k / nb, k % nb);
            let what = || format!("α {a}°, ε {}°, β {}°", eps.values[it], beta.values[ib]);
            let (v, t) = c.number_with(what)?;
            if v < 0.0 {
                return Err(SurfaceParseError::new(
                    t.line,
                    format!(
                        "{}: r × 10⁴ must be ≥ 0, found `{}`",
                        what(),
                        shorten(t.text)
                    ),
                ));
            }
            r.push(v / 1e4);
        }
        planes.push(AlphaPlane { alpha_deg: a, r });
    }
    c.finish(&format!("{total} table values"))?;

    if planes.iter().all(|p| p.r.iter().all(|&v| v == 0.0)) {
        return Err(SurfaceParseError::new(
            data_line,
            "every table value is 0: the file holds no r-table",
        ));
    }
    let mut dropped = Vec::new();
    if !opts.keep_padding_planes {
        let zero = |p: &AlphaPlane| p.r.iter().all(|&v| v == 0.0);
        while planes.len() > 1 && zero(&planes[0]) {
            dropped.push(planes.remove(0).alpha_deg);
        }
        while planes.len() > 1 && zero(&planes[planes.len() - 1]) {
            dropped.push(planes.pop().map(|p| p.alpha_deg).unwrap_or_default());
        }
        dropped.sort_by(f64::total_cmp);
        if !dropped.is_empty() {
            let list: Vec<String> = dropped.iter().map(|a| format!("{a}°")).collect();
            notes.push(format!(
                "dropped the all-zero Radiance padding plane(s) at α = {}",
                list.join(", ")
            ));
        }
    }
    let mut t = RTable::new(String::new(), tan, beta.values, planes)
        .map_err(|e| SurfaceParseError::new(data_line, e.0))?;
    t.dropped_padding_alpha = dropped;
    t.notes = notes;
    Ok(t)
}

/// Write a table as a 3-D Radiance data file (α, ε in degrees, β; values r × 10⁴), in the layout
/// of the RoadRad files: explicit axes (`0 0 n` + values), one tan ε row of β values per line.
/// With `keep_padding_planes`, all-zero planes are added at α = 0° and 90° (where the table has
/// none) so that Radiance's linear interpolation in α behaves as with the RoadRad files.
/// No comments are written: Radiance's data-file reader does not accept them.
pub fn write_radiance(t: &RTable, keep_padding_planes: bool) -> String {
    let zeros = vec![0.0; t.tan_eps().len() * t.beta().len()];
    let mut planes: Vec<(f64, &[f64])> = t
        .planes()
        .iter()
        .map(|p| (p.alpha_deg, p.r.as_slice()))
        .collect();
    if keep_padding_planes {
        if planes[0].0 > 0.0 {
            planes.insert(0, (0.0, &zeros));
        }
        if planes[planes.len() - 1].0 < 90.0 {
            planes.push((90.0, &zeros));
        }
    }
    let mut out = String::new();
    out.push_str("3\n");
    out.push_str(&format!("0 0 {}\n", planes.len()));
    let alist: Vec<String> = planes.iter().map(|p| format!("{}", p.0)).collect();
    out.push_str(&alist.join(" "));
    out.push_str("\n\n");
    out.push_str(&format!("0 0 {}\n", t.tan_eps().len()));
    for te in t.tan_eps() {
        // 10 decimals: the reader recovers tan ε exactly for grids with ≤ 3 decimals.
        out.push_str(&format!("{:.10}\n", te.atan().to_degrees()));
    }
    out.push('\n');
    out.push_str(&format!("0 0 {}\n", t.beta().len()));
    for b in t.beta() {
        out.push_str(&format!("{b}\n"));
    }
    let nb = t.beta().len();
    for (_, r) in planes {
        out.push('\n');
        for row in r.chunks(nb) {
            let cells: Vec<String> = row.iter().map(|&v| fmt_e4(v)).collect();
            out.push_str(&cells.join(" "));
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printed_degrees_recover_the_standard_tan_grid() {
        // The RoadRad files print atan(tan ε) with two decimals.
        for &t in &super::super::rtable::STANDARD_TAN_EPS {
            let printed = format!("{:.2}", t.atan().to_degrees());
            let back = tan_from_degrees(printed.parse().unwrap(), 0.005);
            assert_eq!(back, t, "{printed}°");
        }
    }

    #[test]
    fn odd_tangents_are_not_rounded() {
        let t: f64 = 0.123456789;
        let printed = format!("{:.10}", t.atan().to_degrees());
        let back = tan_from_degrees(printed.parse().unwrap(), 0.5e-10);
        assert!((back - t).abs() < 1e-10 && back != 0.123);
    }
}
