//! Road schemes: cross-section strips, luminaire rows and arrangements, validated engine types.
//!
//! A [`SchemeSpec`] is plain data as the user gives it; [`Scheme::new`] checks every field and
//! either returns a ready-to-evaluate [`Scheme`] or the complete list of problems, each with a
//! JSON-style path ("profile[1].width", "rows[0].height") — nothing half-built.
//! Conventions (frame, angles, rotation, tilt): `crate::calc::frame`.

mod budget;
pub mod profile;
pub mod rows;
pub mod rules;

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

pub use profile::{Direction, Strip, StripKind, StripSpec, SurfaceRef, Traffic};
pub use rows::{
    Arrangement, ArrangementKind, Orientation, RowSpec, Side, default_street_side_c, rotation_for,
};
pub use rules::{ObserverSpec, Rules, Screening, State, TiRules, TwoWayObservers};

use crate::surface::Surface;

/// One problem of a scheme: where (JSON-style path) and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SchemeError {
    pub path: String,
    pub message: String,
}

impl fmt::Display for SchemeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}
impl std::error::Error for SchemeError {}

/// Size limits checked before any work starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Maximum number of calculation points × observers (luminance) plus illuminance points.
    pub max_points: usize,
    /// Maximum number of luminaires that can contribute.
    pub max_luminaires: usize,
    /// Maximum number of (area, observer) combinations: strips plus observers of every
    /// carriageway.
    pub max_combinations: usize,
    /// Maximum predicted luminaire·point contributions (the evaluation time is linear in
    /// them, ≈ 50 ns each on one core).
    pub max_contributions: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_points: 2_000_000,
            max_luminaires: 100_000,
            max_combinations: 4_096,
            max_contributions: 4_000_000_000,
        }
    }
}

/// Largest flux factor f_Φ (a lumen package 100× the file's is no real luminaire; the bound
/// keeps every product of intensities finite).
pub const MAX_FLUX_FACTOR: f64 = 100.0;
/// Smallest flux factor above 0 (a subnormal one would make Ē subnormal and D_P = P/(Ē·A)
/// infinite, EN 13201-5).
pub const MIN_FLUX_FACTOR: f64 = 1.0e-6;
/// Smallest maintenance factor MF (EN 13201 practice lies around 0.5–0.95; a subnormal MF
/// would turn maintained values and their ratios non-finite).
pub const MIN_MAINTENANCE_FACTOR: f64 = 0.01;
/// Largest system power per luminaire, W.
pub const MAX_POWER_W: f64 = 100_000.0;
/// Largest length along the road (row offset, spacing, field length, TI and observer
/// distances), m.
pub const MAX_LENGTH_M: f64 = 100_000.0;
/// Largest mounting height, m.
pub const MAX_HEIGHT_M: f64 = 1_000.0;
/// Largest luminance/illuminance window, multiples of H (STANDARDS.md §4.4 uses 5H/12H).
pub const MAX_WINDOW_H: f64 = 100.0;
/// Largest strip width, m.
pub const MAX_WIDTH_M: f64 = 1_000.0;
/// Largest measured Q0 of a road surface, sr⁻¹ (road surfaces lie around 0.05–0.2;
/// STANDARDS.md §8.1).
pub const MAX_Q0: f64 = 10.0;
/// Smallest measured Q0, sr⁻¹ (a subnormal Q0 would turn luminance ratios non-finite).
pub const MIN_Q0: f64 = 1.0e-3;

/// A road scheme as given (unvalidated).
#[derive(Debug, Clone, Default)]
pub struct SchemeSpec {
    /// Strips from y = 0 across.
    pub profile: Vec<StripSpec>,
    /// Explicit luminaire rows.
    pub rows: Vec<RowSpec>,
    /// Arrangements expanding to more rows (appended after `rows`).
    pub arrangements: Vec<Arrangement>,
    pub rules: Rules,
}

/// A validated luminaire row with the orientation actually used.
#[derive(Debug, Clone)]
pub struct Row {
    pub spec: RowSpec,
    /// Rotation ψ used, degrees (C0 direction from +x, counter-clockwise from above).
    pub rotation_deg: f64,
    /// Street-side C used (given, or the format's default), degrees in the file's frame.
    pub street_side_c_deg: f64,
    /// Tilt applied to the I-table: tilt in application − tilt during measurement, degrees,
    /// about the axis at C = c_street − 90° (positive raises the street side).
    pub tilt_delta_deg: f64,
    /// Roll about the street-side axis, degrees.
    pub roll_deg: f64,
    /// Where the row came from ("rows[0]" or "arrangements[1]").
    pub origin: String,
}

/// The calculation field along the road (STANDARDS.md §4.1–§4.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Field {
    /// Field start, m (luminaire k = 0 of the reference row).
    pub x0: f64,
    /// Field length, m (one spacing by default).
    pub length: f64,
    /// Number of longitudinal points N and their spacing D = length / N, m.
    pub n: usize,
    pub d: f64,
}

