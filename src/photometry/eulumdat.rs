//! EULUMDAT (.ldt) reader.
//!
//! Decisions:
//! * **Which lamp set scales the cd/klm table: set 1.** EULUMDAT gives intensities per 1000 lm
//!   of lamp flux for the lamps the luminaire was measured with; the standard set is the first.
//!   Further sets describe alternative equipment for the same optic (the Philips TownGuide file
//!   lists LED110 9 408 lm/72 W *or* LED120 10 080 lm/79 W; they cannot both be fitted), so
//!   summing them would overstate the flux. All sets are kept in [`Metadata::lamp_sets`] so a
//!   scheme can pick another one as a flux factor Φ_k / Φ_1; a warning lists them.
//! * **Negative lamp count = absolute photometry** (−1 in BEGA, −2 in the ACME test file): the
//!   set's flux field then holds the luminaire flux the cd/klm values refer to; scaling is the
//!   same (cd = cd/klm × |Φ_1| / 1000), but there is no lamp flux and no LOR.
//! * The conversion factor (field 24) multiplies the intensities (warning when ≠ 1).
//! * Isym 0–4 are unfolded to 0–360 (see [`super::symmetry`]); Dc/Dg = 0 means the
//!   angles are not equidistant: the listed angles are used as they are, always.
//!
//! Layout: fields 1–25 one per line, field 26 = number of lamp sets n, then per set six lines
//! (count, type, flux lm, colour temperature, colour rendering, wattage W), ten direct ratios,
//! Mc C-angles, Ng γ-angles, then the intensities plane by plane (the angle lists and
//! intensities may also be several to a line).

use super::lex::{self, Cursor, Line};
use super::model::{LampSet, Metadata, Photometry, SourceFormat, Symmetry};
use super::symmetry;
use super::validate::{Issue, ParseFailure, ParseOptions, Parsed, ValidationReport};

const MAX_PLANES: i64 = 100_000;

/// Read an EULUMDAT file. `opts` is accepted for symmetry with [`parse_ies`](super::parse_ies);
/// EULUMDAT has no TILT data.
pub fn parse_ldt(text: &str, _opts: &ParseOptions) -> Result<Parsed, ParseFailure> {
    let mut rep = ValidationReport::default();
    match read(text, &mut rep) {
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

struct Fields<'a> {
    lines: Vec<Line<'a>>,
}

impl<'a> Fields<'a> {
    fn text(&self, idx: usize, field: &str) -> Result<&'a str, Issue> {
        self.lines.get(idx).map(|l| l.text.trim()).ok_or_else(|| {
            Issue::new(
                Some(self.lines.last().map_or(1, |l| l.no)),
                field,
                format!(
                    "the file ends before line {} ({field}); an EULUMDAT header has one field \
                     per line",
                    idx + 1
                ),
            )
        })
    }
    fn num(&self, idx: usize, field: &str) -> Result<f64, Issue> {
        let t = self.text(idx, field)?;
        match lex::parse_f64(t) {
            Some(v) if v.is_finite() => Ok(v),
            _ => Err(Issue::new(
                Some(idx + 1),
                field,
                format!(
                    "expected a number for the {field}, found \"{}\"",
                    lex::shorten(t)
                ),
            )),
        }
    }
    /// A number that may be left blank (0 then, with a warning).
    fn num_or_zero(
        &self,
        idx: usize,
        field: &str,
        rep: &mut ValidationReport,
    ) -> Result<f64, Issue> {
        let t = self.text(idx, field)?;
        if t.is_empty() {
            rep.warn(
                Some(idx + 1),
                field,
                format!("the {field} is blank; 0 assumed"),
            );
            return Ok(0.0);
        }
        self.num(idx, field)
    }
    fn int(&self, idx: usize, field: &str) -> Result<i64, Issue> {
        let v = self.num(idx, field)?;
        lex::to_int(v, idx + 1, field)
    }
}

