//! Scoring layouts, the max-spacing search and the optimisation loop.
//!
//! # Max-spacing method
//!
//! Compliance is not monotone in the spacing S: the number of grid points N changes above
//! 30 m and at every 3 m beyond (STANDARDS.md §4.2), TI and Ul bump as luminaires enter or
//! leave the windows and the screen. A bisection assumes monotony and can skip a passing
//! island, so it is not used. Instead:
//!
//! 1. **Sweep**: every value of the sampled set Σ = {min + i·step ≤ max} is scored.
//! 2. **Refinement** (optional `refine_m`): inside every sweep interval [S_i, S_i+1] whose ends
//!    differ in verdict (each pass/fail change), every value S_i + j·refine is scored — a
//!    linear scan, not a bisection, so a change of verdict inside the interval cannot be
//!    skipped at that resolution.
//! 3. The result is the largest passing value among all scored values. Because every value
//!    of Σ is scored, it is never below the true largest passing value of Σ, and it is the
//!    largest passing value of Σ ∪ (refined values). It is then re-verified by a full
//!    evaluation ([`crate::calc::evaluate`] + [`crate::compliance::assess`]).
//!
//! The sweep costs |Σ| layouts per combination; with the grid-free scorer that is ~1 ms for
//! 20–60 m in 2 m steps.
//!
//! # Early rejection
//!
//! Scoring is split at the luminance pass (`LuminanceGate`, docs/OPTIMISE.md): a layout
//! that fails a counting L̄, Uo or Ul criterion fails, so its TI, EIR and illuminance sums
//! are not computed. The search and the ranking read only verdicts and the objectives of
//! passing layouts, which stay exact; a rejected sample's `min_margin` is the bound of the
//! luminance criteria until [`finish`] scores the failing samples of every returned trace
//! again in full, so every returned number is the one an exhaustive scoring gives.

use rayon::prelude::*;

use crate::calc;
use crate::calc::Worst;
use crate::compliance::{
    self, AreaCompliance, ArrangementEnergyInput, AssessOptions, Class, ClassedStrip,
    CriterionKind, EnergyInput, EnergyReport, Family, LitArea, Metric, MetricValues, Problem,
    ResolvedClass,
};
use crate::scheme::{Scheme, SchemeSpec};

use super::fast::{self, Needs};
use super::front::{Front, TopK, pareto_front, rank_cmp};
use super::plan::{Plan, default_poles, power_of, search_samples};
use super::{
    Cancelled, Checks, Control, EnergyAreas, EnergySettings, Error, ObjectiveValues, OptionResult,
    Outcome, Request, Spacing, SpacingSearch, Verified,
};

/// One scored spacing of a max-spacing search.
#[derive(Debug, Clone, PartialEq)]
pub struct SpacingSample {
    pub spacing_m: f64,
    pub pass: bool,
    /// Smallest margin over the counting criteria (`None` when a value is missing). Inside a
    /// [`Partial`], a failing sample may carry the early-rejection bound instead (the margin
    /// of its luminance criteria, never below the exact value); [`finish`] and
    /// [`max_spacing`] return exact values only.
    pub min_margin: Option<f64>,
    /// Scored by the refinement (not a value of the sweep).
    pub refined: bool,
    /// Why the layout could not be built at this spacing (it then counts as failing).
    pub error: Option<String>,
}

/// Result of a max-spacing search.
#[derive(Debug, Clone)]
pub struct MaxSpacing {
    /// Largest passing spacing, m (`None`: nothing passes in the range).
    pub spacing_m: Option<f64>,
    /// Every scored value, ascending in S.
    pub samples: Vec<SpacingSample>,
    /// Full re-evaluation at `spacing_m` (only from [`max_spacing`]; inside an optimisation
    /// the option carries it).
    pub verified: Option<Box<Verified>>,
}

/// What a fast score needs besides the scheme.
pub(crate) struct Ctx<'a> {
    pub checks: AssessOptions<'a>,
    pub energy: &'a EnergySettings,
    pub needs: Needs,
    /// Early rejection on the luminance criteria (`None` = score every layout in full).
    pub gate: Option<LuminanceGate>,
    /// The classes of the plan's strips, resolved once (the profile is the same in every
    /// layout); `None` when they do not resolve, and then `compliance::assess` reports why
    /// for each layout.
    pub classes: Option<Vec<ResolvedClass<'a>>>,
}

impl<'a> Ctx<'a> {
    /// The context of `plan`'s layouts, with early rejection when the plan allows it.
    pub(crate) fn of(plan: &'a Plan) -> Self {
        let checks = plan.request.checks.options();
        let gate = if plan.rejects_early() {
            LuminanceGate::of(plan, &checks, plan.ti_rejection)
        } else {
            None
        };
        let strips = ClassedStrip::of_profile(&plan.base_spec.profile);
        let classes = compliance::resolve_strip_classes(&strips, &checks).ok();
        Ctx {
            checks,
            energy: &plan.request.energy,
            needs: plan.needs,
            gate,
            classes,
        }
    }
}

/// Early rejection (docs/OPTIMISE.md, "Early rejection" and "Rejection after TI"), in two
/// stages: the classed carriageways with their class reduced to its counting Lav, Uo and Ul
/// criteria (EN 13201-2 Table 1, STANDARDS.md §6.1), checked after the luminance pass, and to
/// its counting TI criteria, checked after the TI pass. A layout that fails one of them fails
/// its class, and so the layout, whatever the metrics not yet computed give:
/// `compliance::check` decides each criterion from its own metric alone (the fTI relaxation
/// changes the TI requirement only), and a class passes only when every counting criterion
/// passes. The criteria are decided by `compliance::verdict` (the verdict and margins of
/// `compliance::check`, without its notes), on values set by
/// `compliance::set_worst_values` from the worst observer's figures of the same sums, with
/// the caller's fTI relaxation, exactly as `compliance::assess` sets them; so the verdict is
/// the same.
pub(crate) struct LuminanceGate {
    /// (strip index, its class with only the counting luminance criteria)
    classes: Vec<(usize, Class)>,
    /// The same with only the counting Ul criteria: checked on the Ul lines before the rest of
    /// the luminance pass (docs/OPTIMISE.md, "Ul lines first"); empty when no class has one.
    ul_classes: Vec<(usize, Class)>,
    /// (strip index, its class with only the counting TI criteria; empty when the TI stage
    /// is off)
    ti_classes: Vec<(usize, Class)>,
    facial_recognition: bool,
    /// fTI relaxation, percentage points (`AssessOptions::ti_relaxation_pp`).
    ti_relaxation_pp: f64,
}

