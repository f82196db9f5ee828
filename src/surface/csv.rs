//! Our CSV layout of r-tables (the one of `tables/*.csv`): a header `tan_gamma\beta,<β values>`,
//! then one row per tan ε: `tan ε, r × 10⁴ …`. Lines starting with `#` are comments; a few of them
//! carry metadata as `# key: value` — `name`, `q0`, `condition` (dry/wet), `system` (R/C/N/W),
//! `provenance`, and `alpha` (degrees) before a header to start another α plane with the same axes.
//! Values: r × 10⁴ (STANDARDS.md §3.1); "not defined" cells are 0.

use super::text::{fmt_e4, lines, parse_number, parse_number_with, shorten};
use super::{AlphaPlane, ClassSystem, Condition, RTable, SurfaceParseError};

/// Metadata read from `# key: value` comment lines.
#[derive(Debug, Default, Clone)]
pub(crate) struct Meta {
    pub name: Option<String>,
    pub q0: Option<f64>,
    pub condition: Option<Condition>,
    pub system: Option<ClassSystem>,
    pub provenance: Option<String>,
}

/// A raw grid as written in the file (values not divided by 10⁴).
#[derive(Debug, Clone)]
pub(crate) struct Grid {
    pub tan: Vec<f64>,
    pub beta: Vec<f64>,
    /// (α in degrees, values tan-ε-major).
    pub planes: Vec<(f64, Vec<f64>)>,
    pub meta: Meta,
}

/// Most columns / rows a reader accepts (the standard grid has 20 × 29).
pub(crate) const MAX_AXIS: usize = 10_000;

struct PlaneBuf {
    alpha: f64,
    header_line: usize,
    beta: Vec<f64>,
    tan: Vec<(usize, f64)>,
    values: Vec<f64>,
}

/// Read the grid(s) of a CSV file. `allow_negative` is for weight tables (the Q0 weights have
/// negative entries); r-tables must be ≥ 0.
pub(crate) fn read_grid(text: &str, allow_negative: bool) -> Result<Grid, SurfaceParseError> {
    let lines = lines(text);
    let mut meta = Meta::default();
    let mut pending_alpha: Option<(usize, f64)> = None;
    let mut planes: Vec<PlaneBuf> = Vec::new();
    let mut last_line = 1;

    for (k, &(ln, raw)) in lines.iter().enumerate() {
        if k.is_multiple_of(crate::cancel::EVERY) && crate::cancel::cancelled() {
            return Err(SurfaceParseError::new(
                ln,
                "reading was cancelled (the request's time limit passed or the client left)",
            ));
        }
        last_line = ln;
        let l = raw.trim();
        if l.is_empty() {
            continue;
        }
        if let Some(c) = l.strip_prefix('#') {
            read_comment(c, ln, &mut meta, &mut pending_alpha)?;
            continue;
        }
        let cells: Vec<&str> = l.split(',').map(str::trim).collect();
        if cells[0].parse::<f64>().is_err() {
            let plane = read_header(&cells, l, ln, pending_alpha.take(), &planes)?;
            planes.push(plane);
            continue;
        }
        let Some(p) = planes.last_mut() else {
            return Err(SurfaceParseError::new(
                ln,
                "a data row before the header `tan_gamma\\beta,<β values>`",
            ));
        };
        read_row(&cells, ln, p, allow_negative)?;
    }

    if let Some((ln, _)) = pending_alpha {
        return Err(SurfaceParseError::new(
            ln,
            "an `# alpha:` line with no table after it",
        ));
    }
    check_planes(&planes, last_line)?;
    let first = &planes[0];
    let tan = first.tan.iter().map(|x| x.1).collect();
    let beta = first.beta.clone();
    Ok(Grid {
        tan,
        beta,
        planes: planes.into_iter().map(|p| (p.alpha, p.values)).collect(),
        meta,
    })
}