impl Field {
    /// Field end, m.
    pub fn x1(&self) -> f64 {
        self.x0 + self.length
    }
    /// x of longitudinal point i (first at D/2).
    pub fn x(&self, i: usize) -> f64 {
        self.x0 + (i as f64 + 0.5) * self.d
    }
}

/// A validated, ready-to-evaluate scheme.
#[derive(Debug, Clone)]
pub struct Scheme {
    pub strips: Vec<Strip>,
    pub rows: Vec<Row>,
    pub rules: Rules,
    pub limits: Limits,
    pub field: Field,
    /// Non-fatal remarks (ambiguous street side …), reported with every result.
    pub warnings: Vec<String>,
}

/// Number of longitudinal points for a field of length `s` (STANDARDS.md §4.2 [H]):
/// N = `n_default` (10) if s ≤ threshold (30 m), otherwise the smallest N with s/N ≤ d_max (3 m).
pub fn longitudinal_n(s: f64, rules: &Rules) -> usize {
    if let Some(n) = rules.n {
        return n;
    }
    if let Some(d) = rules.d_m {
        return ((s / d) - 1e-9).ceil().max(1.0) as usize;
    }
    if s <= rules.n_threshold_m + 1e-12 {
        rules.n_default
    } else {
        ((s / rules.d_max_m) - 1e-9).ceil().max(1.0) as usize
    }
}

/// Illuminance points across a strip of width `w` (STANDARDS.md §4.3 [M]):
/// n = max(n_min, ceil(w / d_max)), outer points d/2 from the edges.
pub fn illuminance_n_across(w: f64, rules: &Rules) -> usize {
    if let Some(n) = rules.illum_points_across {
        return n;
    }
    rules
        .illum_n_min
        .max(((w / rules.illum_d_max_m) - 1e-9).ceil() as usize)
}

/// Centred points across [y0, y0 + w]: y_j = y0 + (j + ½)·w/n.
pub fn centred_points(y0: f64, w: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|j| y0 + (j as f64 + 0.5) * w / n as f64)
        .collect()
}

fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// A JSON path prefix (`profile[2]`, `rows[0]`, `arrangements[1]`), formed as text only when
/// an error, a warning or a row's origin names it.
#[derive(Debug, Clone, Copy)]
enum At {
    Strip(usize),
    Row(usize),
    Arrangement(usize),
}

impl fmt::Display for At {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            At::Strip(i) => write!(f, "profile[{i}]"),
            At::Row(i) => write!(f, "rows[{i}]"),
            At::Arrangement(i) => write!(f, "arrangements[{i}]"),
        }
    }
}

/// Strip ids to their index in the profile. Of two strips with one id (an error of its own),
/// the later one is found, as in a map filled in profile order.
struct StripIndex<'s>(BTreeMap<&'s str, usize>);

impl<'s> StripIndex<'s> {
    fn of(strips: &'s [Strip]) -> Self {
        let mut m = BTreeMap::new();
        for (i, s) in strips.iter().enumerate() {
            m.insert(s.id.as_str(), i);
        }
        StripIndex(m)
    }

    fn get(&self, id: &str) -> Option<usize> {
        self.0.get(id).copied()
    }
}

fn err(errors: &mut Vec<SchemeError>, path: String, message: impl Into<String>) {
    errors.push(SchemeError {
        path,
        message: message.into(),
    });
}

/// False (and an error at `path`, formed only then) when `v` is not finite.
fn finite(errors: &mut Vec<SchemeError>, path: impl FnOnce() -> String, v: f64) -> bool {
    if !v.is_finite() {
        err(errors, path(), format!("must be a finite number, got {v}"));
        false
    } else {
        true
    }
}

impl Scheme {
    /// Validate with the default limits; named surfaces are the built-in CIE tables
    /// ([`Surface::builtin`]: R1–R4, C1, C2, W3, W4 …).
    pub fn new(spec: SchemeSpec) -> Result<Scheme, Vec<SchemeError>> {
        Self::new_with(spec, Limits::default(), &Surface::builtin)
    }

    /// Validate `spec`: every problem is listed (path + message). `resolve` turns a surface
    /// name into a [`Surface`] (the caller owns the catalogue of tables).
    ///
    /// Stages, in order: profile (strips), rows (explicit, then arrangements), rules, the
    /// reference field, then the cost model — each a function of its own below.
    pub fn new_with(
        spec: SchemeSpec,
        limits: Limits,
        resolve: &dyn Fn(&str) -> Option<Surface>,
    ) -> Result<Scheme, Vec<SchemeError>> {
        let mut errors = Vec::new();
        let mut warnings = Vec::new();
        let rules = spec.rules.clone();

        let Some((strips, total_width)) = check_profile(&spec, &limits, resolve, &mut errors)
        else {
            return Err(errors);
        };
        let strip_index = StripIndex::of(&strips);

        if !check_row_count(&spec, &limits, &mut errors) {
            return Err(errors);
        }
        let rows = check_rows(
            &spec,
            (&strips, &strip_index, total_width),
            &mut errors,
            &mut warnings,
        );

        check_rules(&rules, rows.len(), &mut errors);
        check_observers(&rules, (&strips, &strip_index), &mut errors);
        let field = reference_field(&rules, &rows);

        // cost model (before any work or allocation)
        if errors.is_empty() {
            budget::check(&strips, &rows, &rules, &field, &limits, &mut errors);
        }

        if !errors.is_empty() {
            return Err(errors);
        }
        Ok(Scheme {
            strips,
            rows,
            rules,
            limits,
            field,
            warnings,
        })
    }

