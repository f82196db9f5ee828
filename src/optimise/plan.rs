//! Validating a request, counting and decoding combinations, applying a combination to the
//! base scheme. Everything that does not depend on the layout is done here once.

use std::collections::HashMap;

use crate::compliance::{self, Metric, Problem, ResolvedClass, resolve_classes};
use crate::scheme::{
    self, ArrangementKind, RowSpec, Scheme, SchemeSpec, SurfaceRef, default_street_side_c,
};
use crate::surface::Surface;

use super::fast::Needs;
use super::{Candidate, Combination, Request, RequestError, Spacing, SpacingSearch, Values};

/// A validated request, ready to [`super::run`].
#[derive(Debug, Clone)]
pub struct Plan {
    pub request: Request,
    pub(crate) heights: Vec<Option<f64>>,
    pub(crate) overhangs: Vec<Option<f64>>,
    pub(crate) row_ys: Vec<Option<f64>>,
    pub(crate) tilts: Vec<Option<f64>>,
    pub(crate) photometry: Vec<Option<usize>>,
    pub(crate) fluxes: Vec<Option<f64>>,
    pub(crate) arrangements: Vec<Option<ArrangementKind>>,
    pub(crate) spacings: Vec<Option<f64>>,
    /// Street-side C of each candidate (index = candidate, `usize::MAX` slot = base rows are
    /// resolved in `base_spec`), computed once: it scans 4 000 intensities.
    pub(crate) street_side: Vec<f64>,
    /// The base spec with every row's street side made explicit.
    pub(crate) base_spec: SchemeSpec,
    pub(crate) needs: Needs,
    /// Reject layouts after the luminance pass when a luminance criterion fails
    /// (`search::LuminanceGate`); the answers are the same without it.
    pub(crate) early_rejection: bool,
    /// With early rejection, reject after the TI pass too when a TI criterion fails
    /// (`search::LuminanceGate`, second stage); the answers are the same without it.
    pub(crate) ti_rejection: bool,
    pub(crate) total: u64,
    pub(crate) layouts: u64,
    pub(crate) notes: Vec<String>,
}

impl Plan {
    /// Combinations per group sharing one geometry (the flux-factor values).
    pub(crate) fn group_size(&self) -> u64 {
        self.fluxes.len() as u64
    }
    /// The same plan with early rejection on or off (on by default). Off scores every layout
    /// in full; the outcome is the same bit for bit (`tests/optimise_early.rs`), only slower.
    pub fn with_early_rejection(mut self, on: bool) -> Self {
        self.early_rejection = on;
        self
    }
    /// The same plan with the TI stage of early rejection on or off (on by default; it acts
    /// only while early rejection is on). The outcome is the same bit for bit.
    pub fn with_ti_rejection(mut self, on: bool) -> Self {
        self.ti_rejection = on;
        self
    }
    /// Number of combinations.
    pub fn total(&self) -> u64 {
        self.total
    }
    /// Upper bound of layouts scored (combinations × samples of a "max" search, refinement
    /// not counted).
    pub fn layouts(&self) -> u64 {
        self.layouts
    }
}

fn problem(ps: &mut Vec<Problem>, path: impl Into<String>, message: impl Into<String>) {
    ps.push(Problem {
        path: path.into(),
        message: message.into(),
    });
}