/// The criteria a layout can be rejected on after the luminance pass.
const LUMINANCE_METRICS: [Metric; 3] = [Metric::Lav, Metric::Uo, Metric::Ul];

/// The criterion a layout can be rejected on after the TI pass.
const TI_METRICS: [Metric; 1] = [Metric::Ti];

impl LuminanceGate {
    /// `None` when nothing can be rejected early: no class with a luminance or TI criterion,
    /// classes that do not resolve (every layout then reports the same assessment error), or
    /// an RP-8 class (its assessment can fail per layout with an error, which must stay an
    /// error). `ti` = with the TI stage.
    fn of(plan: &Plan, checks: &AssessOptions<'_>, ti: bool) -> Option<Self> {
        let strips = ClassedStrip::of_profile(&plan.base_spec.profile);
        let resolved = compliance::resolve_strip_classes(&strips, checks).ok()?;
        if resolved.iter().any(|r| r.class.family == Family::RP8) {
            return None;
        }
        let classes = reduced_classes(&resolved, &LUMINANCE_METRICS);
        let ul_classes = reduced_classes(&resolved, &[Metric::Ul]);
        let ti_classes = if ti {
            reduced_classes(&resolved, &TI_METRICS)
        } else {
            Vec::new()
        };
        (!classes.is_empty() || !ti_classes.is_empty()).then_some(LuminanceGate {
            classes,
            ul_classes,
            ti_classes,
            facial_recognition: checks.facial_recognition,
            ti_relaxation_pp: checks.ti_relaxation_pp,
        })
    }

    /// Whether some class has a Ul criterion, so that the Ul lines can reject a layout
    /// before the rest of its luminance pass.
    pub(crate) fn checks_ul(&self) -> bool {
        !self.ul_classes.is_empty()
    }

    /// `Some(bound)` when a luminance criterion fails: the layout fails. `bound` is the smallest
    /// margin of the luminance criteria (`None` when one has no value), an upper bound of the
    /// layout's `min_margin` over all criteria (a minimum over a superset is never larger).
    /// `None` when every luminance criterion passes: the layout must be scored further.
    fn rejects(&self, worst: &[(usize, Worst)]) -> Option<Option<f64>> {
        self.fails(&self.classes, worst)
    }

    /// [`LuminanceGate::rejects`] on the Ul criteria alone, with `worst` from the Ul lines
    /// (`fast::Raw::ul_worst_maintained`): the same verdict for them, and their smallest
    /// margin, again an upper bound of the layout's `min_margin`.
    fn rejects_on_ul(&self, worst: &[(usize, Worst)]) -> Option<Option<f64>> {
        self.fails(&self.ul_classes, worst)
    }

    /// Whether the TI stage can reject anything (a class with a counting TI criterion).
    fn checks_ti(&self) -> bool {
        !self.ti_classes.is_empty()
    }

    /// [`LuminanceGate::rejects`] for the TI criteria, on worst values with fTI
    /// (`fast::Raw::ti_worst`).
    fn rejects_on_ti(&self, worst: &[(usize, Worst)]) -> Option<Option<f64>> {
        self.fails(&self.ti_classes, worst)
    }

    /// `Some(bound)` when a criterion of `classes` fails, with the smallest margin of their
    /// counting criteria as the bound (see [`LuminanceGate::rejects`]).
    fn fails(&self, classes: &[(usize, Class)], worst: &[(usize, Worst)]) -> Option<Option<f64>> {
        let mut fails = false;
        let mut bound = Some(f64::INFINITY);
        for (strip, class) in classes {
            let Some((_, w)) = worst.iter().find(|(s, _)| s == strip) else {
                continue;
            };
            // as `compliance::assess` sets them (worst observer of the carriageway)
            let mut values = MetricValues::new();
            values.facial_recognition = self.facial_recognition;
            values.ti_relaxation_pp = self.ti_relaxation_pp;
            compliance::set_worst_values(&mut values, w);
            let (pass, least) = compliance::verdict(class, &values);
            fails |= !pass;
            bound = bound.zip(least).map(|(a, b)| a.min(b));
        }
        fails.then(|| bound.filter(|m| m.is_finite()))
    }
}

/// The resolved classes that have counting criteria on `metrics`, each reduced to those
/// criteria.
fn reduced_classes(resolved: &[ResolvedClass<'_>], metrics: &[Metric]) -> Vec<(usize, Class)> {
    resolved
        .iter()
        .filter_map(|r| {
            let criteria: Vec<_> = r
                .class
                .criteria
                .iter()
                .filter(|c| metrics.contains(&c.metric) && c.kind != CriterionKind::Advisory)
                .cloned()
                .collect();
            (!criteria.is_empty()).then(|| {
                (
                    r.strip,
                    Class {
                        criteria,
                        ..r.class.clone()
                    },
                )
            })
        })
        .collect()
}

impl Ctx<'_> {
    /// `compliance::assess` of a layout, with the classes resolved once.
    fn assess(
        &self,
        scheme: &Scheme,
        ev: &calc::Evaluation,
    ) -> Result<Vec<AreaCompliance>, Vec<Problem>> {
        match &self.classes {
            Some(c) => compliance::assess_resolved(scheme, ev, &self.checks, c),
            None => compliance::assess(scheme, ev, &self.checks),
        }
    }
}

/// Fast verdict of one layout.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Score {
    pub pass: bool,
    pub min_margin: Option<f64>,
    pub objectives: ObjectiveValues,
}