/// Fields 1–25 of the header (one per line), as read.
struct Header {
    company: String,
    ityp: i64,
    isym: i64,
    sym: Symmetry,
    mc: usize,
    dc: f64,
    ng: usize,
    dg: f64,
    /// Measurement report number, luminaire number, file name, date / user (fields 8, 10–12).
    ids: [String; 4],
    luminaire: String,
    /// Luminaire length / diameter, width, height (mm).
    size_mm: [f64; 3],
    dff: f64,
    lorl: f64,
    conv: f64,
    tilt: f64,
}

/// Reader stages in file order (module documentation, Layout): header fields 1–25, lamp sets
/// and direct ratios, angle lists, intensities; then the table unfolded, the metadata and
/// the declared ratios checked against the table.
fn read(text: &str, rep: &mut ValidationReport) -> Result<Photometry, Issue> {
    let f = Fields {
        lines: lex::split_lines(text),
    };
    if f.lines.iter().all(|l| l.text.trim().is_empty()) {
        return Err(Issue::new(None, "file", "the file is empty"));
    }
    let h = read_header(&f, rep)?;
    let (sets, idx) = read_lamp_sets(&f, rep)?;
    let set1 = sets[0].clone();
    let absolute = set1.count < 0;

    let rest = &f.lines[idx.min(f.lines.len())..];
    let end_line = f.lines.last().map_or(1, |l| l.no);
    let mut cur = Cursor::new(lex::tokens(rest), end_line);
    let (ca, ga) = read_angles(&mut cur, &h, idx)?;
    let perm_g = check_angles(&ca, &ga, &h, rep)?;
    let stored = stored_planes(&h, &ca)?;
    let scale = set1.flux_lm.abs() / 1000.0 * h.conv;
    let mut cd = read_intensities(&mut cur, &h, stored.len(), scale, rep)?;
    let gamma = sort_gamma(&ga, perm_g.as_deref(), &mut cd, h.ng, rep);

    let c: Vec<f64> = stored.iter().map(|x| x.0).collect();
    if matches!(h.sym, Symmetry::None) && c[0] != 0.0 {
        return Err(Issue::new(
            Some(stored[0].1),
            "C angle",
            format!("with Isym 0 the C angles must start at 0°, found {}°", c[0]),
        ));
    }
    let table = symmetry::unfold(h.sym, &c, gamma, &cd)
        .map_err(|e| Issue::new(Some(4), "intensity table", e.0))?;
    let sym = if table.c_angles().len() == 2 {
        Symmetry::Rotational
    } else {
        h.sym
    };
    let (lorl, dff) = (h.lorl, h.dff);
    let meta = metadata(h, sets, absolute);
    let p = Photometry {
        table,
        format: SourceFormat::Eulumdat,
        symmetry: sym,
        meta,
    };
    if !absolute {
        check_declared_ratios(&p, set1.flux_lm, lorl, dff, rep);
    }
    Ok(p)
}

