//! IES LM-63 reader (editions 1986 — no version line —, 1991 `IESNA91`, 1995, 2002, 2019).
//!
//! Decisions (documented here because the format leaves them open):
//! * **Photometric type**: only type C (field value 1) is read. Types A (3) and B (2) are refused
//!   with an error naming the field: their angle systems would need a conversion that no road
//!   file in our corpus needs, and a silent misreading is worse than a clear refusal.
//! * **Horizontal angle sets** (LM-63-2002 §3.13): one angle (rotational symmetry), 0–90
//!   (quadrant), 0–180 (symmetric about the 0–180 plane), 90–270 (symmetric about the 90–270
//!   plane, legal since LM-63-1995), 0–360 (full). A full set ending before 360° (e.g. 0–359)
//!   is closed with the 0° plane (warning), so the 359°→360° segment exists for interpolation
//!   and integration. Horizontal angle H is stored as model C = H; where the street side lies
//!   is decided by [`Photometry::default_street_side_c`](super::model::Photometry).
//! * **Candela multiplier** is applied to every value; **ballast factor** (and the 1986–1995
//!   ballast-lamp photometric factor) are *not* applied — they are kept in the metadata and a
//!   warning says so when ≠ 1; the model is "the luminaire as rated" with the reference ballast
//!   (TESTCASES.md T1.2 integrates without BF). A scheme applies BF as part of f_Φ (STANDARDS.md §2).
//! * **Absolute photometry** (lumens per lamp = −1): no lamp flux, no LOR; the table is the
//!   luminaire's intensity as measured.
//! * **TILT=INCLUDE**: the tilt table is read and stored. When [`ParseOptions::tilt_angle_deg`]
//!   is given, every intensity is multiplied by the factor interpolated linearly at that angle
//!   (clamped to the table's end values, with a warning when outside); without a tilt angle no
//!   factor is applied (the intensities are as measured, normally factor 1 at the test tilt)
//!   and a warning says so. **`TILT=<file>`** is refused unless the tilt file's contents are
//!   supplied in [`ParseOptions::tilt_data`]; the reader never opens a file named in an upload.
//! * Non-sorted angle lists are sorted together with their data (warning); duplicates are errors.
//!   Negative or non-finite candela values are set to 0 (warning).

use super::lex::{self, Cursor};
use super::model::{Metadata, Photometry, SourceFormat, Symmetry, TiltTable};
use super::symmetry;
use super::validate::{Issue, ParseFailure, ParseOptions, Parsed, ValidationReport};

/// Upper bound on angles per axis: far beyond any real file (0.1° steps over 360° = 3601),
/// low enough that a hostile header cannot make us allocate much.
const MAX_ANGLES: i64 = 100_000;

/// Read an IES LM-63 file. See the module documentation for the rules applied.
pub fn parse_ies(text: &str, opts: &ParseOptions) -> Result<Parsed, ParseFailure> {
    let mut rep = ValidationReport::default();
    match read(text, opts, &mut rep) {
        Ok(p) if rep.errors.is_empty() => Ok(Parsed {
            photometry: p,
            report: rep,
        }),
        Ok(_) => Err(ParseFailure { report: rep }),
        Err(e) => {
            rep.errors.push(e);
            Err(ParseFailure { report: rep })
        }
    }
}

/// The numbers of LM-63-2002 §3.7–§3.8 (the two lines after TILT), each with its source line.
struct Counts {
    n_lamps: (i64, usize),
    lumens: (f64, usize),
    mult: f64,
    nv: usize,
    l_nv: usize,
    nh: usize,
    /// Luminous opening width, length, height in the file's unit.
    opening: [f64; 3],
    unit_m: f64,
    bf: (f64, usize),
    future: (f64, usize),
    watts: (f64, usize),
}

/// The angle lists and the candela table as read (candela multiplier not yet applied).
struct Values {
    va: Vec<(f64, usize)>,
    ha: Vec<(f64, usize)>,
    /// `nh` planes of `nv` values, plane-major.
    raw: Vec<f64>,
}