pub(crate) fn min_margin(areas: &[AreaCompliance]) -> Option<f64> {
    let mut m = f64::INFINITY;
    for a in areas {
        for c in a.check.criteria.iter().filter(|c| c.counts) {
            m = m.min(c.margin?);
        }
    }
    m.is_finite().then_some(m)
}

/// EN 13201-5 indicators of a layout (STANDARDS.md §7): one repeat unit of the reference row's
/// spacing S; luminaires per S = Σ_rows S/S_row; areas = the classed strips (or all) with their
/// maintained Ē.
pub(crate) fn energy_of(
    scheme: &Scheme,
    ev: &calc::Evaluation,
    areas: &[AreaCompliance],
    poles_per_spacing: f64,
    settings: &EnergySettings,
) -> Result<EnergyReport, String> {
    let s = scheme.rows[scheme.rules.reference_row].spec.spacing_m;
    let (mut lum, mut power) = (0.0, 0.0);
    for r in &scheme.rows {
        let per = s / r.spec.spacing_m;
        lum += per;
        power += per * power_of(&r.spec, settings.power_model);
    }
    let use_all = settings.areas == EnergyAreas::All || areas.is_empty();
    let lit: Vec<LitArea> = ev
        .strips
        .iter()
        .filter(|st| use_all || areas.iter().any(|a| a.strip == st.strip))
        .filter(|st| st.metrics.eav > 0.0)
        .map(|st| LitArea {
            name: st.id.clone(),
            width_m: scheme.strips[st.strip].width(),
            eav_lx: st.metrics.eav,
        })
        .collect();
    if lit.is_empty() {
        return Err("no lit area with Ē > 0: D_P is undefined".into());
    }
    let input = EnergyInput {
        arrangements: vec![ArrangementEnergyInput {
            name: "scheme".into(),
            spacing_m: s,
            luminaires_per_spacing: lum,
            poles_per_spacing,
            luminaire_power_w: if lum > 0.0 { power / lum } else { 0.0 },
            areas: lit,
        }],
        profile: settings.profile.clone(),
    };
    compliance::energy(&input).map_err(|e| e.to_string())
}

fn objectives_of(scheme: &Scheme, report: Option<&EnergyReport>) -> ObjectiveValues {
    let s = scheme.rows[scheme.rules.reference_row].spec.spacing_m;
    match report {
        Some(r) => ObjectiveValues {
            spacing_m: s,
            dp: r.total.dp,
            de: r.total.de,
            w_per_km: r.total.w_per_km,
            poles_per_km: r.total.poles_per_km,
        },
        None => ObjectiveValues {
            spacing_m: s,
            dp: f64::NAN,
            de: f64::NAN,
            w_per_km: f64::NAN,
            poles_per_km: f64::NAN,
        },
    }
}

fn poles_of(spec: &SchemeSpec, settings: &EnergySettings) -> f64 {
    settings
        .poles_per_spacing
        .unwrap_or_else(|| default_poles(spec))
}

/// Score one layout with the grid-free evaluation. `Err` = the layout is not a valid scheme.
pub(crate) fn score(plan: &Plan, ctx: &Ctx<'_>, spec: SchemeSpec) -> Result<Score, String> {
    let poles = poles_of(&spec, ctx.energy);
    let scheme = plan.scheme(spec).map_err(|es| {
        es.first()
            .map(|e| e.to_string())
            .unwrap_or_else(|| "invalid scheme".into())
    })?;
    let factors = fast::factors_of(&scheme);
    let mut raw = luminance_first(ctx, &scheme);
    if let Some(r) = rejected_on_ul(ctx, &raw, &scheme, &factors) {
        return Ok(r);
    }
    raw.luminance_rest();
    if let Some(r) = rejected(ctx, &raw, &scheme, &factors) {
        return Ok(r);
    }
    if let Some(r) = rejected_on_ti(ctx, &mut raw, &scheme, &factors) {
        return Ok(r);
    }
    raw.complete();
    let ev = raw.finish(&factors);
    let areas = ctx.assess(&scheme, &ev).map_err(|es| {
        es.first()
            .map(|e| e.to_string())
            .unwrap_or_else(|| "assessment failed".into())
    })?;
    let energy = energy_of(&scheme, &ev, &areas, poles, ctx.energy).ok();
    Ok(Score {
        pass: !areas.is_empty() && areas.iter().all(|a| a.check.pass),
        min_margin: min_margin(&areas),
        objectives: objectives_of(&scheme, energy.as_ref()),
    })
}

/// The first part of a layout's luminance pass: the Ul lines when the gate checks Ul (the rest
/// follows with `Raw::luminance_rest` unless they reject it), else every point.
fn luminance_first<'s>(ctx: &Ctx<'_>, scheme: &'s Scheme) -> fast::Raw<'s> {
    if ctx.gate.as_ref().is_some_and(LuminanceGate::checks_ul) {
        fast::Raw::luminance_ul_lines(scheme, ctx.needs)
    } else {
        fast::Raw::luminance(scheme, ctx.needs)
    }
}

/// The score of a layout that fails a Ul criterion on its Ul lines
/// ([`LuminanceGate::rejects_on_ul`]); `None` when the rest of its luminance pass is needed.
fn rejected_on_ul(
    ctx: &Ctx<'_>,
    raw: &fast::Raw<'_>,
    scheme: &Scheme,
    factors: &[(f64, f64)],
) -> Option<Score> {
    let gate = ctx.gate.as_ref().filter(|g| g.checks_ul())?;
    let bound = gate.rejects_on_ul(&raw.ul_worst_maintained(factors))?;
    Some(rejection(scheme, bound))
}

/// The score of a layout that fails a luminance criterion ([`LuminanceGate`]), from its
/// luminance sums alone; `None` when it must be scored in full. Its `min_margin` is the
/// gate's bound; [`finish`] replaces it by the exact value in every trace it returns.
fn rejected(
    ctx: &Ctx<'_>,
    raw: &fast::Raw<'_>,
    scheme: &Scheme,
    factors: &[(f64, f64)],
) -> Option<Score> {
    let bound = ctx
        .gate
        .as_ref()?
        .rejects(&raw.luminance_worst_maintained(factors))?;
    Some(rejection(scheme, bound))
}