/// Header fields 1–25 (module documentation, Layout), each checked where a wrong value would
/// misread the rest: Isym 0–4, Mc and Ng within [`MAX_PLANES`], conversion factor > 0.
fn read_header(f: &Fields<'_>, rep: &mut ValidationReport) -> Result<Header, Issue> {
    let company = f.text(0, "company")?.to_string();
    let ityp = f.int(1, "Ityp (type indicator)")?;
    if !(0..=3).contains(&ityp) {
        rep.warn(
            Some(2),
            "Ityp",
            format!(
                "Ityp should be 0–3 (point source / rotational / linear / other), found {ityp}"
            ),
        );
    }
    let (isym, sym) = read_isym(f)?;
    let mc = f.int(3, "Mc (number of C-planes)")?;
    if !(1..=MAX_PLANES).contains(&mc) {
        return Err(Issue::new(
            Some(4),
            "Mc",
            format!("the number of C-planes Mc must be between 1 and {MAX_PLANES}, found {mc}"),
        ));
    }
    let dc = f.num_or_zero(4, "Dc (distance between C-planes)", rep)?;
    let ng = f.int(5, "Ng (number of γ angles)")?;
    if !(1..=MAX_PLANES).contains(&ng) {
        return Err(Issue::new(
            Some(6),
            "Ng",
            format!("the number of γ angles Ng must be between 1 and {MAX_PLANES}, found {ng}"),
        ));
    }
    let dg = f.num_or_zero(6, "Dg (distance between γ angles)", rep)?;
    let report_no = f.text(7, "measurement report number")?.to_string();
    let luminaire = f.text(8, "luminaire name")?.to_string();
    let lum_no = f.text(9, "luminaire number")?.to_string();
    let file_name = f.text(10, "file name")?.to_string();
    let date_user = f.text(11, "date / user")?.to_string();
    let length = f.num_or_zero(12, "luminaire length / diameter (mm)", rep)?;
    let width = f.num_or_zero(13, "luminaire width (mm)", rep)?;
    let height = f.num_or_zero(14, "luminaire height (mm)", rep)?;
    for (i, name) in [
        (15, "luminous area length (mm)"),
        (16, "luminous area width (mm)"),
        (17, "luminous area height C0 (mm)"),
        (18, "luminous area height C90 (mm)"),
        (19, "luminous area height C180 (mm)"),
        (20, "luminous area height C270 (mm)"),
    ] {
        f.num_or_zero(i, name, rep)?;
    }
    let dff = f.num_or_zero(21, "DFF (downward flux fraction, %)", rep)?;
    let lorl = f.num_or_zero(22, "LORL (light output ratio, %)", rep)?;
    let conv = read_conversion_factor(f, rep)?;
    let tilt = f.num_or_zero(24, "tilt of luminaire during measurement (°)", rep)?;
    Ok(Header {
        company,
        ityp,
        isym,
        sym,
        mc: mc as usize,
        dc,
        ng: ng as usize,
        dg,
        ids: [report_no, lum_no, file_name, date_user],
        luminaire,
        size_mm: [length, width, height],
        dff,
        lorl,
        conv,
        tilt,
    })
}

/// Field 3, Isym: which C-planes the file stores (module documentation).
fn read_isym(f: &Fields<'_>) -> Result<(i64, Symmetry), Issue> {
    let isym = f.int(2, "Isym (symmetry indicator)")?;
    let sym = match isym {
        0 => Symmetry::None,
        1 => Symmetry::Rotational,
        2 => Symmetry::C0C180,
        3 => Symmetry::C90C270,
        4 => Symmetry::Quadrant,
        _ => {
            return Err(Issue::new(
                Some(3),
                "Isym",
                format!(
                    "Isym must be 0 (no symmetry), 1 (rotational), 2 (C0–C180), 3 (C90–C270) or \
                     4 (C0–C180 and C90–C270), found {isym}"
                ),
            ));
        }
    };
    Ok((isym, sym))
}

/// Field 24, the conversion factor for luminous intensities: > 0, applied (warning when ≠ 1).
fn read_conversion_factor(f: &Fields<'_>, rep: &mut ValidationReport) -> Result<f64, Issue> {
    let conv = f.num(23, "conversion factor for luminous intensities")?;
    if conv <= 0.0 {
        return Err(Issue::new(
            Some(24),
            "conversion factor",
            format!("the conversion factor for luminous intensities must be > 0, found {conv}"),
        ));
    }
    if conv != 1.0 {
        rep.warn(
            Some(24),
            "conversion factor",
            format!("conversion factor {conv} applied to every intensity"),
        );
    }
    Ok(conv)
}

/// Field 26 and the lamp sets (six lines each), then the ten direct ratios. Returns the sets
/// and the index of the line after the direct ratios. Set 1 scales the table (module
/// documentation), so its flux must not be 0.
fn read_lamp_sets(
    f: &Fields<'_>,
    rep: &mut ValidationReport,
) -> Result<(Vec<LampSet>, usize), Issue> {
    let n_sets = f.int(25, "number of standard sets of lamps")?;
    if !(1..=1000).contains(&n_sets) {
        return Err(Issue::new(
            Some(26),
            "number of lamp sets",
            format!("the number of lamp sets must be at least 1 (and sensible), found {n_sets}"),
        ));
    }
    let mut sets = Vec::with_capacity(n_sets as usize);
    let mut idx = 26;
    for k in 0..n_sets as usize {
        sets.push(read_lamp_set(f, idx, k, rep)?);
        idx += 6;
    }
    // ten direct ratios (utilisation factors); not used for road lighting
    for k in 0..10 {
        f.text(idx + k, "direct ratios")?;
    }
    idx += 10;
    if sets[0].flux_lm == 0.0 {
        return Err(Issue::new(
            Some(29),
            "lamp set 1 total luminous flux",
            format!(
                "the luminous flux of lamp set 1 must be > 0 to turn cd/klm into cd, found {}",
                sets[0].flux_lm
            ),
        ));
    }
    if sets.len() > 1 {
        warn_alternative_sets(&sets, rep);
    }
    Ok((sets, idx))
}