/// Expand `v` into its values (`[None]` for `Base`), checking each with `ok`.
fn expand(
    v: &Values,
    path: &str,
    ok: &dyn Fn(f64) -> Option<String>,
    ps: &mut Vec<Problem>,
) -> Vec<Option<f64>> {
    match v {
        Values::Base => vec![None],
        Values::List(list) => {
            if list.is_empty() {
                problem(
                    ps,
                    path,
                    "list is empty (omit the variable to keep the base value)",
                );
                return vec![None];
            }
            let mut out = Vec::with_capacity(list.len());
            for (i, &x) in list.iter().enumerate() {
                if !x.is_finite() {
                    problem(
                        ps,
                        format!("{path}[{i}]"),
                        format!("must be finite, got {x}"),
                    );
                } else if let Some(m) = ok(x) {
                    problem(ps, format!("{path}[{i}]"), m);
                } else {
                    out.push(Some(x));
                }
            }
            if out.is_empty() { vec![None] } else { out }
        }
        Values::Range { min, max, step } => match range_values(*min, *max, *step) {
            Err(m) => {
                problem(ps, path, m);
                vec![None]
            }
            Ok(vals) => {
                for (name, x) in [("min", *min), ("max", *max)] {
                    if let Some(m) = ok(x) {
                        problem(ps, format!("{path}.{name}"), m);
                    }
                }
                vals.into_iter().map(Some).collect()
            }
        },
    }
}

/// Most values one range may expand to (counted before anything is allocated); the
/// combination and layout limits then bound the product of all ranges.
pub const MAX_RANGE_VALUES: u64 = 100_000;

/// Most refinement values inside one sweep interval (step / refine).
pub const MAX_REFINE_PER_STEP: f64 = 10_000.0;

/// Values min + i·step ≤ max (tolerance 1e-9·step), computed by multiplication so that no
/// rounding accumulates.
pub fn range_values(min: f64, max: f64, step: f64) -> Result<Vec<f64>, String> {
    if !(min.is_finite() && max.is_finite() && step.is_finite()) {
        return Err(format!(
            "min, max and step must be finite (got {min}, {max}, {step})"
        ));
    }
    if step <= 0.0 {
        return Err(format!("step must be > 0, got {step}"));
    }
    if max < min {
        return Err(format!("max {max} is below min {min}"));
    }
    let n = ((max - min) / step + 1e-9).floor();
    if n >= MAX_RANGE_VALUES as f64 {
        return Err(format!(
            "{} values from {min} to {max} in steps of {step}: too many",
            n + 1.0
        ));
    }
    Ok((0..=n as u64).map(|i| min + i as f64 * step).collect())
}

/// Samples of a spacing search.
pub(crate) fn search_samples(s: &SpacingSearch) -> Result<Vec<f64>, String> {
    range_values(s.min_m, s.max_m, s.step_m)
}

fn check_search(s: &SpacingSearch, path: &str, ps: &mut Vec<Problem>) -> usize {
    if !(s.min_m.is_finite() && s.min_m > 0.0) {
        problem(
            ps,
            format!("{path}.min"),
            format!("must be > 0 m, got {}", s.min_m),
        );
        return 0;
    }
    if let Some(r) = s.refine_m
        && !(r.is_finite() && r > 0.0 && r < s.step_m)
    {
        problem(
            ps,
            format!("{path}.refine"),
            format!("must be > 0 and below the step {} m, got {r}", s.step_m),
        );
    } else if let Some(r) = s.refine_m
        && s.step_m / r > MAX_REFINE_PER_STEP
    {
        problem(
            ps,
            format!("{path}.refine"),
            format!(
                "step / refine = {} refinement values per sweep interval; at most {} are \
                 allowed: use a coarser refine",
                s.step_m / r,
                MAX_REFINE_PER_STEP
            ),
        );
    }
    match search_samples(s) {
        Ok(v) => v.len(),
        Err(m) => {
            problem(ps, path, m);
            0
        }
    }
}