    /// Carriageway strips (index into `strips`).
    pub fn carriageways(&self) -> impl Iterator<Item = (usize, &Strip)> {
        self.strips
            .iter()
            .enumerate()
            .filter(|(_, s)| s.kind == StripKind::Carriageway)
    }
}

/// Index range k0..=k1 of the luminaires of `r` with x in [lo, hi] (index arithmetic, no scan):
/// k0 = ⌈(lo − x₀)/S⌉ and k1 = ⌊(hi − x₀)/S⌋, within the row's `k_range` and ±10¹⁵ (so that
/// the integers are exact and cannot overflow); a NaN bound gives the range's end, or 0.
/// The bounds are applied before the rounding, which commutes with a clamp to integers.
#[inline]
pub fn k_span(r: &RowSpec, lo: f64, hi: f64) -> (i64, i64) {
    let s = r.spacing_m;
    let mut k0 = (lo - r.x_offset_m) / s;
    let mut k1 = (hi - r.x_offset_m) / s;
    if let Some((a, b)) = r.k_range {
        k0 = k0.max(a as f64);
        k1 = k1.min(b as f64);
    }
    (ceil_clamped(k0), floor_clamped(k1))
}

/// ⌊v⌋ of v clamped to [−10¹⁵, 10¹⁵] as an integer, 0 for NaN: the truncation of the
/// clamped v, one less where that is above it (no libm call, no saturating conversion).
#[inline(always)]
fn floor_clamped(v: f64) -> i64 {
    let c = v.clamp(-1e15, 1e15);
    if c.is_nan() {
        return 0;
    }
    // SAFETY: c is in [−1e15, 1e15], within i64.
    let t = unsafe { c.to_int_unchecked::<i64>() };
    t - ((t as f64) > c) as i64
}

/// ⌈v⌉ of v clamped to [−10¹⁵, 10¹⁵] as an integer, 0 for NaN (as [`floor_clamped`]).
#[inline(always)]
fn ceil_clamped(v: f64) -> i64 {
    let c = v.clamp(-1e15, 1e15);
    if c.is_nan() {
        return 0;
    }
    // SAFETY: c is in [−1e15, 1e15], within i64.
    let t = unsafe { c.to_int_unchecked::<i64>() };
    t + ((t as f64) < c) as i64
}

/// Profile stage: every strip's id, width, lanes, traffic and surface (with its Q0 scaling,
/// STANDARDS.md §8.1). Returns the strips laid out across the road (y from 0) and the total
/// width, or `None` when the strip count alone exceeds the limits (nothing else is checked).
fn check_profile(
    spec: &SchemeSpec,
    limits: &Limits,
    resolve: &dyn Fn(&str) -> Option<Surface>,
    errors: &mut Vec<SchemeError>,
) -> Option<(Vec<Strip>, f64)> {
    if spec.profile.is_empty() {
        err(errors, "profile".into(), "at least one strip is needed");
    }
    if spec.profile.len() > limits.max_combinations {
        // every strip is an area of its own: refuse before any per-strip work
        err(
            errors,
            "profile".into(),
            format!(
                "{} strips exceed the limit of {} (area, observer) combinations \
                 (ROADLUX_MAX_COMBINATIONS)",
                spec.profile.len(),
                limits.max_combinations
            ),
        );
        return None;
    }
    let mut strips = Vec::with_capacity(spec.profile.len());
    let mut seen_ids: BTreeSet<&str> = BTreeSet::new();
    let mut y = 0.0;
    for (i, s) in spec.profile.iter().enumerate() {
        let p = At::Strip(i);
        if s.id.trim().is_empty() {
            err(errors, format!("{p}.id"), "must not be empty");
        } else if !seen_ids.insert(s.id.as_str()) {
            err(
                errors,
                format!("{p}.id"),
                format!("duplicate strip id \"{}\"", s.id),
            );
        }
        let mut w_ok = finite(errors, || format!("{p}.width"), s.width_m);
        if w_ok && !(s.width_m > 0.0 && s.width_m <= MAX_WIDTH_M) {
            err(
                errors,
                format!("{p}.width"),
                format!("must lie in (0, {MAX_WIDTH_M}] m, got {}", s.width_m),
            );
            w_ok = false;
        }
        if s.kind == StripKind::Carriageway {
            check_carriageway(s, p, errors);
        }
        let surface = check_strip_surface(s, p, resolve, errors);
        let w = if w_ok { s.width_m } else { 0.0 };
        strips.push(Strip {
            id: s.id.clone(),
            kind: s.kind,
            y0: y,
            y1: y + w,
            lanes: s.lanes,
            traffic: s.traffic.clone(),
            surface,
            class: s.class.clone(),
        });
        y += w;
    }
    Some((strips, y))
}