/// Lamp set `k` (0-based) starting at line index `idx`.
fn read_lamp_set(
    f: &Fields<'_>,
    idx: usize,
    k: usize,
    rep: &mut ValidationReport,
) -> Result<LampSet, Issue> {
    let label = |s: &str| format!("lamp set {} {s}", k + 1);
    Ok(LampSet {
        count: f.int(idx, &label("number of lamps"))?,
        lamp_type: f.text(idx + 1, &label("type of lamps"))?.to_string(),
        flux_lm: f.num(idx + 2, &label("total luminous flux (lm)"))?,
        colour_temperature: f.text(idx + 3, &label("colour temperature"))?.to_string(),
        colour_rendering: f
            .text(idx + 4, &label("colour rendering index"))?
            .to_string(),
        watts: f.num_or_zero(idx + 5, &label("wattage including ballast (W)"), rep)?,
    })
}

/// More than one lamp set: set 1 scales, the others are alternatives (module documentation).
fn warn_alternative_sets(sets: &[LampSet], rep: &mut ValidationReport) {
    let list: Vec<String> = sets
        .iter()
        .enumerate()
        .map(|(i, s)| {
            format!(
                "{}: {} × {} {} lm {} W",
                i + 1,
                s.count,
                s.lamp_type,
                s.flux_lm,
                s.watts
            )
        })
        .collect();
    rep.warn(
        Some(26),
        "lamp sets",
        format!(
            "{} lamp sets ({}); the intensities are scaled with set 1, the others are \
             treated as alternatives",
            sets.len(),
            list.join("; ")
        ),
    );
}

/// Angles as listed, each with its source line (degrees).
type Angles = Vec<(f64, usize)>;

/// The Mc C-angles and Ng γ-angles, after checking that enough numbers remain.
fn read_angles(cur: &mut Cursor<'_>, h: &Header, idx: usize) -> Result<(Angles, Angles), Issue> {
    let (mc, ng) = (h.mc, h.ng);
    if cur.remaining() < mc + ng {
        return Err(Issue::new(
            Some(cur.end_line),
            "angles",
            format!(
                "the file ends too early: {mc} C-angles and {ng} γ-angles expected after line \
                 {idx}, found {} numbers",
                cur.remaining()
            ),
        ));
    }
    let mut ca = Vec::with_capacity(mc);
    for _ in 0..mc {
        ca.push(cur.num("C angle")?);
    }
    let mut ga = Vec::with_capacity(ng);
    for _ in 0..ng {
        ga.push(cur.num("γ angle")?);
    }
    Ok((ca, ga))
}