/// Validates the layouts at the extremes of the ranges against the scheme limits before the
/// job is accepted: the largest height with the smallest spacing (most luminaires in reach)
/// and with the largest spacing (most longitudinal points when the field is one spacing).
fn check_extremes(p: &super::Plan, c0: &Combination, ps: &mut Vec<Problem>) {
    let req = &p.request;
    let height = p
        .heights
        .iter()
        .flatten()
        .copied()
        .fold(None, |a: Option<f64>, h| Some(a.map_or(h, |a| a.max(h))));
    let (lo, hi, lo_path, hi_path) = match &req.spacing {
        Spacing::Max(s) => (
            Some(s.min_m),
            Some(s.max_m),
            "spacing.max.min",
            "spacing.max.max",
        ),
        Spacing::Values(_) => {
            let vals = p.spacings.iter().flatten().copied();
            let lo = vals
                .clone()
                .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.min(v))));
            let hi = vals.fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))));
            (lo, hi, "spacing", "spacing")
        }
        Spacing::Base => (None, None, "spacing", "spacing"),
    };
    for (spacing, spacing_path) in [(lo, lo_path), (hi, hi_path)] {
        let c = Combination {
            height_m: height.or(c0.height_m),
            spacing_m: spacing.or(c0.spacing_m),
            ..c0.clone()
        };
        if let Err(es) = p.scheme(p.spec_for(&c, spacing)) {
            for e in es {
                let path = if spacing.is_some() && e.path.ends_with(".spacing") {
                    spacing_path.to_string()
                } else if height.is_some() && e.path.ends_with(".height") {
                    "vary.height_m".to_string()
                } else {
                    format!("base.{}", e.path)
                };
                if !ps.iter().any(|q| q.path == path) {
                    problem(ps, path, e.message);
                }
            }
            return;
        }
    }
}

/// Most refinement values one search can add: every sweep interval changing verdict.
fn refinement_worst_case(s: &SpacingSearch, samples: usize) -> usize {
    match s.refine_m {
        Some(r) if r > 0.0 && s.step_m / r <= MAX_REFINE_PER_STEP => {
            ((s.step_m / r).floor() as usize).saturating_mul(samples.saturating_sub(1))
        }
        _ => 0,
    }
}

/// The resolver of named surfaces: the request's own, then the built-in CIE tables.
pub(crate) fn resolver(req: &Request) -> impl Fn(&str) -> Option<Surface> + '_ {
    move |n: &str| {
        req.surfaces
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(n))
            .map(|(_, s)| s.clone())
            .or_else(|| Surface::builtin(n))
    }
}

/// Every row template of a spec (explicit rows, then arrangement templates).
fn rows_mut(spec: &mut SchemeSpec) -> impl Iterator<Item = &mut RowSpec> {
    spec.rows
        .iter_mut()
        .chain(spec.arrangements.iter_mut().map(|a| &mut a.row))
}

/// Make the street side of every row explicit: `Scheme::new` would detect it from the IES
/// throw direction for every layout (4 000 look-ups); the value is the same.
fn fix_street_side(row: &mut RowSpec, c: f64) {
    row.street_side_c_deg.get_or_insert(c);
}

/// Validate `request`, expand its variables, count the combinations and check the limits.
/// Stages: the variables, the spacing, the ranking and limits; then (when those are valid)
/// the first layout with its classes, which says what the scorer needs, the extremes of
/// the ranges, and the combination limits.
pub fn plan(request: &Request) -> Result<super::Plan, RequestError> {
    let req = request;
    let mut ps = Vec::new();
    let axes = expand_variables(req, &mut ps);
    let (spacings, samples) = expand_spacing(&req.spacing, &mut ps);
    check_ranking(req, &mut ps);
    if !ps.is_empty() {
        return Err(RequestError::Invalid(ps));
    }
    let total = [
        axes.heights.len(),
        axes.overhangs.len(),
        axes.row_ys.len(),
        axes.tilts.len(),
        axes.photometry.len(),
        axes.fluxes.len(),
        axes.arrangements.len(),
        spacings.len(),
    ]
    .iter()
    .fold(1u64, |a, &n| a.saturating_mul(n as u64));
    let layouts = total.saturating_mul(samples as u64);
    let (street_side, notes) = street_sides(&req.vary.photometry);
    let mut p = super::Plan {
        request: req.clone(),
        heights: axes.heights,
        overhangs: axes.overhangs,
        row_ys: axes.row_ys,
        tilts: axes.tilts,
        photometry: axes.photometry,
        fluxes: axes.fluxes,
        arrangements: axes.arrangements,
        spacings,
        street_side,
        base_spec: prepared_base(req),
        needs: Needs {
            vertical: false,
            ti: false,
            skip_strips: 0,
        },
        early_rejection: true,
        ti_rejection: true,
        total,
        layouts,
        notes: Vec::new(),
    };
    let c = p.combination(0);
    check_first_layout(&mut p, &c, &mut ps);
    if ps.is_empty() {
        check_extremes(&p, &c, &mut ps);
    }
    if !ps.is_empty() {
        return Err(RequestError::Invalid(ps));
    }
    if total > req.limits.max_combinations || layouts > req.limits.max_layouts {
        return Err(RequestError::TooManyCombinations {
            combinations: total,
            layouts,
            max_combinations: req.limits.max_combinations,
            max_layouts: req.limits.max_layouts,
        });
    }
    p.notes = notes;
    Ok(p)
}