/// A `#` line: `# key: value` metadata (module documentation) or an ordinary comment. An
/// `alpha` line is held until the header it announces.
fn read_comment(
    c: &str,
    ln: usize,
    meta: &mut Meta,
    pending_alpha: &mut Option<(usize, f64)>,
) -> Result<(), SurfaceParseError> {
    let Some((k, v)) = c.split_once(':') else {
        return Ok(());
    };
    let v = v.trim();
    match k.trim().to_ascii_lowercase().as_str() {
        "name" => meta.name = Some(v.to_string()),
        "provenance" => meta.provenance = Some(v.to_string()),
        "q0" => {
            let q = parse_number(v, ln, "q0")?;
            if q <= 0.0 {
                return Err(SurfaceParseError::new(
                    ln,
                    format!("q0 must be > 0 (sr⁻¹), found {q}"),
                ));
            }
            meta.q0 = Some(q);
        }
        "condition" => meta.condition = Some(parse_condition(v, ln)?),
        "system" => meta.system = Some(parse_system(v, ln)?),
        "alpha" => {
            let a = parse_number(v, ln, "alpha")?;
            if !(0.0..=90.0).contains(&a) {
                return Err(SurfaceParseError::new(
                    ln,
                    format!("alpha must be within [0°, 90°], found {a}"),
                ));
            }
            *pending_alpha = Some((ln, a));
        }
        _ => {} // an ordinary comment
    }
    Ok(())
}

/// A header line `tan_gamma\beta,<β values>` starts an α plane: β strictly ascending within
/// [0°, 180°]; α from the `# alpha:` line before it (1° for a lone first table), not repeated.
fn read_header(
    cells: &[&str],
    l: &str,
    ln: usize,
    alpha: Option<(usize, f64)>,
    planes: &[PlaneBuf],
) -> Result<PlaneBuf, SurfaceParseError> {
    if cells.len() < 2 {
        return Err(SurfaceParseError::new(
            ln,
            format!(
                "expected a header `tan_gamma\\beta,<β values>`, found `{}`",
                shorten(l)
            ),
        ));
    }
    if cells.len() - 1 > MAX_AXIS {
        return Err(SurfaceParseError::new(
            ln,
            format!("too many β columns ({} > {MAX_AXIS})", cells.len() - 1),
        ));
    }
    let mut beta = Vec::with_capacity(cells.len() - 1);
    for (j, c) in cells[1..].iter().enumerate() {
        beta.push(parse_number(c, ln, &format!("β column {}", j + 1))?);
    }
    if beta[0] < 0.0 || beta[beta.len() - 1] > 180.0 || beta.windows(2).any(|w| w[1] <= w[0]) {
        return Err(SurfaceParseError::new(
            ln,
            "β values must be strictly ascending within [0°, 180°]",
        ));
    }
    let alpha = match (alpha, planes.is_empty()) {
        (Some((_, a)), _) => a,
        (None, true) => 1.0,
        (None, false) => {
            return Err(SurfaceParseError::new(
                ln,
                "a second table header needs an `# alpha: <degrees>` line before it",
            ));
        }
    };
    if let Some(p) = planes.iter().find(|p| p.alpha == alpha) {
        return Err(SurfaceParseError::new(
            ln,
            format!(
                "α = {alpha}° appears twice (first table at line {})",
                p.header_line
            ),
        ));
    }
    Ok(PlaneBuf {
        alpha,
        header_line: ln,
        beta,
        tan: Vec::new(),
        values: Vec::new(),
    })
}