/// Reader stages in file order (LM-63-2002 §3): version line, keyword header, TILT, counts,
/// angles and values; then the symmetry of the horizontal set, the multiplier and tilt factor,
/// and the metadata.
fn read(text: &str, opts: &ParseOptions, rep: &mut ValidationReport) -> Result<Photometry, Issue> {
    let lines = lex::split_lines(text);
    let (version, header_from, first_line) = read_version(&lines, rep)?;
    let (keywords, tilt_idx, tilt_val) = read_keywords(&lines, header_from)?;
    let tilt_line = lines[tilt_idx].no;
    let end_line = lines.last().map_or(tilt_line, |l| l.no);
    let mut cur = Cursor::new(lex::tokens(&lines[tilt_idx + 1..]), end_line);

    let mut tilt = read_tilt_line(tilt_val, tilt_line, &mut cur, opts, rep)?;
    let counts = read_counts(&mut cur, rep)?;
    let values = read_values(&mut cur, &counts, end_line, rep)?;
    let nv = counts.nv;
    let Values { va, ha, mut raw } = values;
    let (gamma, h) = sort_axes(&va, &ha, &mut raw, nv, rep)?;
    let (sym, h) = horizontal_symmetry(h, &ha, rep)?;
    check_closing_plane(sym, &h, &raw, nv, counts.mult, &ha, rep);

    let scale = counts.mult * tilt_factor(tilt.as_mut(), opts, tilt_line, rep)?;
    for v in &mut raw {
        *v *= scale;
    }
    if lex_close(gamma[0], 0.0) && gamma[nv - 1] < 90.0 - 1e-6 {
        rep.warn(
            Some(va[nv - 1].1),
            "vertical angle",
            format!(
                "vertical angles end at {}° and do not reach 90°: no light is assumed above that",
                gamma[nv - 1]
            ),
        );
    }
    warn_unapplied_factors(&counts, &version, rep);
    warn_missing_keywords(&version, &keywords, first_line, rep);

    let table = symmetry::unfold(sym, &h, gamma, &raw)
        .map_err(|e| Issue::new(Some(counts.l_nv), "candela table", e.0))?;
    let meta = metadata(&counts, keywords, version, tilt, rep);
    let p = Photometry {
        table,
        format: SourceFormat::Ies,
        symmetry: sym,
        meta,
    };
    check_declared_flux(&p, &counts, rep);
    Ok(p)
}

/// Angles equal within 1e-6°.
fn lex_close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6
}

/// Version line (LM-63-2002 §3.1, LM-63-2019 §5.1): the edition and the index of the first
/// header line; files of 1986 have no version line.
fn read_version<'a>(
    lines: &[lex::Line<'a>],
    rep: &mut ValidationReport,
) -> Result<(String, usize, lex::Line<'a>), Issue> {
    let Some(first_idx) = lines.iter().position(|l| !l.text.trim().is_empty()) else {
        return Err(Issue::new(None, "file", "the file is empty"));
    };
    let first_line = lines[first_idx];
    let first: String = first_line
        .text
        .trim()
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect::<String>()
        .to_ascii_uppercase();
    let next = first_idx + 1;
    let version = if first.starts_with("IESNA:LM-63-1995") {
        "LM-63-1995".into()
    } else if first.starts_with("IESNA:LM-63-2002") {
        "LM-63-2002".into()
    } else if first.starts_with("IES:LM-63-2019") {
        "LM-63-2019".into()
    } else if first.starts_with("IESNA91") || first.starts_with("IESNA:LM-63-1991") {
        "LM-63-1991".into()
    } else if first.starts_with("IESNA:LM-63-2019") {
        rep.warn(
            Some(first_line.no),
            "version",
            "\"IESNA:LM-63-2019\" is not a valid identifier: LM-63-2019 files start with \
             \"IES:LM-63-2019\"; the file was read as LM-63-2019",
        );
        "LM-63-2019".into()
    } else if first.starts_with("IESNA") || first.starts_with("IES:") {
        rep.warn(
            Some(first_line.no),
            "version",
            format!(
                "unknown version line \"{}\"; expected IESNA:LM-63-1995, IESNA:LM-63-2002, \
                 IES:LM-63-2019 or IESNA91; read with the common LM-63 layout",
                lex::shorten(first_line.text.trim())
            ),
        );
        lex::shorten(first_line.text.trim())
    } else {
        // LM-63-1986: no version line, free text up to TILT=
        return Ok(("LM-63-1986".into(), first_idx, first_line));
    };
    Ok((version, next, first_line))
}