/// The values of every varied parameter but the spacing (`None` = the base scheme's).
struct Axes {
    heights: Vec<Option<f64>>,
    overhangs: Vec<Option<f64>>,
    row_ys: Vec<Option<f64>>,
    tilts: Vec<Option<f64>>,
    fluxes: Vec<Option<f64>>,
    photometry: Vec<Option<usize>>,
    arrangements: Vec<Option<ArrangementKind>>,
}

/// Variables stage: `vary.*` expanded and checked, in the order of the request's fields.
fn expand_variables(req: &Request, ps: &mut Vec<Problem>) -> Axes {
    let v = &req.vary;
    let has_rows = !req.base.rows.is_empty();
    let has_arr = !req.base.arrangements.is_empty();
    let heights = expand(
        &v.height_m,
        "vary.height_m",
        &|x| (x <= 1.5).then(|| format!("must be above the 1.5 m eye height, got {x} m")),
        ps,
    );
    let overhangs = expand(&v.overhang_m, "vary.overhang_m", &|_| None, ps);
    if v.overhang_m != Values::Base && !has_arr {
        problem(
            ps,
            "vary.overhang_m",
            "the base scheme has no arrangement to take an overhang",
        );
    }
    let row_ys = expand(&v.row_y_m, "vary.row_y_m", &|_| None, ps);
    if v.row_y_m != Values::Base && !has_rows {
        problem(
            ps,
            "vary.row_y_m",
            "the base scheme has no explicit row to move (use vary.overhang_m for arrangements)",
        );
    }
    let tilts = expand(
        &v.tilt_deg,
        "vary.tilt_deg",
        &|x| (x.abs() >= 90.0).then(|| format!("must lie within ±90°, got {x}")),
        ps,
    );
    let fluxes = expand(
        &v.flux_factor,
        "vary.flux_factor",
        &|x| (x < 0.0).then(|| format!("must be ≥ 0, got {x}")),
        ps,
    );
    let photometry = photometry_candidates(&v.photometry, ps);
    let arrangements: Vec<Option<ArrangementKind>> = if v.arrangement.is_empty() {
        vec![None]
    } else {
        if !has_arr {
            problem(
                ps,
                "vary.arrangement",
                "the base scheme has no arrangement whose kind could vary",
            );
        }
        v.arrangement.iter().copied().map(Some).collect()
    };
    Axes {
        heights,
        overhangs,
        row_ys,
        tilts,
        fluxes,
        photometry,
        arrangements,
    }
}