/// A data row `tan ε, r × 10⁴ …` of the current plane: one value per β column, tan ε ≥ 0 and
/// ascending, values ≥ 0 unless `allow_negative`.
fn read_row(
    cells: &[&str],
    ln: usize,
    p: &mut PlaneBuf,
    allow_negative: bool,
) -> Result<(), SurfaceParseError> {
    if cells.len() != p.beta.len() + 1 {
        return Err(SurfaceParseError::new(
            ln,
            format!(
                "the row has {} value(s) after tan ε, the header has {} β column(s)",
                cells.len() - 1,
                p.beta.len()
            ),
        ));
    }
    let t = parse_number(cells[0], ln, "tan ε")?;
    if t < 0.0 {
        return Err(SurfaceParseError::new(
            ln,
            format!("tan ε must be ≥ 0, found {t}"),
        ));
    }
    if let Some(&(_, prev)) = p.tan.last()
        && t <= prev
    {
        return Err(SurfaceParseError::new(
            ln,
            format!("tan ε must ascend: {t} follows {prev}"),
        ));
    }
    if p.tan.len() >= MAX_AXIS {
        return Err(SurfaceParseError::new(
            ln,
            format!("too many tan ε rows (> {MAX_AXIS})"),
        ));
    }
    p.tan.push((ln, t));
    for (j, c) in cells[1..].iter().enumerate() {
        let what = || format!("tan ε {t}, β {}°", p.beta[j]);
        let v = parse_number_with(c, ln, what)?;
        if v < 0.0 && !allow_negative {
            return Err(SurfaceParseError::new(
                ln,
                format!("{}: r × 10⁴ must be ≥ 0, found {v}", what()),
            ));
        }
        p.values.push(v);
    }
    Ok(())
}

/// At least one plane; every plane has ≥ 2 tan ε rows and the same axes as the first.
fn check_planes(planes: &[PlaneBuf], last_line: usize) -> Result<(), SurfaceParseError> {
    let Some(first) = planes.first() else {
        return Err(SurfaceParseError::new(
            last_line,
            "no table found: expected a header `tan_gamma\\beta,<β values>` and data rows",
        ));
    };
    for p in planes {
        if p.tan.len() < 2 {
            return Err(SurfaceParseError::new(
                p.header_line,
                format!(
                    "the table at line {} has {} tan ε row(s); at least 2 are needed",
                    p.header_line,
                    p.tan.len()
                ),
            ));
        }
        if p.beta != first.beta {
            return Err(SurfaceParseError::new(
                p.header_line,
                format!(
                    "the β columns differ from those of the first table (line {})",
                    first.header_line
                ),
            ));
        }
        let same_tan =
            p.tan.len() == first.tan.len() && p.tan.iter().zip(&first.tan).all(|(a, b)| a.1 == b.1);
        if !same_tan {
            let ln = p
                .tan
                .iter()
                .zip(&first.tan)
                .find(|(a, b)| a.1 != b.1)
                .map(|(a, _)| a.0)
                .unwrap_or(p.header_line);
            return Err(SurfaceParseError::new(
                ln,
                format!(
                    "the tan ε rows differ from those of the first table (line {})",
                    first.header_line
                ),
            ));
        }
    }
    Ok(())
}

fn parse_condition(v: &str, ln: usize) -> Result<Condition, SurfaceParseError> {
    match v.to_ascii_lowercase().as_str() {
        "dry" => Ok(Condition::Dry),
        "wet" => Ok(Condition::Wet),
        _ => Err(SurfaceParseError::new(
            ln,
            format!("condition must be `dry` or `wet`, found `{}`", shorten(v)),
        )),
    }
}

pub(crate) fn parse_condition_line(v: &str, ln: usize) -> Result<Condition, SurfaceParseError> {
    parse_condition(v.trim(), ln)
}

fn parse_system(v: &str, ln: usize) -> Result<ClassSystem, SurfaceParseError> {
    match v.to_ascii_uppercase().as_str() {
        "R" => Ok(ClassSystem::R),
        "C" => Ok(ClassSystem::C),
        "N" => Ok(ClassSystem::N),
        "W" => Ok(ClassSystem::W),
        _ => Err(SurfaceParseError::new(
            ln,
            format!("system must be R, C, N or W, found `{}`", shorten(v)),
        )),
    }
}

