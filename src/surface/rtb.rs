//! DIALux `RTable.v2` files (`.rtb`), layout from `../shared/photometry/SOURCES.md` (last
//! section) and STANDARDS.md §8.3: line 1 `RTable.v2`, line 2 the name (`CIE R3`), line 3 the
//! condition (`dry`), then the count of tan γ values and the values, the count of β values and
//! the values, Q0, and count(β) × count(tan) values r × 10⁴ **β-major** (all tan γ of β = 0°,
//! then of β = 2°, …); blank CIE cells are written as 0.0. After line 3 the reader only cares
//! about the order of whitespace-separated numbers, not how they are spread over lines.
//! No real vendor file was available here: the layout is as documented, unverified on a file.

use super::csv::{MAX_AXIS, parse_condition_line, system_from_name};
use super::text::{Cursor, lines, shorten, tokens};
use super::{AlphaPlane, RTable, SurfaceParseError};

/// The first line of an `.rtb` file.
pub const RTB_MAGIC: &str = "RTable.v2";

/// Read a DIALux `RTable.v2` file.
pub fn read_rtb(text: &str) -> Result<RTable, SurfaceParseError> {
    let all = lines(text);
    let mut it = all.iter().copied().skip_while(|(_, l)| l.trim().is_empty());
    let Some((l1, magic)) = it.next() else {
        return Err(SurfaceParseError::new(
            1,
            "empty file: expected `RTable.v2`",
        ));
    };
    if magic.trim() != RTB_MAGIC {
        return Err(SurfaceParseError::new(
            l1,
            format!(
                "expected `{RTB_MAGIC}` on the first line, found `{}`",
                shorten(magic.trim())
            ),
        ));
    }
    let Some((l2, name)) = it.next() else {
        return Err(SurfaceParseError::new(
            l1,
            "the file ends before the table name (line 2)",
        ));
    };
    let Some((l3, cond)) = it.next() else {
        return Err(SurfaceParseError::new(
            l2,
            "the file ends before the condition (line 3)",
        ));
    };
    let condition = parse_condition_line(cond, l3)?;
    let rest: Vec<(usize, &str)> = it.collect();
    let last_line = rest.last().map(|l| l.0).unwrap_or(l3);
    let mut c = Cursor::new(tokens(&rest, false), last_line);

    let (nt, _) = c.count("the number of tan γ values", MAX_AXIS)?;
    let tan_line = c.line();
    let mut tan = Vec::with_capacity(nt.min(c.remaining()));
    for i in 0..nt {
        tan.push(c.number_with(|| format!("tan γ value {}", i + 1))?.0);
    }
    if nt < 2 || tan[0] < 0.0 || tan.windows(2).any(|w| w[1] <= w[0]) {
        return Err(SurfaceParseError::new(
            tan_line,
            "tan γ values must be ≥ 0, strictly ascending, at least 2",
        ));
    }
    let (nb, _) = c.count("the number of β values", MAX_AXIS)?;
    let beta_line = c.line();
    let mut beta = Vec::with_capacity(nb.min(c.remaining()));
    for i in 0..nb {
        beta.push(c.number_with(|| format!("β value {}", i + 1))?.0);
    }
    if beta[0] < 0.0 || beta[nb - 1] > 180.0 || beta.windows(2).any(|w| w[1] <= w[0]) {
        return Err(SurfaceParseError::new(
            beta_line,
            "β values must be strictly ascending within [0°, 180°]",
        ));
    }
    let (q0, qt) = c.number("q0")?;
    if q0 <= 0.0 {
        return Err(SurfaceParseError::new(
            qt.line,
            format!("q0 must be > 0 (sr⁻¹), found {q0}"),
        ));
    }
    let total = nt * nb;
    if total > c.remaining() {
        return Err(SurfaceParseError::new(
            c.line(),
            format!(
                "{nb} β × {nt} tan γ = {total} values expected, the file has {}",
                c.remaining()
            ),
        ));
    }
    let mut r = vec![0.0; total];
    for ib in 0..nb {
        for it in 0..nt {
            let what = || format!("β {}°, tan γ {}", beta[ib], tan[it]);
            let (v, t) = c.number_with(what)?;
            if v < 0.0 {
                return Err(SurfaceParseError::new(
                    t.line,
                    format!("{}: r × 10⁴ must be ≥ 0, found {v}", what()),
                ));
            }
            // The model is tan-ε-major.
            r[it * nb + ib] = v / 1e4;
        }
    }
    c.finish(&format!("{total} table values"))?;
    let name = name.trim().to_string();
    let mut t = RTable::new(name, tan, beta, vec![AlphaPlane { alpha_deg: 1.0, r }])
        .map_err(|e| SurfaceParseError::new(l1, e.0))?;
    t.q0_nominal = Some(q0);
    t.condition = condition;
    t.class_system = system_from_name(&t.name);
    t.notes
        .push("DIALux RTable.v2: observation angle taken as α = 1°".to_string());
    Ok(t)
}