/// `vary.photometry`: each candidate's power and name checked; its index, or `None` for the
/// base scheme's photometry when none is given.
fn photometry_candidates(cands: &[Candidate], ps: &mut Vec<Problem>) -> Vec<Option<usize>> {
    for (i, c) in cands.iter().enumerate() {
        if let Some(p) = c.power_w
            && !(p.is_finite() && p >= 0.0)
        {
            problem(
                ps,
                format!("vary.photometry[{i}].power_w"),
                format!("must be ≥ 0 W, got {p}"),
            );
        }
        if c.name.trim().is_empty() {
            problem(
                ps,
                format!("vary.photometry[{i}].name"),
                "must not be empty",
            );
        }
    }
    if cands.is_empty() {
        vec![None]
    } else {
        (0..cands.len()).map(Some).collect()
    }
}

/// Spacing stage: the fixed spacings (`None` = the base's, or searched), and the samples a
/// "max" search scores per combination at worst (1 otherwise).
fn expand_spacing(spacing: &Spacing, ps: &mut Vec<Problem>) -> (Vec<Option<f64>>, usize) {
    match spacing {
        Spacing::Base => (vec![None], 1),
        Spacing::Values(vals) => (
            expand(
                vals,
                "spacing",
                &|x| (x <= 0.0).then(|| format!("must be > 0 m, got {x}")),
                ps,
            ),
            1,
        ),
        Spacing::Max(s) => {
            let samples = check_search(s, "spacing.max", ps).max(1);
            (
                vec![None],
                samples.saturating_add(refinement_worst_case(s, samples)),
            )
        }
    }
}

/// Ranking and limits stage: top-K, the Pareto objectives, the front's size.
fn check_ranking(req: &Request, ps: &mut Vec<Problem>) {
    let r = &req.ranking;
    if r.top_k == 0 {
        problem(ps, "ranking.top_k", "must be ≥ 1");
    }
    if !r.pareto.is_empty() {
        let mut seen = Vec::new();
        for (i, o) in r.pareto.iter().enumerate() {
            if seen.contains(o) {
                problem(
                    ps,
                    format!("ranking.pareto[{i}]"),
                    format!("objective {} listed twice", o.name()),
                );
            }
            seen.push(*o);
        }
        if seen.len() < 2 {
            problem(
                ps,
                "ranking.pareto",
                "a Pareto front needs at least 2 distinct objectives (or none)",
            );
        }
    }
    if req.limits.max_front == 0 {
        problem(ps, "limits.max_front", "must be ≥ 1");
    }
}

/// The street side of each candidate, once, and a note for each one found by detection.
fn street_sides(cands: &[Candidate]) -> (Vec<f64>, Vec<String>) {
    let mut notes = Vec::new();
    let sides = cands
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let (side, warning) = default_street_side_c(&c.photometry);
            if let Some(w) = warning {
                notes.push(format!("vary.photometry[{i}] ({}): {w}", c.name));
            }
            side
        })
        .collect();
    (sides, notes)
}

/// The base spec as every layout starts from it: rows' street sides explicit and named
/// surfaces resolved once, not per layout.
fn prepared_base(req: &Request) -> SchemeSpec {
    let mut base_spec = req.base.clone();
    for row in rows_mut(&mut base_spec) {
        let (c, _) = default_street_side_c(&row.photometry);
        fix_street_side(row, c);
    }
    resolve_surfaces(&mut base_spec, req);
    base_spec
}