/// γ may be listed out of order (sorted with its data later: the permutation is returned);
/// the C list may not, because with Isym 2–4 it decides which planes the data belong to.
/// Both within range; Dc/Dg that disagree with the listed angles give a warning.
fn check_angles(
    ca: &[(f64, usize)],
    ga: &[(f64, usize)],
    h: &Header,
    rep: &mut ValidationReport,
) -> Result<Option<Vec<usize>>, Issue> {
    let perm_g = lex::check_axis(ga, "γ angle", 0.0, 180.0)?;
    if let Some(w) = ca.windows(2).find(|w| w[1].0 <= w[0].0) {
        return Err(Issue::new(
            Some(w[1].1),
            "C angle",
            format!(
                "C angles must be strictly ascending; {}° follows {}°",
                w[1].0, w[0].0
            ),
        ));
    }
    if let Some(&(v, l)) = ca.iter().find(|x| !(0.0..=360.0).contains(&x.0)) {
        return Err(Issue::new(
            Some(l),
            "C angle",
            format!("C angle {v}° is outside 0°–360°"),
        ));
    }
    if let Some(&(v, l)) = ga.iter().find(|x| !(0.0..=180.0).contains(&x.0)) {
        return Err(Issue::new(
            Some(l),
            "γ angle",
            format!("γ angle {v}° is outside 0°–180°"),
        ));
    }
    for (list, d, name, line) in [(ca, h.dc, "Dc", 5), (ga, h.dg, "Dg", 7)] {
        if d > 0.0
            && list
                .iter()
                .enumerate()
                .any(|(i, x)| (x.0 - (list[0].0 + d * i as f64)).abs() > 1e-3)
        {
            rep.warn(
                Some(line),
                name,
                format!("{name} = {d}° but the listed angles are not spaced by {d}°; the listed angles are used"),
            );
        }
    }
    Ok(perm_g)
}

/// The C-planes that carry data for this Isym ([`symmetry::domain`]), checked against the
/// count Isym and Mc imply.
fn stored_planes(h: &Header, ca: &[(f64, usize)]) -> Result<Vec<(f64, usize)>, Issue> {
    let (sym, isym, mc) = (h.sym, h.isym, h.mc);
    let (lo, hi) = symmetry::domain(sym);
    let stored: Vec<(f64, usize)> = match sym {
        Symmetry::Rotational => vec![(0.0, ca[0].1)],
        Symmetry::None => ca.to_vec(),
        _ => ca
            .iter()
            .copied()
            .filter(|x| x.0 >= lo - 1e-6 && x.0 <= hi + 1e-6)
            .collect(),
    };
    let expected = match isym {
        0 => mc,
        1 => 1,
        2 | 3 => mc / 2 + 1,
        _ => mc / 4 + 1,
    };
    if stored.len() != expected {
        return Err(Issue::new(
            Some(4),
            "Isym / C angles",
            format!(
                "Isym {isym} stores the C-planes {lo}°–{hi}°: {expected} planes for Mc = {mc}, \
                 but {} of the listed C angles lie in that range",
                stored.len()
            ),
        ));
    }
    Ok(stored)
}

/// `planes` × Ng intensities in cd/klm, scaled to cd by `scale` (set 1's flux / 1000 × the
/// conversion factor). Negative and non-finite values become 0 with one warning; surplus
/// numbers are ignored with a warning. The count is checked before anything is allocated.
fn read_intensities(
    cur: &mut Cursor<'_>,
    h: &Header,
    planes: usize,
    scale: f64,
    rep: &mut ValidationReport,
) -> Result<Vec<f64>, Issue> {
    let (isym, mc, ng) = (h.isym, h.mc, h.ng);
    let needed = planes * ng;
    if cur.remaining() < needed {
        return Err(Issue::new(
            Some(cur.end_line),
            "intensities",
            format!(
                "the file ends too early: Isym {isym} with Mc = {mc} and Ng = {ng} needs {planes} \
                 × {ng} = {needed} intensities, found {}",
                cur.remaining()
            ),
        ));
    }
    let mut cd = Vec::with_capacity(needed);
    let (mut n_bad, mut first_bad) = (0usize, None);
    for _ in 0..needed {
        let (v, line) = cur.raw("intensity (cd/klm)")?;
        if !v.is_finite() || v < 0.0 {
            n_bad += 1;
            first_bad.get_or_insert(line);
            cd.push(0.0);
        } else {
            cd.push(v * scale);
        }
    }
    if n_bad > 0 {
        rep.warn(
            first_bad,
            "intensities",
            format!(
                "{n_bad} negative or non-finite intensities were set to 0 (first on this line)"
            ),
        );
    }
    if cur.remaining() > 0 {
        rep.warn(
            Some(cur.line()),
            "intensities",
            format!(
                "{} values after the intensity table (from this line on) were ignored; check Mc, \
                 Ng and Isym",
                cur.remaining()
            ),
        );
    }
    Ok(cd)
}