/// A carriageway strip's own rules: at least one lane, one traffic direction per lane, and a
/// road surface.
fn check_carriageway(s: &StripSpec, p: At, errors: &mut Vec<SchemeError>) {
    if s.lanes == 0 {
        err(
            errors,
            format!("{p}.lanes"),
            "a carriageway needs at least 1 lane",
        );
    }
    if let Traffic::PerLane(v) = &s.traffic
        && v.len() != s.lanes
    {
        err(
            errors,
            format!("{p}.traffic"),
            format!("{} lane directions given for {} lanes", v.len(), s.lanes),
        );
    }
    if matches!(s.surface, SurfaceRef::None) {
        err(
            errors,
            format!("{p}.surface"),
            "a carriageway needs a road surface (r-table name or table)",
        );
    }
}

/// The strip's road surface: the named table resolved through the caller's catalogue and
/// scaled to the given Q0 (STANDARDS.md §8.1). `None` when absent or invalid (its error is
/// listed).
fn check_strip_surface(
    s: &StripSpec,
    p: At,
    resolve: &dyn Fn(&str) -> Option<Surface>,
    errors: &mut Vec<SchemeError>,
) -> Option<(String, Surface)> {
    let resolved = match &s.surface {
        SurfaceRef::None => None,
        SurfaceRef::Resolved { name, surface } => Some((name.clone(), surface.clone())),
        SurfaceRef::Named(n) => match resolve(n) {
            Some(sf) => Some((n.clone(), sf)),
            None => {
                err(
                    errors,
                    format!("{p}.surface"),
                    format!("unknown surface \"{n}\""),
                );
                None
            }
        },
    };
    let (name, sf) = resolved?;
    let sf = match (s.q0, &sf) {
        (None, _) => Some(sf),
        (Some(q0), _) if !(q0.is_finite() && (MIN_Q0..=MAX_Q0).contains(&q0)) => {
            err(
                errors,
                format!("{p}.q0"),
                format!("must lie in {MIN_Q0} … {MAX_Q0} sr⁻¹, got {q0}"),
            );
            None
        }
        // STANDARDS.md §8.1: r_used = r_table × Q0_actual / Q0_standard
        (Some(q0), Surface::Table(t)) => match t.scaled_to_q0(q0) {
            Ok(t) => Some(Surface::Table(std::sync::Arc::new(t))),
            Err(e) => {
                err(errors, format!("{p}.q0"), e.0);
                None
            }
        },
        (Some(q0), Surface::Lambertian { .. }) => Some(Surface::Lambertian { q: q0 }),
    };
    sf.map(|sf| (name, sf))
}

/// Each row has at least one luminaire in reach, so more rows than luminaires allowed are
/// refused before any per-row work. `false` = refused.
fn check_row_count(spec: &SchemeSpec, limits: &Limits, errors: &mut Vec<SchemeError>) -> bool {
    let n_rows = spec.rows.len().saturating_add(spec.arrangements.len());
    if n_rows <= limits.max_luminaires {
        return true;
    }
    let path = if spec.rows.len() >= spec.arrangements.len() {
        "rows"
    } else {
        "arrangements"
    };
    err(
        errors,
        path.into(),
        format!(
            "{n_rows} rows and arrangements exceed the limit of {} luminaires \
             (ROADLUX_MAX_LUMINAIRES)",
            limits.max_luminaires
        ),
    );
    false
}

/// Rules stage: reference row, grid counts and spacings, lengths and windows within their
/// bounds, TI angles and positions (STANDARDS.md §3, §5).
fn check_rules(rules: &Rules, n_rows: usize, errors: &mut Vec<SchemeError>) {
    let rp = "rules";
    if n_rows > 0 && rules.reference_row >= n_rows {
        err(
            errors,
            format!("{rp}.reference_row"),
            format!(
                "row {} does not exist ({} rows)",
                rules.reference_row, n_rows
            ),
        );
    }
    if let Some(n) = rules.n
        && n == 0
    {
        err(errors, format!("{rp}.n"), "N must be ≥ 1");
    }
    if let Some(d) = rules.d_m
        && !(d.is_finite() && d > 0.0)
    {
        err(
            errors,
            format!("{rp}.d"),
            format!("D must be > 0 m, got {d}"),
        );
    }
    if let Some(l) = rules.field_length_m
        && !(l.is_finite() && l > 0.0)
    {
        err(
            errors,
            format!("{rp}.field_length"),
            format!("must be > 0 m, got {l}"),
        );
    }
    if rules.points_per_lane == 0 {
        err(errors, format!("{rp}.points_per_lane"), "must be ≥ 1");
    }
    if rules.illum_points_across == Some(0) {
        err(
            errors,
            format!("{rp}.illuminance_points_across"),
            "must be ≥ 1",
        );
    }
    if !positive(rules.illum_d_max_m) || !positive(rules.d_max_m) {
        err(errors, format!("{rp}.d_max"), "grid spacings must be > 0 m");
    }
    if !positive(rules.eye_height_m) {
        err(errors, format!("{rp}.eye_height"), "must be > 0 m");
    }
    check_rule_extents(rules, errors);
    check_ti_rules(rules, errors);
}