/// `(KEY, value)` pairs of the header; free text has an empty key.
type Keywords = Vec<(String, String)>;

/// Keyword header (LM-63-2002 §3.2–§3.5): `[KEY] value` lines (`[MORE]` continues the last
/// one) and free text, up to the TILT line. Returns the keywords, the index of the TILT line
/// and its value.
fn read_keywords<'a>(
    lines: &[lex::Line<'a>],
    header_from: usize,
) -> Result<(Keywords, usize, &'a str), Issue> {
    let mut keywords: Keywords = Vec::new();
    for (k, l) in lines.iter().enumerate().skip(header_from) {
        if let Some(v) = lex::tilt_value(l.text) {
            return Ok((keywords, k, v));
        }
        let t = l.text.trim();
        if let Some((key, val)) = t
            .strip_prefix('[')
            .and_then(|rest| rest.find(']').map(|end| (&rest[..end], &rest[end + 1..])))
        {
            let key = key.trim().to_ascii_uppercase();
            let val = val.trim().to_string();
            match keywords.last_mut() {
                Some(last) if key == "MORE" => {
                    if !last.1.is_empty() {
                        last.1.push(' ');
                    }
                    last.1.push_str(&val);
                }
                _ => keywords.push((key, val)),
            }
            continue;
        }
        if !t.is_empty() {
            keywords.push((String::new(), t.to_string()));
        }
    }
    Err(Issue::new(
        lines.last().map(|l| l.no),
        "TILT",
        "no TILT= line found: an IES LM-63 file needs a line TILT=NONE, TILT=INCLUDE or \
         TILT=<file> between the header and the numeric data",
    ))
}

/// TILT (LM-63-2002 §3.6): none, a table included in the file, or a named file whose contents
/// the caller supplied ([`ParseOptions::tilt_data`]; a named file is never opened).
fn read_tilt_line(
    tilt_val: &str,
    tilt_line: usize,
    cur: &mut Cursor<'_>,
    opts: &ParseOptions,
    rep: &mut ValidationReport,
) -> Result<Option<TiltTable>, Issue> {
    let tilt_kind = tilt_val.to_ascii_uppercase();
    if tilt_kind == "NONE" {
        return Ok(None);
    }
    if tilt_kind == "INCLUDE" {
        return read_tilt(cur, "TILT=INCLUDE", rep).map(Some);
    }
    let Some(d) = &opts.tilt_data else {
        return Err(Issue::new(
            Some(tilt_line),
            "TILT",
            format!(
                "TILT={} refers to a separate tilt file; files named inside an upload are \
                 never opened — upload the tilt file's contents together with the \
                 photometry (tilt data), or use a file with TILT=NONE or TILT=INCLUDE",
                lex::shorten(tilt_val)
            ),
        ));
    };
    let tl = lex::split_lines(d);
    let mut tc = Cursor::new(lex::tokens(&tl), tl.last().map_or(1, |l| l.no));
    let t = read_tilt(&mut tc, "TILT file", rep)?;
    if tc.remaining() > 0 {
        rep.warn(
            Some(tc.line()),
            "TILT file",
            format!(
                "{} numbers after the tilt table were ignored",
                tc.remaining()
            ),
        );
    }
    Ok(Some(t))
}