/// The score of a layout that passes its luminance criteria and fails a TI criterion
/// ([`LuminanceGate`], second stage), from its luminance and TI sums; `None` when it must be
/// scored in full. Computes the TI sums of `raw` (once) when the gate has a TI stage; its
/// `min_margin` is the gate's bound, as in [`rejected`].
fn rejected_on_ti(
    ctx: &Ctx<'_>,
    raw: &mut fast::Raw<'_>,
    scheme: &Scheme,
    factors: &[(f64, f64)],
) -> Option<Score> {
    let gate = ctx.gate.as_ref().filter(|g| g.checks_ti())?;
    raw.complete_ti();
    let bound = gate.rejects_on_ti(&raw.ti_worst(factors))?;
    Some(rejection(scheme, bound))
}

/// The score of a rejected layout: failing, with the gate's bound as its `min_margin` and no
/// objectives (nothing ranks a failing layout).
fn rejection(scheme: &Scheme, bound: Option<f64>) -> Score {
    Score {
        pass: false,
        min_margin: bound,
        objectives: objectives_of(scheme, None),
    }
}

/// Full evaluation of one layout: `Scheme::new`, [`calc::evaluate`], `compliance::assess`,
/// energy. Problems carry paths into the spec.
pub fn verify_spec(
    spec: SchemeSpec,
    surfaces: &[(String, crate::surface::Surface)],
    checks: &Checks,
    energy: &EnergySettings,
) -> Result<Verified, Vec<Problem>> {
    let poles = poles_of(&spec, energy);
    let resolve = |n: &str| {
        surfaces
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(n))
            .map(|(_, s)| s.clone())
            .or_else(|| crate::surface::Surface::builtin(n))
    };
    let scheme = Scheme::new_with(spec.clone(), crate::scheme::Limits::default(), &resolve)
        .map_err(|es| {
            es.into_iter()
                .map(|e| Problem {
                    path: e.path,
                    message: e.message,
                })
                .collect::<Vec<_>>()
        })?;
    let ev = calc::evaluate(&scheme, &calc::Control::none()).map_err(|_| {
        vec![Problem {
            path: String::new(),
            message: "evaluation cancelled".into(),
        }]
    })?;
    let opts = checks.options();
    let areas =
        compliance::assess(&scheme, &ev, &opts).map_err(super::plan::checks_problems_prefix)?;
    let mut notes = scheme.warnings.clone();
    let energy_r = match energy_of(&scheme, &ev, &areas, poles, energy) {
        Ok(r) => Some(r),
        Err(m) => {
            notes.push(format!("energy: {m}"));
            None
        }
    };
    Ok(Verified {
        objectives: objectives_of(&scheme, energy_r.as_ref()),
        pass: !areas.is_empty() && areas.iter().all(|a| a.check.pass),
        min_margin: min_margin(&areas),
        spec,
        evaluation: ev,
        compliance: areas,
        energy: energy_r,
        notes,
    })
}

/// Score the layouts of one geometry that differ only in their flux factor (`fluxes`, one
/// per combination of the group; `spec` is the first one's layout). The geometry sums
/// ([`fast::Raw`]: Σ I·r/H², Σ E_eye/θ², Σ I·H/d³ … per row, without any factor) are computed
/// once and finished per flux factor; finishing multiplies by each row's f_Φ and f_Φ·MF and
/// adds the rows in the evaluator's order, so every score equals [`score`] of that layout on
/// its own (`tests/optimise_fast.rs` checks the finished metrics against `calc::evaluate`).
pub(crate) fn score_group(
    plan: &Plan,
    ctx: &Ctx<'_>,
    spec: SchemeSpec,
    fluxes: &[Option<f64>],
) -> Vec<Result<Score, String>> {
    if fluxes.len() <= 1 {
        return vec![score(plan, ctx, spec)];
    }
    let poles = poles_of(&spec, ctx.energy);
    let scheme = match plan.scheme(spec) {
        Ok(s) => s,
        Err(es) => {
            let m = es
                .first()
                .map(|e| e.to_string())
                .unwrap_or_else(|| "invalid scheme".into());
            return fluxes.iter().map(|_| Err(m.clone())).collect();
        }
    };
    let mut raw = luminance_first(ctx, &scheme);
    // the Ul lines may reject every flux factor of the group (factors as `factors_of` gives
    // them for the scheme with that flux factor; the spacing the objectives read is the same)
    let on_ul: Vec<Option<Score>> = fluxes
        .iter()
        .map(|f| rejected_on_ul(ctx, &raw, &scheme, &fast::factors_with_flux(&scheme, *f)))
        .collect();
    if on_ul.iter().all(Option::is_some) {
        return on_ul.into_iter().flatten().map(Ok).collect();
    }
    raw.luminance_rest();
    let mut out = Vec::with_capacity(fluxes.len());
    for f in fluxes {
        let mut sc = scheme.clone();
        if let Some(f) = f {
            for r in &mut sc.rows {
                r.spec.flux_factor = *f;
            }
        }
        let factors = fast::factors_of(&sc);
        if let Some(r) = rejected(ctx, &raw, &sc, &factors)
            .or_else(|| rejected_on_ti(ctx, &mut raw, &sc, &factors))
        {
            out.push(Ok(r));
            continue;
        }
        // the TI, EIR and illuminance sums once, for the first flux factor that needs them
        raw.complete();
        let ev = raw.finish(&factors);
        out.push(
            ctx.assess(&sc, &ev)
                .map_err(|es| {
                    es.first()
                        .map(|e| e.to_string())
                        .unwrap_or_else(|| "assessment failed".into())
                })
                .map(|areas| {
                    let energy = energy_of(&sc, &ev, &areas, poles, ctx.energy).ok();
                    Score {
                        pass: !areas.is_empty() && areas.iter().all(|a| a.check.pass),
                        min_margin: min_margin(&areas),
                        objectives: objectives_of(&sc, energy.as_ref()),
                    }
                }),
        );
    }
    out
}