/// First-layout stage: combination `c` (at the search's smallest spacing) must be a valid
/// scheme with resolvable classes; from those classes, what the scorer needs (`p.needs`).
fn check_first_layout(p: &mut super::Plan, c: &Combination, ps: &mut Vec<Problem>) {
    let req = &p.request;
    let s0 = match &req.spacing {
        Spacing::Max(s) => Some(s.min_m),
        _ => None,
    };
    let spec = p.spec_for(c, s0);
    let profile = spec.profile.clone();
    let scheme = match p.scheme(spec) {
        Ok(scheme) => scheme,
        Err(es) => {
            for e in es {
                // the first layout takes the search's smallest spacing
                let path = if s0.is_some() && e.path.ends_with(".spacing") {
                    "spacing.max.min".to_string()
                } else {
                    format!("base.{}", e.path)
                };
                problem(ps, path, e.message);
            }
            // the class problems in the same answer, from the profile as given
            let strips = compliance::ClassedStrip::of_profile(&profile);
            if let Err(es) = compliance::resolve_strip_classes(&strips, &req.checks.options()) {
                class_problems(ps, es);
            }
            return;
        }
    };
    match resolve_classes(&scheme, &req.checks.options()) {
        Err(es) => class_problems(ps, es),
        Ok(classes) if classes.is_empty() => problem(
            ps,
            "checks.classes",
            "no strip has a lighting class: nothing to check the layouts against",
        ),
        Ok(classes) => p.needs = needs_of(req, &scheme, &classes),
    }
}

/// What the grid-free scorer must compute for these classes: strips without a class are read
/// by nothing unless every strip is a lit area of the energy indicators; vertical
/// illuminances only for E_sc/E_v criteria, TI only for a TI criterion.
fn needs_of(req: &Request, scheme: &Scheme, classes: &[ResolvedClass]) -> Needs {
    let mut needs = Needs {
        vertical: false,
        ti: false,
        skip_strips: 0,
    };
    if req.energy.areas != super::EnergyAreas::All {
        for si in 0..scheme.strips.len().min(64) {
            if !classes.iter().any(|rc| rc.strip == si) {
                needs.skip_strips |= 1 << si;
            }
        }
    }
    for rc in classes {
        for cr in &rc.class.criteria {
            match cr.metric {
                Metric::EscMin | Metric::EvMin => needs.vertical = true,
                Metric::Ti => needs.ti = true,
                _ => {}
            }
        }
    }
    needs
}

impl Plan {
    /// What the grid-free scorer computes for this plan's layouts (from the classes).
    pub fn needs(&self) -> Needs {
        self.needs
    }

    /// Decode combination `index` (mixed radix, fastest first: flux factor, spacing,
    /// arrangement, photometry, tilt, row y, overhang, height).
    pub fn combination(&self, index: u64) -> Combination {
        let mut rest = index;
        let mut take = |n: usize| -> usize {
            let n = n as u64;
            let i = rest % n;
            rest /= n;
            i as usize
        };
        // fastest first: flux (layouts differing only in f_Φ share their geometry sums)
        let ifl = take(self.fluxes.len());
        let isp = take(self.spacings.len());
        let iar = take(self.arrangements.len());
        let iph = take(self.photometry.len());
        let iti = take(self.tilts.len());
        let iry = take(self.row_ys.len());
        let iov = take(self.overhangs.len());
        let ih = take(self.heights.len());
        Combination {
            index,
            height_m: self.heights[ih],
            overhang_m: self.overhangs[iov],
            row_y_m: self.row_ys[iry],
            tilt_deg: self.tilts[iti],
            photometry: self.photometry[iph]
                .map(|i| (i, self.request.vary.photometry[i].name.clone())),
            flux_factor: self.fluxes[ifl],
            arrangement: self.arrangements[iar],
            spacing_m: self.spacings[isp],
        }
    }