/// The two count lines (LM-63-2002 §3.7–§3.8), each value checked: multiplier > 0, angle
/// counts within [`MAX_ANGLES`], type C photometry only, feet or metres, ballast factor > 0.
fn read_counts(cur: &mut Cursor<'_>, rep: &mut ValidationReport) -> Result<Counts, Issue> {
    let n_lamps = cur.int("number of lamps")?;
    let lumens = cur.num("lumens per lamp")?;
    let (mult, l_mult) = cur.num("candela multiplier")?;
    let (nv, l_nv) = cur.int("number of vertical angles")?;
    let (nh, l_nh) = cur.int("number of horizontal angles")?;
    let ptype = cur.int("photometric type")?;
    let (units, l_units) = cur.int("units type")?;
    let (width, _) = cur.num("luminous width")?;
    let (length, _) = cur.num("luminous length")?;
    let (height, _) = cur.num("luminous height")?;
    let (bf, l_bf) = cur.num("ballast factor")?;
    let future = cur.num("ballast-lamp photometric factor / future use")?;
    let (watts, l_watts) = cur.num("input watts")?;

    if mult <= 0.0 {
        return Err(Issue::new(
            Some(l_mult),
            "candela multiplier",
            format!("the candela multiplier must be greater than 0, found {mult}"),
        ));
    }
    for (n, line, field) in [
        (nv, l_nv, "number of vertical angles"),
        (nh, l_nh, "number of horizontal angles"),
    ] {
        if !(1..=MAX_ANGLES).contains(&n) {
            return Err(Issue::new(
                Some(line),
                field,
                format!("the {field} must be between 1 and {MAX_ANGLES}, found {n}"),
            ));
        }
    }
    check_photometric_type(ptype)?;
    let unit_m = match units {
        1 => 0.3048,
        2 => 1.0,
        _ => {
            return Err(Issue::new(
                Some(l_units),
                "units type",
                format!("the units type must be 1 (feet) or 2 (metres), found {units}"),
            ));
        }
    };
    if bf <= 0.0 {
        return Err(Issue::new(
            Some(l_bf),
            "ballast factor",
            format!(
                "the ballast factor must be greater than 0, found {bf}; the line \"ballast \
                 factor, future use, input watts\" must follow the line with the number of \
                 lamps — is it missing?"
            ),
        ));
    }
    if watts < 0.0 {
        rep.warn(
            Some(l_watts),
            "input watts",
            format!("negative input watts {watts} ignored"),
        );
    }
    Ok(Counts {
        n_lamps,
        lumens,
        mult,
        nv: nv as usize,
        l_nv,
        nh: nh as usize,
        opening: [width, length, height],
        unit_m,
        bf: (bf, l_bf),
        future,
        watts: (watts, l_watts),
    })
}

/// Photometric type (LM-63-2002 §3.8): only type C (1) is read; see the module documentation.
fn check_photometric_type((ptype, l_pt): (i64, usize)) -> Result<(), Issue> {
    let message = match ptype {
        1 => return Ok(()),
        2 => "photometric type 2 (type B, used for floodlights) is not supported: roadlux \
              reads type C photometry (photometric type 1) only"
            .to_string(),
        3 => "photometric type 3 (type A, used for automotive lamps) is not supported: \
              roadlux reads type C photometry (photometric type 1) only"
            .to_string(),
        _ => format!("the photometric type must be 1 (type C), 2 (B) or 3 (A), found {ptype}"),
    };
    Err(Issue::new(Some(l_pt), "photometric type", message))
}