/// The classification system a table name like `R3`, `CIE C2` or `C2W4` points to: the last
/// word, if it is a CIE class name (R1–R4, C1–C2, N1–N4, W1–W4; `C2W3` → W).
pub(crate) fn system_from_name(name: &str) -> Option<ClassSystem> {
    let w = name.split_whitespace().last()?.to_ascii_uppercase();
    let w = w
        .strip_prefix("C2")
        .filter(|r| r.starts_with('W'))
        .unwrap_or(&w);
    let (letter, digit) = (w.chars().next()?, w.get(1..)?);
    let ok = |max: u8| digit.len() == 1 && (b'1'..=b'0' + max).contains(&digit.as_bytes()[0]);
    match letter {
        'R' if ok(4) => Some(ClassSystem::R),
        'C' if ok(2) => Some(ClassSystem::C),
        'N' if ok(4) => Some(ClassSystem::N),
        'W' if ok(4) => Some(ClassSystem::W),
        _ => None,
    }
}

/// Read an r-table from our CSV layout. Values in the file are r × 10⁴; the model holds sr⁻¹.
pub fn read_csv(text: &str) -> Result<RTable, SurfaceParseError> {
    let g = read_grid(text, false)?;
    let planes = g
        .planes
        .into_iter()
        .map(|(alpha_deg, v)| AlphaPlane {
            alpha_deg,
            r: v.into_iter().map(|x| x / 1e4).collect(),
        })
        .collect();
    let name = g.meta.name.clone().unwrap_or_default();
    let mut t =
        RTable::new(name, g.tan, g.beta, planes).map_err(|e| SurfaceParseError::new(1, e.0))?;
    t.q0_nominal = g.meta.q0;
    if let Some(c) = g.meta.condition {
        t.condition = c;
    }
    t.class_system = g.meta.system.or_else(|| system_from_name(&t.name));
    t.provenance = g.meta.provenance.unwrap_or_default();
    Ok(t)
}

/// Write a table in our CSV layout (r × 10⁴ with up to 6 decimals). Metadata go into
/// `# key: value` comment lines; a table with more than one α plane, or whose only plane is not
/// at α = 1°, gets an `# alpha:` line before each block. [`read_csv`] reads the result back to the
/// same values (exactly, for tables that came from files with ≤ 6 decimals).
pub fn write_csv(t: &RTable) -> String {
    let one_line = |s: &str| s.replace(['\r', '\n'], " ");
    let mut out = String::new();
    if !t.name.is_empty() {
        out.push_str(&format!("# name: {}\n", one_line(&t.name)));
    }
    out.push_str(&format!("# condition: {}\n", t.condition.as_str()));
    if let Some(s) = t.class_system {
        out.push_str(&format!("# system: {}\n", s.as_str()));
    }
    if let Some(q) = t.q0_nominal {
        out.push_str(&format!("# q0: {q}\n"));
    }
    if !t.provenance.is_empty() {
        out.push_str(&format!("# provenance: {}\n", one_line(&t.provenance)));
    }
    let tagged = t.planes().len() > 1 || t.planes()[0].alpha_deg != 1.0;
    let nb = t.beta().len();
    for p in t.planes() {
        if tagged {
            out.push_str(&format!("# alpha: {}\n", p.alpha_deg));
        }
        out.push_str("tan_gamma\\beta");
        for b in t.beta() {
            out.push_str(&format!(",{b}"));
        }
        out.push('\n');
        for (i, te) in t.tan_eps().iter().enumerate() {
            out.push_str(&format!("{te}"));
            for v in &p.r[i * nb..(i + 1) * nb] {
                out.push(',');
                out.push_str(&fmt_e4(*v));
            }
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_point_to_systems() {
        assert_eq!(system_from_name("R3"), Some(ClassSystem::R));
        assert_eq!(system_from_name("CIE C2"), Some(ClassSystem::C));
        assert_eq!(system_from_name("c2w4"), Some(ClassSystem::W));
        assert_eq!(system_from_name("C3"), None);
        assert_eq!(system_from_name("R33"), None);
        assert_eq!(system_from_name("my road"), None);
        assert_eq!(system_from_name(""), None);
    }
}