/// Lengths, heights and windows: finite, positive where they must be, and within the bounds
/// that keep the cost model meaningful.
fn check_rule_extents(rules: &Rules, errors: &mut Vec<SchemeError>) {
    let rp = "rules";
    for (name, v, max) in [
        (
            "field_length",
            rules.field_length_m.unwrap_or(1.0),
            MAX_LENGTH_M,
        ),
        ("observer_distance", rules.observer_distance_m, MAX_LENGTH_M),
        ("ti.max_distance", rules.ti.max_distance_m, MAX_LENGTH_M),
        ("eye_height", rules.eye_height_m, MAX_HEIGHT_M),
        ("window_towards", rules.window_towards_h, MAX_WINDOW_H),
        ("window_beyond", rules.window_beyond_h, MAX_WINDOW_H),
        ("illuminance_window", rules.illum_window_h, MAX_WINDOW_H),
        ("eir_max_width", rules.eir_max_width_m, MAX_WIDTH_M),
    ] {
        if v.is_finite() && v > max {
            err(
                errors,
                format!("{rp}.{name}"),
                format!("must be at most {max}, got {v}"),
            );
        }
    }
    for (name, v) in [
        ("window_towards", rules.window_towards_h),
        ("window_beyond", rules.window_beyond_h),
        ("illuminance_window", rules.illum_window_h),
        ("eir_max_width", rules.eir_max_width_m),
        ("ti.max_distance", rules.ti.max_distance_m),
    ] {
        if !(v.is_finite() && v > 0.0) {
            err(
                errors,
                format!("{rp}.{name}"),
                format!("must be > 0, got {v}"),
            );
        }
    }
}

/// TI rules (STANDARDS.md §5): the angle range of the veiling sweep, its positions and step.
fn check_ti_rules(rules: &Rules, errors: &mut Vec<SchemeError>) {
    let rp = "rules";
    if !(rules.ti.theta_min_deg >= 0.0
        && rules.ti.theta_max_deg > rules.ti.theta_min_deg
        && rules.ti.theta_max_deg <= 90.0)
    {
        err(
            errors,
            format!("{rp}.ti.theta"),
            "need 0 ≤ θ_min < θ_max ≤ 90°",
        );
    }
    if rules.ti.positions == Some(0) {
        err(errors, format!("{rp}.ti.positions"), "must be ≥ 1");
    }
    if let Some(s) = rules.ti.step_m
        && !(s.is_finite() && s > 0.0)
    {
        err(
            errors,
            format!("{rp}.ti.step"),
            format!("must be > 0 m, got {s}"),
        );
    }
}