fn sample_of(s: f64, refined: bool, r: Result<Score, String>) -> (SpacingSample, Option<Score>) {
    match r {
        Ok(sc) => (
            SpacingSample {
                spacing_m: s,
                pass: sc.pass,
                min_margin: sc.min_margin,
                refined,
                error: None,
            },
            Some(sc),
        ),
        Err(m) => (
            SpacingSample {
                spacing_m: s,
                pass: false,
                min_margin: None,
                refined,
                error: Some(m),
            },
            None,
        ),
    }
}

/// Max-spacing search for one combination (method in the module docs). `Err(())` = cancelled.
pub(crate) fn search_max(
    plan: &Plan,
    ctx: &Ctx<'_>,
    c: &super::Combination,
    search: &SpacingSearch,
    control: &Control<'_>,
    parallel: bool,
) -> Result<(MaxSpacing, Option<Score>), ()> {
    search_max_group(
        plan,
        ctx,
        std::slice::from_ref(c),
        search,
        control,
        parallel,
    )
    .map(|mut v| v.remove(0))
}

/// Max-spacing searches of the combinations of one geometry group (same layout but for the
/// flux factor): the sweep scores each spacing sample for all of them with one set of geometry
/// sums ([`score_group`]); the refinement runs per combination (its intervals differ).
pub(crate) fn search_max_group(
    plan: &Plan,
    ctx: &Ctx<'_>,
    combos: &[super::Combination],
    search: &SpacingSearch,
    control: &Control<'_>,
    parallel: bool,
) -> Result<Vec<(MaxSpacing, Option<Score>)>, ()> {
    let sweep = search_samples(search).unwrap_or_default();
    let fluxes: Vec<Option<f64>> = combos.iter().map(|c| c.flux_factor).collect();
    let group = |s: f64| -> Option<Vec<(SpacingSample, Option<Score>)>> {
        if control.cancelled() {
            return None;
        }
        let r = score_group(plan, ctx, plan.spec_for(&combos[0], Some(s)), &fluxes);
        control.add_layouts(r.len() as u64);
        Some(r.into_iter().map(|r| sample_of(s, false, r)).collect())
    };
    let swept: Vec<Vec<(SpacingSample, Option<Score>)>> = if parallel {
        sweep.par_iter().map(|&s| group(s)).collect::<Option<_>>()
    } else {
        sweep.iter().map(|&s| group(s)).collect::<Option<_>>()
    }
    .ok_or(())?;
    // the refinement values of each combination; a value that several combinations of the
    // group need (the same sweep interval changes verdict for several flux factors) is scored
    // once for all of them, sharing its geometry sums like a sweep value
    let mut refined: Vec<Vec<(SpacingSample, Option<Score>)>> = vec![Vec::new(); combos.len()];
    if let Some(r) = search.refine_m {
        let mut wanted: Vec<(f64, usize)> = Vec::new();
        for ci in 0..combos.len() {
            if control.cancelled() {
                return Err(());
            }
            let column: Vec<&SpacingSample> = swept.iter().map(|v| &v[ci].0).collect();
            wanted.extend(refinement_values(&column, r).into_iter().map(|s| (s, ci)));
        }
        wanted.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let shared: Vec<(f64, Vec<usize>)> = wanted
            .chunk_by(|x, y| x.0.to_bits() == y.0.to_bits())
            .map(|c| (c[0].0, c.iter().map(|&(_, ci)| ci).collect()))
            .collect();
        let at =
            |(s, cis): &(f64, Vec<usize>)| -> Option<Vec<(usize, SpacingSample, Option<Score>)>> {
                if control.cancelled() {
                    return None;
                }
                let fl: Vec<Option<f64>> = cis.iter().map(|&ci| fluxes[ci]).collect();
                let r = score_group(plan, ctx, plan.spec_for(&combos[cis[0]], Some(*s)), &fl);
                control.add_layouts(r.len() as u64);
                Some(
                    cis.iter()
                        .zip(r)
                        .map(|(&ci, r)| {
                            let (sample, score) = sample_of(*s, true, r);
                            (ci, sample, score)
                        })
                        .collect(),
                )
            };
        let scored: Vec<Vec<(usize, SpacingSample, Option<Score>)>> = if parallel {
            shared.par_iter().map(at).collect::<Option<_>>()
        } else {
            shared.iter().map(at).collect::<Option<_>>()
        }
        .ok_or(())?;
        for (ci, sample, score) in scored.into_iter().flatten() {
            refined[ci].push((sample, score));
        }
    }
    let mut out = Vec::with_capacity(combos.len());
    for (ci, more) in refined.into_iter().enumerate() {
        let mut all: Vec<(SpacingSample, Option<Score>)> =
            swept.iter().map(|v| v[ci].clone()).collect();
        if !more.is_empty() {
            all.extend(more);
            all.sort_by(|x, y| x.0.spacing_m.total_cmp(&y.0.spacing_m));
        }
        let best = all.iter().rev().find(|(s, _)| s.pass);
        let best_score = best.and_then(|(_, sc)| *sc);
        let spacing_m = best.map(|(s, _)| s.spacing_m);
        out.push((
            MaxSpacing {
                spacing_m,
                samples: all.into_iter().map(|(s, _)| s).collect(),
                verified: None,
            },
            best_score,
        ));
    }
    Ok(out)
}

impl Plan {
    /// Whether the sweep rejects layouts early ([`LuminanceGate`]). A max-spacing trace of a
    /// returned option has its failing samples scored again in full ([`exact_traces`]), so
    /// when the options returned can be most of the combinations (no more than 2·K of them)
    /// early rejection would save nothing and cost a second luminance pass: it is off.
    fn rejects_early(&self) -> bool {
        let few = matches!(self.request.spacing, Spacing::Max(_))
            && self.total <= 2 * self.request.ranking.top_k as u64;
        self.early_rejection && !few
    }
}