/// Vertical angles, horizontal angles and the candela values (LM-63-2002 §3.9–§3.11). The
/// count is checked against what remains before anything is allocated; negative and
/// non-finite values become 0 with one warning, surplus numbers are ignored with a warning.
fn read_values(
    cur: &mut Cursor<'_>,
    c: &Counts,
    end_line: usize,
    rep: &mut ValidationReport,
) -> Result<Values, Issue> {
    let (nv, nh) = (c.nv, c.nh);
    let needed = nv
        .checked_mul(nh)
        .and_then(|x| x.checked_add(nv + nh))
        .unwrap_or(usize::MAX);
    if cur.remaining() < needed {
        return Err(Issue::new(
            Some(end_line),
            "candela values",
            format!(
                "the file ends too early: {nv} vertical angles + {nh} horizontal angles + \
                 {nv} × {nh} candela values = {needed} numbers are expected after line {}, \
                 but only {} follow",
                c.watts.1,
                cur.remaining()
            ),
        ));
    }
    let mut va = Vec::with_capacity(nv);
    for _ in 0..nv {
        va.push(cur.num("vertical angle")?);
    }
    let mut ha = Vec::with_capacity(nh);
    for _ in 0..nh {
        ha.push(cur.num("horizontal angle")?);
    }
    let raw = read_candela(cur, nv * nh, rep)?;
    if cur.remaining() > 0 {
        rep.warn(
            Some(cur.line()),
            "candela values",
            format!(
                "{} values after the candela table (from this line on) were ignored; check the \
                 angle counts on line {}",
                cur.remaining(),
                c.l_nv
            ),
        );
    }
    Ok(Values { va, ha, raw })
}

/// `n` candela values; negative and non-finite ones are set to 0 with one warning naming the
/// first such line.
fn read_candela(
    cur: &mut Cursor<'_>,
    n: usize,
    rep: &mut ValidationReport,
) -> Result<Vec<f64>, Issue> {
    let mut raw = Vec::with_capacity(n);
    let (mut n_neg, mut n_nan, mut first_bad) = (0usize, 0usize, None);
    for _ in 0..n {
        let (v, line) = cur.raw("candela value")?;
        let v = if !v.is_finite() {
            n_nan += 1;
            first_bad.get_or_insert(line);
            0.0
        } else if v < 0.0 {
            n_neg += 1;
            first_bad.get_or_insert(line);
            0.0
        } else {
            v
        };
        raw.push(v);
    }
    if n_neg + n_nan > 0 {
        rep.warn(
            first_bad,
            "candela values",
            format!(
                "{n_neg} negative and {n_nan} non-finite candela values were set to 0 (first on \
                 this line)"
            ),
        );
    }
    Ok(raw)
}

/// Both angle lists checked (range, duplicates) and sorted ascending together with their
/// candela values (warning when they were not). Returns γ and H in ascending order.
fn sort_axes(
    va: &[(f64, usize)],
    ha: &[(f64, usize)],
    raw: &mut [f64],
    nv: usize,
    rep: &mut ValidationReport,
) -> Result<(Vec<f64>, Vec<f64>), Issue> {
    let perm_v = lex::check_axis(va, "vertical angle", 0.0, 180.0)?;
    let perm_h = lex::check_axis(ha, "horizontal angle", 0.0, 360.0)?;
    let mut gamma: Vec<f64> = va.iter().map(|x| x.0).collect();
    let mut h: Vec<f64> = ha.iter().map(|x| x.0).collect();
    if let Some(p) = &perm_v {
        rep.warn(
            Some(va[0].1),
            "vertical angle",
            "vertical angles are not in ascending order; they were sorted together with the \
             candela values",
        );
        gamma = p.iter().map(|&i| va[i].0).collect();
        for row in raw.chunks_mut(nv) {
            let old = row.to_vec();
            for (k, &i) in p.iter().enumerate() {
                row[k] = old[i];
            }
        }
    }
    if let Some(p) = &perm_h {
        rep.warn(
            Some(ha[0].1),
            "horizontal angle",
            "horizontal angles are not in ascending order; they were sorted together with their \
             candela planes",
        );
        h = p.iter().map(|&i| ha[i].0).collect();
        let old = raw.to_vec();
        for (k, &i) in p.iter().enumerate() {
            raw[k * nv..(k + 1) * nv].copy_from_slice(&old[i * nv..(i + 1) * nv]);
        }
    }
    Ok((gamma, h))
}