/// Observers given explicitly: each belongs to an existing carriageway and stands at a finite
/// position with its eye above the road.
fn check_observers(
    rules: &Rules,
    (strips, strip_index): (&[Strip], &StripIndex<'_>),
    errors: &mut Vec<SchemeError>,
) {
    let rp = "rules";
    for (id, obs) in &rules.observers {
        match strip_index.get(id.as_str()).map(|i| &strips[i]) {
            None => err(
                errors,
                format!("{rp}.observers.{id}"),
                format!("no strip with id \"{id}\""),
            ),
            Some(s) if s.kind != StripKind::Carriageway => err(
                errors,
                format!("{rp}.observers.{id}"),
                "observers belong to a carriageway",
            ),
            _ => {}
        }
        for (k, o) in obs.iter().enumerate() {
            if !(o.x.is_finite() && o.y.is_finite() && o.z.is_finite() && o.z > 0.0) {
                err(
                    errors,
                    format!("{rp}.observers.{id}[{k}]"),
                    "observer position must be finite with eye height > 0",
                );
            }
        }
    }
}

/// The field of calculation: one spacing of the reference row, or the given field length,
/// split into N points (STANDARDS.md §3.1). A degenerate field when the reference row is
/// missing (its error is already listed).
fn reference_field(rules: &Rules, rows: &[Row]) -> Field {
    if let Some(r) = rows.get(rules.reference_row) {
        let length = rules.field_length_m.unwrap_or(r.spec.spacing_m);
        if length.is_finite() && length > 0.0 {
            let n = longitudinal_n(length, rules).max(1);
            return Field {
                x0: r.spec.x_offset_m,
                length,
                n,
                d: length / n as f64,
            };
        }
    }
    Field {
        x0: 0.0,
        length: 0.0,
        n: 1,
        d: 0.0,
    }
}

/// The rows stage of validation: explicit rows, then the rows each arrangement expands to,
/// each checked (position, attitude, factors, orientation), with the warning for an explicit
/// rotation that turns a street side away from the road.
fn check_rows(
    spec: &SchemeSpec,
    (strips, strip_index, total_width): (&[Strip], &StripIndex<'_>, f64),
    errors: &mut Vec<SchemeError>,
    warnings: &mut Vec<String>,
) -> Vec<Row> {
    let mut rows: Vec<Row> = Vec::new();
    for (i, r) in spec.rows.iter().enumerate() {
        if let Some(row) = check_row(r, At::Row(i), total_width, errors, warnings) {
            rows.push(row);
        }
    }
    for (i, a) in spec.arrangements.iter().enumerate() {
        let p = At::Arrangement(i);
        for r in expand(a, strips, strip_index, p, errors) {
            if let Some(row) = check_row(&r, p, total_width, errors, warnings) {
                rows.push(row);
            }
        }
    }
    warnings.extend(rows.iter().filter_map(|r| street_side_away(r, strips)));
    if spec.rows.is_empty() && spec.arrangements.is_empty() {
        err(
            errors,
            "rows".into(),
            "at least one luminaire row (or arrangement) is needed",
        );
    }
    rows
}

fn check_row(
    r: &RowSpec,
    p: At,
    total_width: f64,
    errors: &mut Vec<SchemeError>,
    warnings: &mut Vec<String>,
) -> Option<Row> {
    let before = errors.len();
    let y_ok = finite(errors, || format!("{p}.y"), r.y_m);
    finite(errors, || format!("{p}.x_offset"), r.x_offset_m);
    if finite(errors, || format!("{p}.spacing"), r.spacing_m) && r.spacing_m <= 0.0 {
        err(
            errors,
            format!("{p}.spacing"),
            format!("must be > 0 m, got {}", r.spacing_m),
        );
    }
    let h_ok = finite(errors, || format!("{p}.height"), r.height_m);
    if h_ok && r.height_m <= 1.5 {
        err(
            errors,
            format!("{p}.height"),
            format!("must be above the 1.5 m eye height, got {} m", r.height_m),
        );
    }
    let ff = r.flux_factor;
    if !(ff.is_finite() && (ff == 0.0 || (MIN_FLUX_FACTOR..=MAX_FLUX_FACTOR).contains(&ff))) {
        err(
            errors,
            format!("{p}.flux_factor"),
            format!("must be 0 (off) or lie in {MIN_FLUX_FACTOR} … {MAX_FLUX_FACTOR}, got {ff}"),
        );
    }
    if !(r.maintenance_factor.is_finite()
        && r.maintenance_factor >= MIN_MAINTENANCE_FACTOR
        && r.maintenance_factor <= 1.0)
    {
        err(
            errors,
            format!("{p}.maintenance_factor"),
            format!(
                "must lie in {MIN_MAINTENANCE_FACTOR} … 1, got {}",
                r.maintenance_factor
            ),
        );
    }
    if !(r.power_w.is_finite() && (0.0..=MAX_POWER_W).contains(&r.power_w)) {
        err(
            errors,
            format!("{p}.power"),
            format!("must lie in 0 … {MAX_POWER_W} W, got {}", r.power_w),
        );
    }
    if r.x_offset_m.is_finite() && r.x_offset_m.abs() > MAX_LENGTH_M {
        err(
            errors,
            format!("{p}.x_offset"),
            format!("must lie within ±{MAX_LENGTH_M} m, got {}", r.x_offset_m),
        );
    }
    if r.spacing_m.is_finite() && r.spacing_m > MAX_LENGTH_M {
        err(
            errors,
            format!("{p}.spacing"),
            format!("must be at most {MAX_LENGTH_M} m, got {}", r.spacing_m),
        );
    }
    if r.height_m.is_finite() && r.height_m > MAX_HEIGHT_M {
        err(
            errors,
            format!("{p}.height"),
            format!("must be at most {MAX_HEIGHT_M} m, got {}", r.height_m),
        );
    }
    if let Some((a, b)) = r.k_range
        && b < a
    {
        err(
            errors,
            format!("{p}.k_range"),
            format!("last index {b} before first {a}"),
        );
    }
    if y_ok {
        // a luminaire further than max(10 m, H) outside the cross-section lights nothing of it
        let margin = 10f64.max(if h_ok { r.height_m } else { 0.0 });
        if r.y_m < -margin || r.y_m > total_width + margin {
            err(
                errors,
                format!("{p}.y"),
                format!(
                    "row at y = {} m lies outside any plausible position (profile 0…{} m, allowed margin {} m)",
                    r.y_m, total_width, margin
                ),
            );
        }
    }
    let tilt_delta_deg = check_attitude(r, p, errors);
    let (rotation_deg, street_side_c_deg) = resolve_orientation(r, p, errors, warnings);
    if errors.len() > before {
        return None;
    }
    Some(Row {
        spec: r.clone(),
        rotation_deg,
        street_side_c_deg,
        tilt_delta_deg,
        roll_deg: r.roll_deg,
        origin: p.to_string(),
    })
}

/// A warning for a row with an explicit rotation whose street side (azimuth ψ + c_street,
/// STANDARDS.md §1.2) points along the road (within 30° of it) or away from every carriageway:
/// the rotation and the photometry's street side then disagree, and a positive tilt raises
/// the luminaire away from the road it is meant to light.
fn street_side_away(row: &Row, strips: &[Strip]) -> Option<String> {
    if !matches!(row.spec.orientation, Orientation::Rotation(_)) {
        return None;
    }
    let az = row.rotation_deg + row.street_side_c_deg;
    let across = az.to_radians().sin();
    let y = row.spec.y_m;
    let what = if across.abs() < 0.5 {
        "along the road"
    } else {
        let lit_on_street_side = strips
            .iter()
            .filter(|s| s.kind == StripKind::Carriageway)
            .any(|s| {
                let ahead = if across > 0.0 {
                    s.y1 - s.y0.max(y)
                } else {
                    s.y1.min(y) - s.y0
                };
                ahead > 0.25 * s.width()
            });
        if lit_on_street_side {
            return None;
        }
        "away from every carriageway"
    };
    Some(format!(
        "{}: with rotation {}° the street side (C = {}°) points {what} (azimuth {}°); \
         check rotation and street_side_c, or use facing",
        row.origin,
        row.rotation_deg,
        row.street_side_c_deg,
        az.rem_euclid(360.0)
    ))
}

/// Tilt, tilt during measurement and roll (STANDARDS.md §1.2 steps 2–3): each finite and
/// within ±90°. Returns the tilt applied to the I-table, δ = tilt − tilt during measurement.
fn check_attitude(r: &RowSpec, p: At, errors: &mut Vec<SchemeError>) -> f64 {
    if finite(errors, || format!("{p}.tilt"), r.tilt_deg) && r.tilt_deg.abs() >= 90.0 {
        err(
            errors,
            format!("{p}.tilt"),
            format!("must lie within ±90°, got {}", r.tilt_deg),
        );
    }
    let tm = r
        .tilt_during_measurement_deg
        .unwrap_or(r.photometry.meta.tilt_during_measurement_deg);
    if !tm.is_finite() || tm.abs() >= 90.0 {
        err(
            errors,
            format!("{p}.tilt_during_measurement"),
            format!("must lie within ±90°, got {tm}"),
        );
    }
    if finite(errors, || format!("{p}.roll"), r.roll_deg) && r.roll_deg.abs() >= 90.0 {
        err(
            errors,
            format!("{p}.roll"),
            format!("must lie within ±90°, got {}", r.roll_deg),
        );
    }
    r.tilt_deg - tm
}

/// The street side's C (given, or the format's default with its ambiguity warning) and the
/// rotation ψ used: given, or the one that turns the street side towards the facing side
/// (STANDARDS.md §1.2 step 1).
fn resolve_orientation(
    r: &RowSpec,
    p: At,
    errors: &mut Vec<SchemeError>,
    warnings: &mut Vec<String>,
) -> (f64, f64) {
    let c_street = match r.street_side_c_deg {
        Some(c) if c.is_finite() => c.rem_euclid(360.0),
        Some(c) => {
            err(
                errors,
                format!("{p}.street_side_c"),
                format!("must be finite, got {c}"),
            );
            90.0
        }
        None => {
            let (c, w) = default_street_side_c(&r.photometry);
            if let Some(w) = w {
                warnings.push(format!("{p}: {w}"));
            }
            c
        }
    };
    let psi = match r.orientation {
        Orientation::Rotation(psi) => {
            if !psi.is_finite() {
                err(
                    errors,
                    format!("{p}.orientation.rotation"),
                    "must be finite",
                );
            }
            psi.rem_euclid(360.0)
        }
        Orientation::Facing { side } => rotation_for(side, c_street),
    };
    (psi, c_street)
}

/// The carriageway with id `id`; `None` (and an error at `path`, formed only then) when no
/// strip has that id or it is not a carriageway.
fn carriageway_named<'s>(
    strips: &'s [Strip],
    index: &StripIndex<'_>,
    id: &str,
    path: impl FnOnce() -> String,
    errors: &mut Vec<SchemeError>,
) -> Option<&'s Strip> {
    match index.get(id).map(|i| &strips[i]) {
        Some(s) if s.kind == StripKind::Carriageway => Some(s),
        Some(_) => {
            err(
                errors,
                path(),
                format!("strip \"{id}\" is not a carriageway"),
            );
            None
        }
        None => {
            err(errors, path(), format!("no strip with id \"{id}\""));
            None
        }
    }
}

