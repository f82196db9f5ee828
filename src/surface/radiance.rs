//! Radiance data files holding r-tables, as consumed by the `plasdata` material of the 2004
//! Radiance-workshop talk and by RoadRad (`tables/SOURCES.md`, `../shared/photometry/SOURCES.md`).
//!
//! Layout (Radiance reference manual, "data files"): the number of dimensions N, then per
//! dimension either `beg end n` (n evenly spaced values) or `0 0 n` followed by n explicit values,
//! then the data, first dimension slowest. For r-tables N = 3 with dimensions α (degrees), ε
//! (degrees, converted here to tan ε) and β (degrees), or N = 2 with ε and β (taken as α = 1°).
//! roadlux's own Radiance export writes tan ε itself on the second axis: read it with
//! [`EpsAxis::TanEps`].
//! Data are r × 10⁴ (RoadRad `r-table.cal`: `refl(v) = v / (10000·cos³ε)`).
//!
//! RoadRad pads the α axis with all-zero planes at 0° and 90° so that Radiance's own linear
//! interpolation in α scales r towards 0 away from 1°. They carry no measurement: by default
//! they are dropped (and listed in [`RTable::dropped_padding_alpha`] and the notes), or kept
//! with [`RadianceOptions::keep_padding_planes`] for parity with Radiance.

use super::csv::MAX_AXIS;
use super::text::{Cursor, Token, fmt_e4, lines, shorten, tokens};
use super::{AlphaPlane, RTable, SurfaceParseError};

/// What the ε axis of a data file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EpsAxis {
    /// ε in degrees, converted here to tan ε (RoadRad's files and the 2004 talk). Default.
    #[default]
    Degrees,
    /// tan ε itself, taken as is: the corrected layout that [`crate::radiance`] exports
    /// (`surfaces/*.dat`, fix 3 of `road_rtable.cal`), so that Radiance interpolates linearly
    /// in tan ε as EN 13201-3 does (STANDARDS.md §3.2). The file cannot tell which it holds
    /// (0 … 12 is a valid range of degrees too), so the caller says so.
    TanEps,
}

/// Options of [`read_radiance_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RadianceOptions {
    /// Keep all-zero planes at the ends of the α axis (Radiance parity) instead of dropping them.
    pub keep_padding_planes: bool,
    /// Whether the ε axis is in degrees (default) or holds tan ε.
    pub eps_axis: EpsAxis,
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

/// Read a Radiance data file r-table (ε axis in degrees), dropping all-zero α padding planes.
pub fn read_radiance(text: &str) -> Result<RTable, SurfaceParseError> {
    read_radiance_with(text, &RadianceOptions::default())
}

/// Read a Radiance data file r-table.
pub fn read_radiance_with(text: &str, opts: &RadianceOptions) -> Result<RTable, SurfaceParseError> {
    let lines = lines(text);
    let last_line = lines.last().map(|l| l.0).unwrap_or(1);
    let mut c = Cursor::new(tokens(&lines, true), last_line);
    let mut notes = Vec::new();
    let alpha = read_alpha_axis(&mut c, &mut notes)?;
    let eps = read_axis(&mut c, "ε")?;
    let beta = read_axis(&mut c, "β")?;
    let tan_axis = opts.eps_axis == EpsAxis::TanEps;
    check_axes(alpha.as_ref(), &eps, &beta, tan_axis)?;
    let tan = tan_values(&eps, tan_axis, &mut notes);

    let alphas = alpha
        .as_ref()
        .map(|a| a.values.clone())
        .unwrap_or(vec![1.0]);
    let data_line = c.line();
    let mut planes = read_planes(&mut c, &alphas, &eps, &beta, tan_axis)?;
    if planes.iter().all(|p| p.r.iter().all(|&v| v == 0.0)) {
        return Err(SurfaceParseError::new(
            data_line,
            "every table value is 0: the file holds no r-table",
        ));
    }
    let dropped = if opts.keep_padding_planes {
        Vec::new()
    } else {
        drop_padding_planes(&mut planes, &mut notes)
    };
    let mut t = RTable::new(String::new(), tan, beta.values, planes)
        .map_err(|e| SurfaceParseError::new(data_line, e.0))?;
    t.dropped_padding_alpha = dropped;
    t.notes = notes;
    Ok(t)
}

/// The number of dimensions and, for a 3-D file, the α axis; a 2-D file (ε, β) is the
/// α = 1° table (noted).
fn read_alpha_axis(
    c: &mut Cursor,
    notes: &mut Vec<String>,
) -> Result<Option<Axis>, SurfaceParseError> {
    let (ndim, nt) = c.count("the number of dimensions", 3)?;
    match ndim {
        3 => Ok(Some(read_axis(c, "α")?)),
        2 => {
            notes.push("2-D Radiance data file (ε, β): taken as the α = 1° table".to_string());
            Ok(None)
        }
        _ => Err(SurfaceParseError::new(
            nt.line,
            format!("an r-table data file has 3 dimensions (α, ε, β) or 2 (ε, β), found {ndim}"),
        )),
    }
}