/// The refinement values of one combination's sweep (ascending in S): every
/// S_i + j·`refine` strictly inside each interval [S_i, S_i+1] whose ends differ in verdict.
fn refinement_values(sweep: &[&SpacingSample], refine: f64) -> Vec<f64> {
    let mut fine = Vec::new();
    for w in sweep.windows(2) {
        let (a, b) = (w[0], w[1]);
        if a.pass != b.pass {
            let mut j = 1u64;
            loop {
                let s = a.spacing_m + j as f64 * refine;
                if s >= b.spacing_m - 1e-9 * refine {
                    break;
                }
                fine.push(s);
                j += 1;
            }
        }
    }
    fine
}

/// Outcome of one combination in the sweep.
struct ComboOut {
    index: u64,
    /// (objectives, spacing, max-spacing trace) of its passing layout.
    best: Option<(ObjectiveValues, f64, Option<MaxSpacing>)>,
    invalid: Option<String>,
    layouts: u64,
}

/// Run the combinations of geometry group `g` (indices g·n_f … g·n_f + n_f − 1, n_f = number of
/// flux factors, the fastest digit of the combination index). `None` = cancelled.
fn run_group(
    plan: &Plan,
    ctx: &Ctx<'_>,
    g: u64,
    control: &Control<'_>,
    parallel_inside: bool,
) -> Option<Vec<ComboOut>> {
    if control.cancelled() {
        return None;
    }
    let nf = plan.group_size();
    let combos: Vec<super::Combination> = (g * nf..((g + 1) * nf).min(plan.total))
        .map(|i| plan.combination(i))
        .collect();
    match &plan.request.spacing {
        Spacing::Max(search) => {
            let found =
                search_max_group(plan, ctx, &combos, search, control, parallel_inside).ok()?;
            Some(
                combos
                    .iter()
                    .zip(found)
                    .map(|(c, (ms, sc))| {
                        let layouts = ms.samples.len() as u64;
                        let invalid = if ms.samples.iter().all(|s| s.error.is_some()) {
                            ms.samples.first().and_then(|s| s.error.clone())
                        } else {
                            None
                        };
                        let best = match (ms.spacing_m, sc) {
                            (Some(s), Some(sc)) => Some((sc.objectives, s, Some(ms))),
                            _ => None,
                        };
                        ComboOut {
                            index: c.index,
                            best,
                            invalid,
                            layouts,
                        }
                    })
                    .collect(),
            )
        }
        _ => {
            let fluxes: Vec<Option<f64>> = combos.iter().map(|c| c.flux_factor).collect();
            let r = score_group(plan, ctx, plan.spec_for(&combos[0], None), &fluxes);
            control.add_layouts(r.len() as u64);
            Some(
                combos
                    .iter()
                    .zip(r)
                    .map(|(c, r)| match r {
                        Ok(sc) => ComboOut {
                            index: c.index,
                            best: sc
                                .pass
                                .then_some((sc.objectives, sc.objectives.spacing_m, None)),
                            invalid: None,
                            layouts: 1,
                        },
                        Err(m) => ComboOut {
                            index: c.index,
                            best: None,
                            invalid: Some(m),
                            layouts: 1,
                        },
                    })
                    .collect(),
            )
        }
    }
}

/// What an option carries besides its objectives: its spacing, m, and the max-spacing trace.
pub type Payload = (f64, Option<MaxSpacing>);

/// A candidate kept by a partial run: (objectives, combination index, payload).
pub type Kept = (ObjectiveValues, u64, Payload);

/// The sweep of a range of geometry groups (a work unit of a distributed optimisation): sums,
/// the first invalid-combination notes in combination order, and the candidates of the range.
/// [`finish`] merges partials into the one [`Outcome`] a single run gives.
#[derive(Debug, Clone, Default)]
pub struct Partial {
    /// Geometry groups `lo..hi` of [`Plan::groups`].
    pub lo: u64,
    pub hi: u64,
    pub done: u64,
    pub layouts_evaluated: u64,
    pub passing: u64,
    pub invalid: u64,
    /// The first [`INVALID_NOTES`] invalid-combination notes of the range, in index order.
    pub invalid_notes: Vec<String>,
    /// The range's top 2·K by the ranking order ([`rank_cmp`]).
    pub top: Vec<Kept>,
    /// The range's non-dominated candidates (empty when no Pareto objectives).
    pub front: Vec<Kept>,
    /// Stopped by the cancel flag before every group of the range was scored.
    pub cancelled: bool,
}

/// Invalid-combination notes kept in an outcome.
pub const INVALID_NOTES: usize = 5;

impl Plan {
    /// Geometry groups (combinations differing only in the flux factor): the unit a sweep
    /// splits on, so that a group's shared geometry sums are the same in every split.
    pub fn groups(&self) -> u64 {
        self.total.div_ceil(self.group_size().max(1))
    }

    /// Combinations in groups `lo..hi`.
    pub fn combinations_in(&self, lo: u64, hi: u64) -> u64 {
        let nf = self.group_size().max(1);
        (hi.saturating_mul(nf)).min(self.total) - (lo.saturating_mul(nf)).min(self.total)
    }
}

/// Score the geometry groups `lo..hi` (in parallel, merged in combination order).
/// A set cancel flag stops the sweep within milliseconds; the partial is marked `cancelled`.
pub fn run_groups(plan: &Plan, control: &Control<'_>, lo: u64, hi: u64) -> Partial {
    let req = &plan.request;
    let ctx = Ctx::of(plan);
    let hi = hi.min(plan.groups());
    let rank_by = req.ranking.rank_by;
    let objectives = &req.ranking.pareto;
    let mut top: TopK<Payload> = TopK::new(req.ranking.top_k.saturating_mul(2), rank_by);
    let mut front: Front<Payload> = Front::default();
    let mut out = Partial {
        lo,
        hi,
        ..Partial::default()
    };
    // few combinations with a long sweep each: parallelise inside the sweep instead
    let threads = rayon::current_num_threads() as u64;
    let nf = plan.group_size().max(1);
    let parallel_inside = hi.saturating_sub(lo) < threads;
    // 256 combinations at a time
    let chunk: u64 = (256 / nf).max(1);
    let mut start = lo;
    while start < hi && !control.cancelled() {
        let end = (start + chunk).min(hi);
        let results: Vec<Option<Vec<ComboOut>>> = (start..end)
            .into_par_iter()
            .map(|g| run_group(plan, &ctx, g, control, parallel_inside))
            .collect();
        let mut finished = 0u64;
        for r in results.into_iter().flatten().flatten() {
            finished += 1;
            out.done += 1;
            out.layouts_evaluated += r.layouts;
            if let Some(m) = r.invalid {
                out.invalid += 1;
                if out.invalid_notes.len() < INVALID_NOTES {
                    out.invalid_notes.push(format!(
                        "combination {} is not a valid scheme: {m}",
                        r.index
                    ));
                }
            }
            if let Some((v, s, ms)) = r.best {
                out.passing += 1;
                if !objectives.is_empty() {
                    front.insert(v, r.index, (s, ms.clone()), objectives);
                }
                top.insert(v, r.index, (s, ms));
            }
        }
        control.add_done(finished);
        start = end;
    }
    out.cancelled = out.done < plan.combinations_in(lo, hi);
    out.top = top.items;
    out.front = front.items;
    out
}