fn expand(
    a: &Arrangement,
    strips: &[Strip],
    index: &StripIndex<'_>,
    p: At,
    errors: &mut Vec<SchemeError>,
) -> Vec<RowSpec> {
    let find = |id: &str, field: &str, errors: &mut Vec<SchemeError>| {
        carriageway_named(strips, index, id, || format!("{p}.{field}"), errors)
    };
    if !a.overhang_m.is_finite() {
        err(errors, format!("{p}.overhang"), "must be finite");
        return vec![];
    }
    let Some(c) = find(&a.carriageway, "carriageway", errors) else {
        return vec![];
    };
    let facing = |side: Side, r: &RowSpec| -> Orientation {
        match r.orientation {
            Orientation::Facing { .. } => Orientation::Facing { side },
            Orientation::Rotation(psi) => match side {
                Side::PosY => Orientation::Rotation(psi),
                Side::NegY => Orientation::Rotation(psi + 180.0),
            },
        }
    };
    let left = |y: f64| RowSpec {
        y_m: y,
        orientation: facing(Side::PosY, &a.row),
        ..a.row.clone()
    };
    let right = |y: f64, shift: f64| RowSpec {
        y_m: y,
        x_offset_m: a.row.x_offset_m + shift,
        orientation: facing(Side::NegY, &a.row),
        ..a.row.clone()
    };
    let s = a.row.spacing_m;
    match a.kind {
        ArrangementKind::SingleLeft => vec![left(c.y0 + a.overhang_m)],
        ArrangementKind::SingleRight => vec![right(c.y1 - a.overhang_m, 0.0)],
        ArrangementKind::Opposite => {
            vec![left(c.y0 + a.overhang_m), right(c.y1 - a.overhang_m, 0.0)]
        }
        ArrangementKind::Staggered => vec![
            left(c.y0 + a.overhang_m),
            right(c.y1 - a.overhang_m, s / 2.0),
        ],
        ArrangementKind::TwinCentral | ArrangementKind::TwinCentralOpposite => {
            let Some(id2) = &a.second_carriageway else {
                err(
                    errors,
                    format!("{p}.second_carriageway"),
                    "twin central needs the second carriageway",
                );
                return vec![];
            };
            let Some(c2) = find(id2, "second_carriageway", errors) else {
                return vec![];
            };
            if c2.y0 < c.y1 {
                err(
                    errors,
                    format!("{p}.second_carriageway"),
                    "must lie at higher y than the first carriageway",
                );
                return vec![];
            }
            if !(a.arm_m.is_finite() && a.arm_m >= 0.0) {
                err(
                    errors,
                    format!("{p}.arm"),
                    format!("must be ≥ 0 m, got {}", a.arm_m),
                );
                return vec![];
            }
            let pole = a.pole_y_m.unwrap_or((c.y1 + c2.y0) / 2.0);
            // the arm towards the first carriageway faces −y, the other +y
            let mut v = vec![right(pole - a.arm_m, 0.0), left(pole + a.arm_m)];
            if a.kind == ArrangementKind::TwinCentralOpposite {
                v.push(left(c.y0 + a.overhang_m));
                v.push(right(c2.y1 - a.overhang_m, 0.0));
            }
            v
        }
    }
}