/// The symmetry a type C horizontal set declares (LM-63-2002 §3.13; module documentation).
/// A single angle becomes H = [0].
fn horizontal_symmetry(
    h: Vec<f64>,
    ha: &[(f64, usize)],
    rep: &mut ValidationReport,
) -> Result<(Symmetry, Vec<f64>), Issue> {
    let close = lex_close;
    let nh = h.len();
    let (h0, hl) = (h[0], h[nh - 1]);
    let sym = if nh == 1 {
        if !close(h0, 0.0) {
            rep.warn(
                Some(ha[0].1),
                "horizontal angle",
                format!("a single horizontal angle should be 0°, found {h0}°; read as rotationally symmetric"),
            );
        }
        return Ok((Symmetry::Rotational, vec![0.0]));
    } else if close(h0, 0.0) && close(hl, 90.0) {
        Symmetry::Quadrant
    } else if close(h0, 0.0) && close(hl, 180.0) {
        Symmetry::C0C180
    } else if close(h0, 90.0) && close(hl, 270.0) {
        Symmetry::C90C270
    } else if close(h0, 0.0) && close(hl, 360.0) {
        Symmetry::None
    } else if close(h0, 0.0) && hl > 180.0 {
        rep.warn(
            Some(ha[nh - 1].1),
            "horizontal angle",
            format!(
                "horizontal angles end at {hl}° without a 360° plane; the circle is closed with \
                 the 0° plane (I between {hl}° and 360° interpolated towards the 0° plane)"
            ),
        );
        Symmetry::None
    } else {
        return Err(Issue::new(
            Some(ha[0].1),
            "horizontal angle",
            format!(
                "horizontal angles {h0}°–{hl}° are not a valid type C set: expected a single \
                 angle 0°, or 0°–90°, 0°–180°, 90°–270° or 0°–360°"
            ),
        ));
    };
    Ok((sym, h))
}

/// A full set's 360° plane should repeat the 0° plane; the 0° plane is used for both, with a
/// warning giving the largest difference (cd, multiplier applied).
fn check_closing_plane(
    sym: Symmetry,
    h: &[f64],
    raw: &[f64],
    nv: usize,
    mult: f64,
    ha: &[(f64, usize)],
    rep: &mut ValidationReport,
) {
    let nh = h.len();
    if !(matches!(sym, Symmetry::None) && lex_close(h[nh - 1], 360.0)) {
        return;
    }
    let last = &raw[(nh - 1) * nv..];
    let dmax = raw[..nv]
        .iter()
        .zip(last)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    if dmax > 0.0 {
        rep.warn(
            Some(ha[nh - 1].1),
            "horizontal angle",
            format!(
                "the 360° plane differs from the 0° plane by up to {:.3} cd; the 0° plane is \
                 used for both so that the distribution is continuous across 0°/360°",
                dmax * mult
            ),
        );
    }
}

/// The tilt factor applied to every intensity (module documentation, TILT=INCLUDE): the
/// table interpolated at the caller's tilt angle, 1 when there is no table or no angle.
fn tilt_factor(
    tilt: Option<&mut TiltTable>,
    opts: &ParseOptions,
    tilt_line: usize,
    rep: &mut ValidationReport,
) -> Result<f64, Issue> {
    let Some(t) = tilt else {
        return Ok(1.0);
    };
    match opts.tilt_angle_deg {
        Some(a) if !a.is_finite() => Err(Issue::new(
            None,
            "tilt angle",
            format!("the tilt angle must be a finite number of degrees, found {a}"),
        )),
        Some(a) => {
            let f = t.factor_at(a);
            let (lo, hi) = (t.angles_deg[0], t.angles_deg[t.angles_deg.len() - 1]);
            if a < lo || a > hi {
                rep.warn(
                    Some(tilt_line),
                    "TILT",
                    format!(
                        "tilt angle {a}° is outside the tilt table ({lo}°–{hi}°); the end \
                         factor {f} was used"
                    ),
                );
            }
            t.applied = Some((a, f));
            Ok(f)
        }
        None => {
            rep.warn(
                Some(tilt_line),
                "TILT",
                "the file has a tilt table but no tilt angle was given: intensities are used as \
                 measured (no tilt factor applied)",
            );
            Ok(1.0)
        }
    }
}