/// Run a planned optimisation: score every combination (in parallel, merged in combination
/// order), keep the top-K and the Pareto front, re-verify them by full evaluations.
/// A set cancel flag stops the sweep within milliseconds; the partial result (re-verified)
/// comes back in [`Cancelled::partial`].
pub fn run(plan: &Plan, control: &Control<'_>) -> Result<Outcome, Cancelled> {
    control.set_total(plan.total);
    let part = run_groups(plan, control, 0, plan.groups());
    finish(plan, vec![part])
}

/// Merges the partials of disjoint group ranges and re-verifies the options to return: the
/// same [`Outcome`] as one [`run`] over their union, bit for bit. The top-K keeps the first
/// 2·K of a total order ([`rank_cmp`]: objectives, then combination index), so the first
/// 2·K of the union are among the parts' first 2·K; a candidate dominated in the union is
/// dominated by a non-dominated one (domination is transitive), which its part kept. Notes
/// and sums are taken in group order. Partials may come in any order.
pub fn finish(plan: &Plan, parts: Vec<Partial>) -> Result<Outcome, Cancelled> {
    let (mut out, top, front) = merge_parts(plan, parts);
    let verified = reverify(plan, &top, &front);
    out.layouts_verified = verified.len() as u64;
    note_reverify_failures(&verified, &mut out);
    let returned = Returned {
        plan,
        verified: &verified,
    };
    out.top = returned.top(&top);
    if !plan.request.ranking.pareto.is_empty() {
        out.pareto = returned.front(&front, &mut out.notes);
    }
    exact_traces(plan, &mut out);
    if out.cancelled {
        Err(Cancelled {
            partial: Box::new(out),
        })
    } else {
        Ok(out)
    }
}

/// The partials' counts, notes, top-K candidates (2·K) and front candidates, taken in group
/// order.
fn merge_parts(plan: &Plan, mut parts: Vec<Partial>) -> (Outcome, TopK<Payload>, Front<Payload>) {
    let req = &plan.request;
    let objectives = &req.ranking.pareto;
    parts.sort_by_key(|p| p.lo);
    let mut top: TopK<Payload> =
        TopK::new(req.ranking.top_k.saturating_mul(2), req.ranking.rank_by);
    let mut front: Front<Payload> = Front::default();
    let mut out = Outcome {
        total: plan.total,
        notes: plan.notes.clone(),
        ..Outcome::default()
    };
    let mut invalid_notes = 0;
    let mut cancelled = false;
    for p in parts {
        out.done += p.done;
        out.layouts_evaluated += p.layouts_evaluated;
        out.passing += p.passing;
        out.invalid += p.invalid;
        cancelled |= p.cancelled;
        for n in p.invalid_notes {
            if invalid_notes < INVALID_NOTES {
                invalid_notes += 1;
                out.notes.push(n);
            }
        }
        for (v, i, t) in p.top {
            top.insert(v, i, t);
        }
        if !objectives.is_empty() {
            for (v, i, t) in p.front {
                front.insert(v, i, t, objectives);
            }
        }
    }
    out.cancelled = cancelled || out.done < plan.total;
    (out, top, front)
}

/// Every candidate to return, re-verified by a full evaluation (in parallel), by
/// combination index ascending.
fn reverify(
    plan: &Plan,
    top: &TopK<Payload>,
    front: &Front<Payload>,
) -> Vec<(u64, Result<Verified, Vec<Problem>>)> {
    let req = &plan.request;
    let mut wanted: Vec<u64> = top
        .items
        .iter()
        .map(|(_, i, _)| *i)
        .chain(front.items.iter().map(|(_, i, _)| *i))
        .collect();
    wanted.sort_unstable();
    wanted.dedup();
    let spacing_of = |i: u64| -> f64 {
        top.items
            .iter()
            .chain(front.items.iter())
            .find(|(_, j, _)| *j == i)
            .map(|(_, _, p)| p.0)
            .unwrap_or(f64::NAN)
    };
    let is_max = matches!(req.spacing, Spacing::Max(_));
    wanted
        .par_iter()
        .map(|&i| {
            let c = plan.combination(i);
            let s = spacing_of(i);
            let spec = plan.spec_for(&c, is_max.then_some(s));
            (
                i,
                verify_spec(spec, &req.surfaces, &req.checks, &req.energy),
            )
        })
        .collect()
}

/// A note and a count for every candidate whose full evaluation does not confirm its pass.
fn note_reverify_failures(verified: &[(u64, Result<Verified, Vec<Problem>>)], out: &mut Outcome) {
    for (i, r) in verified {
        match r {
            Ok(v) if v.pass => {}
            Ok(_) => {
                out.reverify_failures += 1;
                out.notes.push(format!(
                    "combination {i}: the full evaluation does not confirm the pass; dropped"
                ));
            }
            Err(ps) => {
                out.reverify_failures += 1;
                out.notes.push(format!(
                    "combination {i}: re-verification failed: {}",
                    ps.first().map(|p| p.to_string()).unwrap_or_default()
                ));
            }
        }
    }
}