#[cfg(test)]
mod rounding_tests {
    use super::{RowSpec, ceil_clamped, floor_clamped, k_span};

    /// Values for the rounding tests: signed zeros, halves, integers and their neighbours,
    /// the clamp's ends and beyond, infinities, NaN, a subnormal, and 100 000 at random.
    fn values() -> Vec<f64> {
        let mut vals = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999999999999999,
            -2.000000000000001,
            1e15,
            -1e15,
            1e15 - 0.5,
            -1e15 + 0.5,
            4.5e15,
            -7e18,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e-320,
        ];
        for k in -5..=5 {
            let k = k as f64;
            vals.extend([k.next_up(), k.next_down()]);
        }
        let mut seed = 7u64;
        for _ in 0..100_000 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            vals.push(((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e3);
        }
        vals
    }

    /// The clamped roundings are the library's `floor`/`ceil` clamped to ±10¹⁵ and cast
    /// (NaN → 0, the saturating cast's).
    #[test]
    fn clamped_floor_and_ceil_equal_the_library() {
        for v in values() {
            assert_eq!(
                floor_clamped(v),
                v.floor().clamp(-1e15, 1e15) as i64,
                "floor {v}"
            );
            assert_eq!(
                ceil_clamped(v),
                v.ceil().clamp(-1e15, 1e15) as i64,
                "ceil {v}"
            );
        }
    }

    /// `k_span` is the rounding first, then the row's `k_range`, then the clamp: the order
    /// it replaces, on random windows, with and without a range, and NaN and infinite ends.
    #[test]
    fn k_span_equals_rounding_then_range() {
        let spec = |k_range| {
            let path = concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/tests/fixtures/photometry/aec_italo1_5p5_s05_3.140-3m.ies"
            );
            let text = std::fs::read_to_string(path).unwrap();
            let p = crate::photometry::parse(&text, &Default::default()).unwrap();
            let mut r = RowSpec::new(std::sync::Arc::new(p.photometry), 0.0, 30.0, 10.0);
            r.x_offset_m = 1.25;
            r.k_range = k_range;
            r
        };
        let vals = values();
        for k_range in [
            None,
            Some((-3, 7)),
            Some((2, 2)),
            Some((-1_000_000, 1_000_000)),
        ] {
            let r = spec(k_range);
            for w in vals.windows(2).step_by(7) {
                let (lo, hi) = (w[0] * 31.0, w[1] * 29.0);
                let mut k0 = ((lo - r.x_offset_m) / r.spacing_m).ceil();
                let mut k1 = ((hi - r.x_offset_m) / r.spacing_m).floor();
                if let Some((a, b)) = r.k_range {
                    k0 = k0.max(a as f64);
                    k1 = k1.min(b as f64);
                }
                let want = (k0.clamp(-1e15, 1e15) as i64, k1.clamp(-1e15, 1e15) as i64);
                assert_eq!(k_span(&r, lo, hi), want, "[{lo}, {hi}] {k_range:?}");
            }
        }
    }
}