/// γ ascending, the intensities of every plane permuted with it (warning when they were
/// not); a warning when γ stops short of 90°.
fn sort_gamma(
    ga: &[(f64, usize)],
    perm_g: Option<&[usize]>,
    cd: &mut [f64],
    ng: usize,
    rep: &mut ValidationReport,
) -> Vec<f64> {
    let mut gamma: Vec<f64> = ga.iter().map(|x| x.0).collect();
    if let Some(p) = perm_g {
        rep.warn(
            Some(ga[0].1),
            "γ angle",
            "γ angles are not in ascending order; they were sorted together with the intensities",
        );
        gamma = p.iter().map(|&i| ga[i].0).collect();
        for row in cd.chunks_mut(ng) {
            let old = row.to_vec();
            for (k, &i) in p.iter().enumerate() {
                row[k] = old[i];
            }
        }
    }
    if gamma[0] == 0.0 && gamma[ng - 1] < 90.0 - 1e-6 {
        rep.warn(
            Some(ga[ng - 1].1),
            "γ angle",
            format!(
                "γ angles end at {}° and do not reach 90°: no light is assumed above that",
                gamma[ng - 1]
            ),
        );
    }
    gamma
}

/// Metadata from the header and lamp set 1 (module documentation: negative count = absolute).
fn metadata(h: Header, sets: Vec<LampSet>, absolute: bool) -> Metadata {
    let set1 = &sets[0];
    let [report_no, lum_no, file_name, date_user] = h.ids;
    let mut keywords = vec![
        ("COMPANY".to_string(), h.company.clone()),
        ("REPORT".to_string(), report_no),
        ("LUMINAIRE_NUMBER".to_string(), lum_no),
        ("FILE_NAME".to_string(), file_name),
        ("DATE_USER".to_string(), date_user),
    ];
    keywords.retain(|(_, v)| !v.is_empty());
    let [length, width, height] = h.size_mm;
    let dims = [
        length / 1000.0,
        if width == 0.0 { length } else { width } / 1000.0,
        height / 1000.0,
    ];
    Metadata {
        manufacturer: h.company,
        luminaire: h.luminaire,
        lamp_flux_lm: (!absolute).then_some(set1.flux_lm),
        input_watts: (set1.watts > 0.0).then_some(set1.watts),
        dimensions_m: Some(dims),
        tilt_during_measurement_deg: h.tilt,
        declared_lor: Some(h.lorl / 100.0),
        keywords,
        ies_version: None,
        absolute_photometry: absolute,
        lamp_count: Some(set1.count.unsigned_abs().min(u32::MAX as u64) as u32),
        candela_multiplier: None,
        ballast_factor: None,
        ballast_lamp_factor: None,
        lamp_sets: sets,
        tilt: None,
        declared_dff: Some(h.dff / 100.0),
        ldt_ityp: u8::try_from(h.ityp).ok(),
    }
}

/// LORL (field 23) and DFF (field 22) against the table's own flux: warnings beyond 2 % of
/// LORL and 2 percentage points of DFF.
fn check_declared_ratios(
    p: &Photometry,
    lamp_flux: f64,
    lorl: f64,
    dff: f64,
    rep: &mut ValidationReport,
) {
    let flux = super::derive::flux_between(&p.table, 0.0, 180.0);
    let lor = flux / lamp_flux;
    if lorl > 0.0 && (lor - lorl / 100.0).abs() > 0.02 * (lorl / 100.0) {
        rep.warn(
            Some(23),
            "LORL",
            format!(
                "the intensity table integrates to {flux:.0} lm, LOR = {:.1} %, but LORL \
                 says {lorl} %",
                lor * 100.0
            ),
        );
    }
    if lorl > 0.0 && flux > 0.0 {
        let down = super::derive::flux_between(&p.table, 0.0, 90.0) / flux * 100.0;
        if dff > 0.0 && (down - dff).abs() > 2.0 {
            rep.warn(
                Some(22),
                "DFF",
                format!(
                    "the table gives a downward flux fraction of {down:.1} %, DFF says {dff} %"
                ),
            );
        }
    }
}