/// Each axis strictly ascending within its range: α in [0°, 90°], ε in [0°, 90°) (or tan ε
/// finite and ≥ 0) with at least 2 values, β in [0°, 180°].
fn check_axes(
    alpha: Option<&Axis>,
    eps: &Axis,
    beta: &Axis,
    tan_axis: bool,
) -> Result<(), SurfaceParseError> {
    let ascending = |v: &[f64]| v.windows(2).all(|w| w[1] > w[0]);
    if let Some(a) = alpha
        && (a.values.iter().any(|v| !(0.0..=90.0).contains(v)) || !ascending(&a.values))
    {
        return Err(SurfaceParseError::new(
            a.line,
            "α values must be strictly ascending within [0°, 90°]",
        ));
    }
    if tan_axis {
        if eps.values.iter().any(|v| !(v.is_finite() && *v >= 0.0)) || !ascending(&eps.values) {
            return Err(SurfaceParseError::new(
                eps.line,
                "tan ε values must be finite, ≥ 0 and strictly ascending",
            ));
        }
    } else if eps.values.iter().any(|v| !(0.0..90.0).contains(v)) || !ascending(&eps.values) {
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
    if beta.values.iter().any(|v| !(0.0..=180.0).contains(v)) || !ascending(&beta.values) {
        return Err(SurfaceParseError::new(
            beta.line,
            "β values must be strictly ascending within [0°, 180°]",
        ));
    }
    Ok(())
}

/// The tan ε axis: as given, or from degrees rounded to the round tangent their printed
/// precision allows ([`tan_from_degrees`]; noted), unless rounding would merge two rows.
fn tan_values(eps: &Axis, tan_axis: bool, notes: &mut Vec<String>) -> Vec<f64> {
    if tan_axis {
        return eps.values.clone();
    }
    let tan: Vec<f64> = eps
        .values
        .iter()
        .zip(&eps.half_ulp)
        .map(|(&e, &h)| tan_from_degrees(e, h))
        .collect();
    if tan.windows(2).any(|w| w[1] <= w[0]) {
        // Rounding merged two rows: keep the plain tangents.
        return eps.values.iter().map(|e| e.to_radians().tan()).collect();
    }
    if tan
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
    tan
}

/// One plane of ε × β values (r × 10⁴, ≥ 0) per α; the count is checked against what the
/// file holds before anything is allocated, and nothing may follow.
fn read_planes(
    c: &mut Cursor,
    alphas: &[f64],
    eps: &Axis,
    beta: &Axis,
    tan_axis: bool,
) -> Result<Vec<AlphaPlane>, SurfaceParseError> {
    let (nt, nb) = (eps.values.len(), beta.values.len());
    let per_plane = nt * nb;
    let total = per_plane * alphas.len();
    let data_line = c.line();
    if total > c.remaining() {
        return Err(SurfaceParseError::new(
            data_line,
            format!(
                "{} α × {nt} ε × {nb} β = {total} values expected from line {data_line}, the file has {}",
                alphas.len(),
                c.remaining()
            ),
        ));
    }
    let mut planes = Vec::with_capacity(alphas.len());
    for &a in alphas {
        let mut r = Vec::with_capacity(per_plane);
        for k in 0..per_plane {
            let (it, ib) = (k / nb, k % nb);
            let what = || {
                let e = if tan_axis {
                    format!("tan ε {}", eps.values[it])
                } else {
                    format!("ε {}°", eps.values[it])
                };
                format!("α {a}°, {e}, β {}°", beta.values[ib])
            };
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
    Ok(planes)
}

/// All-zero planes at either end of the α axis are Radiance padding (see [`write_radiance`]):
/// dropped, keeping at least one plane, and noted. Returns their α (ascending).
fn drop_padding_planes(planes: &mut Vec<AlphaPlane>, notes: &mut Vec<String>) -> Vec<f64> {
    let zero = |p: &AlphaPlane| p.r.iter().all(|&v| v == 0.0);
    let mut dropped = Vec::new();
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
    dropped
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

    /// Under a set cancel flag (crate::cancel) the reader stops with an error saying so;
    /// the same text reads without it.
    #[test]
    fn a_cancelled_read_stops() {
        use std::sync::Arc;
        use std::sync::atomic::AtomicBool;
        let Some(crate::surface::Surface::Table(t)) = crate::surface::Surface::builtin("R3") else {
            panic!("R3 is built in");
        };
        let text = write_radiance(&t, false);
        assert!(read_radiance(&text).is_ok());
        let e = crate::cancel::with_flag(Arc::new(AtomicBool::new(true)), || read_radiance(&text))
            .unwrap_err();
        assert!(e.to_string().contains("cancelled"), "{e}");
    }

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