/// Whether the 1986–1995 ballast-lamp photometric factor is a factor (later editions call the
/// field "future use").
fn has_ballast_lamp_factor(version: &str) -> bool {
    matches!(version, "LM-63-1986" | "LM-63-1991" | "LM-63-1995")
}

/// Ballast factor and ballast-lamp factor are kept, not applied (module documentation).
fn warn_unapplied_factors(c: &Counts, version: &str, rep: &mut ValidationReport) {
    let (bf, l_bf) = c.bf;
    if bf != 1.0 {
        rep.warn(
            Some(l_bf),
            "ballast factor",
            format!(
                "ballast factor {bf} is not applied to the intensities (they are for the \
                 reference ballast); apply it as a flux factor in the scheme if wanted"
            ),
        );
    }
    let (future, l_future) = c.future;
    if has_ballast_lamp_factor(version) && future != 1.0 {
        rep.warn(
            Some(l_future),
            "ballast-lamp photometric factor",
            format!("ballast-lamp photometric factor {future} is not applied to the intensities"),
        );
    }
}

/// LM-63-2019 §5.2: the keywords every file must carry.
fn warn_missing_keywords(
    version: &str,
    keywords: &[(String, String)],
    first_line: lex::Line<'_>,
    rep: &mut ValidationReport,
) {
    if version != "LM-63-2019" {
        return;
    }
    for k in ["TEST", "TESTLAB", "ISSUEDATE", "MANUFAC"] {
        if !keywords.iter().any(|(key, _)| key == k) {
            rep.warn(
                Some(first_line.no),
                "keywords",
                format!("LM-63-2019 requires the keyword [{k}], which is missing"),
            );
        }
    }
}

/// Metadata from the keywords and counts: lumens ≤ 0 is absolute photometry (LM-63-2002 §3.7).
fn metadata(
    c: &Counts,
    keywords: Keywords,
    version: String,
    tilt: Option<TiltTable>,
    rep: &mut ValidationReport,
) -> Metadata {
    let kw = |k: &str| {
        keywords
            .iter()
            .find(|(key, v)| key == k && !v.is_empty())
            .map(|(_, v)| v.clone())
    };
    let (lumens, l_lumens) = c.lumens;
    let (n_lamps, l_lamps) = c.n_lamps;
    let absolute = lumens <= 0.0;
    if absolute && lumens != -1.0 {
        rep.warn(
            Some(l_lumens),
            "lumens per lamp",
            format!("lumens per lamp {lumens} ≤ 0 read as absolute photometry (the standard value is −1)"),
        );
    }
    if n_lamps < 1 {
        rep.warn(
            Some(l_lamps),
            "number of lamps",
            format!("the number of lamps should be at least 1, found {n_lamps}"),
        );
    }
    let lamp_count = n_lamps.clamp(1, u32::MAX as i64) as u32;
    let [width, length, height] = c.opening;
    let watts = c.watts.0;
    let pre2002 = has_ballast_lamp_factor(&version);
    Metadata {
        manufacturer: kw("MANUFAC").unwrap_or_default(),
        luminaire: kw("LUMINAIRE")
            .or_else(|| kw("LUMCAT"))
            .or_else(|| kw(""))
            .unwrap_or_default(),
        lamp_flux_lm: (!absolute).then_some(lumens * lamp_count as f64),
        input_watts: (watts > 0.0).then_some(watts),
        dimensions_m: Some([
            length.abs() * c.unit_m,
            width.abs() * c.unit_m,
            height.abs() * c.unit_m,
        ]),
        tilt_during_measurement_deg: 0.0,
        declared_lor: None,
        keywords,
        ies_version: Some(version),
        absolute_photometry: absolute,
        lamp_count: Some(lamp_count),
        candela_multiplier: Some(c.mult),
        ballast_factor: Some(c.bf.0),
        ballast_lamp_factor: pre2002.then_some(c.future.0),
        lamp_sets: Vec::new(),
        tilt,
        declared_dff: None,
        ldt_ityp: None,
    }
}