    /// The base spec with combination `c` applied; `spacing` (a "max" search sample)
    /// overrides every row's spacing.
    pub fn spec_for(&self, c: &Combination, spacing: Option<f64>) -> SchemeSpec {
        let mut spec = self.base_spec.clone();
        let req = &self.request;
        let spacing = spacing.or(c.spacing_m);
        if let (Some(y), Some(first)) = (c.row_y_m, spec.rows.first().map(|r| r.y_m)) {
            let dy = y - first;
            for r in &mut spec.rows {
                r.y_m += dy;
            }
        }
        for a in &mut spec.arrangements {
            if let Some(o) = c.overhang_m {
                a.overhang_m = o;
            }
            if let Some(k) = c.arrangement {
                a.kind = k;
            }
        }
        // a street side the user gave for row template `ri` (rows, then arrangements)
        let user_fixed = |ri: usize| {
            req.base
                .rows
                .iter()
                .chain(req.base.arrangements.iter().map(|a| &a.row))
                .nth(ri)
                .is_some_and(|r| r.street_side_c_deg.is_some())
        };
        for (ri, row) in rows_mut(&mut spec).enumerate() {
            if let Some(h) = c.height_m {
                row.height_m = h;
            }
            if let Some(t) = c.tilt_deg {
                row.tilt_deg = t;
            }
            if let Some(f) = c.flux_factor {
                row.flux_factor = f;
            }
            if let Some(s) = spacing {
                row.spacing_m = s;
            }
            if let Some((i, _)) = &c.photometry {
                let cand = &req.vary.photometry[*i];
                row.photometry = cand.photometry.clone();
                if let Some(p) = cand.power_w {
                    row.power_w = p;
                }
                // the candidate's own street side, unless the user fixed one for this row
                if !user_fixed(ri) {
                    row.street_side_c_deg = Some(self.street_side[*i]);
                }
            }
        }
        spec
    }

    /// Validate a spec with the request's surfaces.
    pub(crate) fn scheme(&self, spec: SchemeSpec) -> Result<Scheme, Vec<scheme::SchemeError>> {
        Scheme::new_with(spec, self.request.limits.scheme, &resolver(&self.request))
    }
}

/// Class problems with their request paths: overrides under `checks`, strips under `base`.
fn class_problems(ps: &mut Vec<Problem>, es: Vec<Problem>) {
    for e in es {
        let path = if e.path.starts_with("classes") {
            format!("checks.{}", e.path)
        } else {
            format!("base.{}", e.path)
        };
        problem(ps, path, e.message);
    }
}

/// Power per luminaire actually drawn under the power model (the same rule as an evaluation's
/// energy figures, [`crate::compliance::PowerModel::system_power_w`]).
pub(crate) fn power_of(row: &RowSpec, model: super::PowerModel) -> f64 {
    model.system_power_w(row.power_w, row.flux_factor)
}

/// Resolve the named surfaces of a spec once, so that no layout of a run looks them up again.
/// Unknown names stay named: `Scheme::new` then reports them with their path.
pub(crate) fn resolve_surfaces(spec: &mut SchemeSpec, req: &Request) {
    let res = resolver(req);
    let mut cache: HashMap<String, Option<Surface>> = HashMap::new();
    for s in &mut spec.profile {
        if let SurfaceRef::Named(n) = &s.surface {
            let got = cache.entry(n.clone()).or_insert_with(|| res(n)).clone();
            if let Some(sf) = got {
                s.surface = SurfaceRef::Resolved {
                    name: n.clone(),
                    surface: sf,
                };
            }
        }
    }
}

/// Arrangement-based default poles per spacing (see [`super::EnergySettings`]).
pub(crate) fn default_poles(spec: &SchemeSpec) -> f64 {
    let arr: f64 = spec
        .arrangements
        .iter()
        .map(|a| match a.kind {
            ArrangementKind::SingleLeft | ArrangementKind::SingleRight => 1.0,
            ArrangementKind::Opposite | ArrangementKind::Staggered => 2.0,
            ArrangementKind::TwinCentral => 1.0,
            ArrangementKind::TwinCentralOpposite => 3.0,
        })
        .sum();
    arr + spec.rows.len() as f64
}

/// Compliance-relevant options used everywhere (re-exported for batch).
pub(crate) fn checks_problems_prefix(es: Vec<compliance::Problem>) -> Vec<Problem> {
    es.into_iter()
        .map(|e| Problem {
            path: if e.path.starts_with("classes") {
                format!("checks.{}", e.path)
            } else {
                e.path
            },
            message: e.message,
        })
        .collect()
}