/// The options returned: candidates whose re-verification confirms their pass, with the
/// re-verified figures, ranked on those.
struct Returned<'a> {
    plan: &'a Plan,
    verified: &'a [(u64, Result<Verified, Vec<Problem>>)],
}

impl Returned<'_> {
    fn confirmed(&self, i: u64) -> Option<&Verified> {
        self.verified
            .iter()
            .find(|(j, _)| *j == i)
            .and_then(|(_, r)| r.as_ref().ok())
            .filter(|v| v.pass)
    }

    fn option(&self, i: u64, p: &Payload) -> Option<OptionResult> {
        self.confirmed(i).map(|v| OptionResult {
            combination: self.plan.combination(i),
            spacing_m: p.0,
            max_spacing: p.1.clone(),
            verified: v.clone(),
        })
    }

    fn sort(&self, options: &mut [OptionResult]) {
        let rank_by = self.plan.request.ranking.rank_by;
        options.sort_by(|a, b| {
            rank_cmp(
                (&a.verified.objectives, a.combination.index),
                (&b.verified.objectives, b.combination.index),
                rank_by,
            )
        });
    }

    /// The first K confirmed candidates of the top-K, ranked.
    fn top(&self, top: &TopK<Payload>) -> Vec<OptionResult> {
        let mut v: Vec<OptionResult> = top
            .items
            .iter()
            .filter_map(|(_, i, p)| self.option(*i, p))
            .take(self.plan.request.ranking.top_k)
            .collect();
        self.sort(&mut v);
        v
    }

    /// The confirmed front candidates that stay non-dominated on their re-verified values,
    /// ranked, cut at the front limit (with a note).
    fn front(&self, front: &Front<Payload>, notes: &mut Vec<String>) -> Vec<OptionResult> {
        let req = &self.plan.request;
        let members: Vec<OptionResult> = front
            .items
            .iter()
            .filter_map(|(_, i, p)| self.option(*i, p))
            .collect();
        let vals: Vec<ObjectiveValues> = members.iter().map(|m| m.verified.objectives).collect();
        let keep = pareto_front(&vals, &req.ranking.pareto);
        let mut members: Vec<OptionResult> = keep.into_iter().map(|k| members[k].clone()).collect();
        self.sort(&mut members);
        if members.len() > req.limits.max_front {
            notes.push(format!(
                "Pareto front has {} options; the first {} by {} are returned",
                members.len(),
                req.limits.max_front,
                req.ranking.rank_by.name()
            ));
            members.truncate(req.limits.max_front);
        }
        members
    }
}

/// The max-spacing traces of the returned options as an exhaustive scoring gives them
/// ([`exact_trace`]), each distinct combination once (an option can be in both lists).
fn exact_traces(plan: &Plan, out: &mut Outcome) {
    if !plan.rejects_early() {
        return;
    }
    let exact = Ctx {
        gate: None,
        ..Ctx::of(plan)
    };
    let mut todo: Vec<(u64, &MaxSpacing)> = out
        .top
        .iter()
        .chain(&out.pareto)
        .filter_map(|o| o.max_spacing.as_ref().map(|m| (o.combination.index, m)))
        .collect();
    todo.sort_by_key(|(i, _)| *i);
    todo.dedup_by_key(|(i, _)| *i);
    let fixed: Vec<(u64, MaxSpacing)> = todo
        .par_iter()
        .map(|&(i, m)| (i, exact_trace(plan, &exact, &plan.combination(i), m)))
        .collect();
    for o in out.top.iter_mut().chain(out.pareto.iter_mut()) {
        if let Some((_, m)) = fixed.iter().find(|(i, _)| *i == o.combination.index) {
            o.max_spacing = Some(m.clone());
        }
    }
}

/// The trace of a max-spacing search as an exhaustive scoring gives it: every failing sample
/// scored again in full (`exact` has no gate), so that its `min_margin` is the margin over all
/// criteria, not the bound of an early rejection. Passing samples were scored in full already;
/// the verdicts do not change (the gate's verdict is exact).
fn exact_trace(
    plan: &Plan,
    exact: &Ctx<'_>,
    c: &super::Combination,
    trace: &MaxSpacing,
) -> MaxSpacing {
    let mut out = trace.clone();
    for s in out
        .samples
        .iter_mut()
        .filter(|s| !s.pass && s.error.is_none())
    {
        if let Ok(sc) = score(plan, exact, plan.spec_for(c, Some(s.spacing_m))) {
            s.min_margin = sc.min_margin;
        }
    }
    out
}

/// The largest spacing of `search` at which every requirement of `checks` holds for `base`
/// (method in the module docs), re-verified by a full evaluation.
pub fn max_spacing(
    base: &SchemeSpec,
    checks: &Checks,
    search: SpacingSearch,
    control: &Control<'_>,
) -> Result<MaxSpacing, Error> {
    let req = Request {
        base: base.clone(),
        checks: checks.clone(),
        spacing: Spacing::Max(search),
        ranking: super::Ranking {
            pareto: vec![],
            ..Default::default()
        },
        ..Request::default()
    };
    // the whole trace is the answer: every failing sample would be scored again in full
    // (`exact_trace`), so early rejection could only add work
    let plan = super::plan(&req)
        .map_err(Error::Request)?
        .with_early_rejection(false);
    let ctx = Ctx::of(&plan);
    let c = plan.combination(0);
    let (mut ms, _) = search_max(&plan, &ctx, &c, &search, control, true).map_err(|_| {
        Error::Cancelled(Cancelled {
            partial: Box::new(Outcome {
                total: 1,
                cancelled: true,
                ..Outcome::default()
            }),
        })
    })?;
    if let Some(s) = ms.spacing_m {
        let spec = plan.spec_for(&c, Some(s));
        match verify_spec(spec, &req.surfaces, &req.checks, &req.energy) {
            Ok(v) => ms.verified = Some(Box::new(v)),
            Err(ps) => return Err(Error::Request(super::RequestError::Invalid(ps))),
        }
    }
    Ok(ms)
}

#[cfg(test)]
#[path = "search_tests.rs"]
mod tests;