/// The table's flux (0°–180°) against the declared lamp lumens: more than 2 % above is
/// impossible for a luminaire (the field is probably per LED), more than 2 % below is a
/// light output ratio < 1 (normal for lamps, suspicious for LED luminaires).
fn check_declared_flux(p: &Photometry, c: &Counts, rep: &mut ValidationReport) {
    let Some(lamp) = p.meta.lamp_flux_lm else {
        return;
    };
    let (lumens, l_lumens) = c.lumens;
    let lamp_count = p.meta.lamp_count.unwrap_or(1);
    let flux = super::derive::flux_between(&p.table, 0.0, 180.0);
    let r = flux / lamp;
    if r > 1.02 {
        rep.warn(
            Some(l_lumens),
            "lumens per lamp",
            format!(
                "the candela table integrates to {flux:.0} lm, {:.0} % more than the declared \
                 lamp lumens ({lamp_count} × {lumens} = {lamp:.1} lm): a luminaire cannot emit \
                 more than its lamps, so the lumens field is probably per LED or wrong; the \
                 intensities are used as tabulated",
                (r - 1.0) * 100.0
            ),
        );
    } else if r < 0.98 {
        rep.warn(
            Some(l_lumens),
            "lumens per lamp",
            format!(
                "the candela table integrates to {flux:.0} lm, {:.0} % less than the declared \
                 lamp lumens ({lamp:.1} lm), i.e. LOR = {r:.3}: normal for a lamp in a \
                 housing, suspicious for an LED luminaire (LOR = 1)",
                (1.0 - r) * 100.0
            ),
        );
    }
}

fn read_tilt(
    cur: &mut Cursor<'_>,
    ctx: &str,
    rep: &mut ValidationReport,
) -> Result<TiltTable, Issue> {
    let (geometry, l_geo) = cur.int(&format!("{ctx} lamp-to-luminaire geometry"))?;
    if !(1..=3).contains(&geometry) {
        rep.warn(
            Some(l_geo),
            ctx,
            format!("lamp-to-luminaire geometry should be 1, 2 or 3, found {geometry}"),
        );
    }
    let (n, l_n) = cur.int(&format!("{ctx} number of tilt angles"))?;
    if n < 1 || (n as u128) * 2 > cur.remaining() as u128 {
        return Err(Issue::new(
            Some(l_n),
            ctx,
            format!(
                "the number of tilt angles must be at least 1 and be followed by that many angles \
                 and that many factors; found {n} with {} numbers after it",
                cur.remaining()
            ),
        ));
    }
    let n = n as usize;
    let mut angles = Vec::with_capacity(n);
    for _ in 0..n {
        angles.push(cur.num(&format!("{ctx} tilt angle"))?);
    }
    let mut factors = Vec::with_capacity(n);
    for _ in 0..n {
        let (f, line) = cur.num(&format!("{ctx} tilt factor"))?;
        if f < 0.0 {
            return Err(Issue::new(
                Some(line),
                ctx,
                format!("tilt multiplying factors must be ≥ 0, found {f}"),
            ));
        }
        factors.push(f);
    }
    if let Some(w) = angles.windows(2).find(|w| w[1].0 <= w[0].0) {
        return Err(Issue::new(
            Some(w[1].1),
            ctx,
            format!(
                "tilt angles must be strictly ascending; {}° follows {}°",
                w[1].0, w[0].0
            ),
        ));
    }
    Ok(TiltTable {
        geometry,
        angles_deg: angles.into_iter().map(|a| a.0).collect(),
        factors,
        applied: None,
    })
}
