//! Optimisation and batch jobs (POST /v1/jobs/optimise, POST /v1/jobs/batch): requests, their
//! conversion into `optimise::Request`, and the result documents. Field names are the JSON
//! names; every problem carries the JSON path of the field.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::dto::compliance::{PowerModelDto, power_rule};
use crate::api::dto::result::{ComplianceDto, EvaluationResult};
use crate::api::dto::scheme::{
    ArrangementKindDto, PhotometryRefDto, Resolver, SchemeRequest, json_path_of_engine,
    photometry_of, to_spec,
};
use crate::api::error::{FieldError, Problem};
use crate::compliance::OperatingProfile;
use crate::optimise::{
    self, Candidate, Checks, EnergyAreas, EnergySettings, Objective, ObjectiveValues, Ranking,
    Request, Spacing, SpacingSearch, Values, Vary,
};
use crate::scheme::{SchemeSpec, SurfaceRef};

/// Largest `top_k` accepted (each option carries its full compliance checks).
pub const MAX_TOP_K: usize = 100;
/// Largest Pareto front returned (the rest is cut by `rank_by`, with a note).
pub const MAX_FRONT: usize = 200;

/// A list of values, or a range `min, min + step, … ≤ max`.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum ValuesDto {
    /// Exactly these values, in this order.
    List(Vec<f64>),
    Range(RangeDto),
}

/// `min, min + step, … ≤ max` (max itself only when it lies on the step lattice).
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RangeDto {
    pub min: f64,
    pub max: f64,
    pub step: f64,
}

impl ValuesDto {
    fn engine(v: &Option<ValuesDto>) -> Values {
        match v {
            None => Values::Base,
            Some(ValuesDto::List(l)) => Values::List(l.clone()),
            Some(ValuesDto::Range(r)) => Values::Range {
                min: r.min,
                max: r.max,
                step: r.step,
            },
        }
    }
}

/// A photometry candidate: one of the luminaires the optimiser may pick.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CandidateDto {
    /// Label reported with the options (default `candidate <i>`).
    #[serde(default)]
    pub name: Option<String>,
    pub photometry: PhotometryRefDto,
    /// System power at flux factor 1, W (default: keep the base rows' `power_w`).
    #[serde(default)]
    pub power_w: Option<f64>,
}

/// What varies between combinations; each variable applies to every row and arrangement of
/// the base scheme. Absent = the base value.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct VaryDto {
    /// Light-centre height, m (> 1.5).
    #[serde(default)]
    pub height: Option<ValuesDto>,
    /// Overhang of the arrangements, m (needs an arrangement in the base scheme).
    #[serde(default)]
    pub overhang: Option<ValuesDto>,
    /// y of the first explicit row, m; the other explicit rows move with it.
    #[serde(default)]
    pub row_y: Option<ValuesDto>,
    /// Tilt in application, degrees.
    #[serde(default)]
    pub tilt: Option<ValuesDto>,
    /// Flux factor (dimming / lumen package), ≥ 0.
    #[serde(default)]
    pub flux_factor: Option<ValuesDto>,
    /// Photometry candidates (absent = the base rows' photometry).
    #[serde(default)]
    pub photometry: Vec<CandidateDto>,
    /// Arrangement kinds applied to every arrangement of the base scheme.
    #[serde(default)]
    pub arrangement: Vec<ArrangementKindDto>,
}

/// Largest-spacing search: every value `min + i·step ≤ max` is scored (a sweep, not a
/// bisection, because compliance is not monotone in the spacing), then every value at the
/// `refine` resolution inside each interval where the verdict changes.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"min": 20.0, "max": 60.0, "step": 2.0, "refine": 0.5}))]
pub struct MaxSpacingDto {
    /// m, > 0.
    pub min: f64,
    /// m.
    pub max: f64,
    /// m, > 0.
    pub step: f64,
    /// m, 0 < refine < step (default: no refinement).
    #[serde(default)]
    pub refine: Option<f64>,
}

/// Spacing of the combinations: give at most one of `fixed`, `values` or `max`
/// (none = the base rows' spacing).
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SpacingDto {
    /// One spacing for every combination, m.
    #[serde(default)]
    pub fixed: Option<f64>,
    /// A dimension of the combination grid: list or range of spacings, m.
    #[serde(default)]
    pub values: Option<ValuesDto>,
    /// Per combination, the largest passing spacing of this search.
    #[serde(default)]
    pub max: Option<MaxSpacingDto>,
}

/// What options are ranked on.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, ToSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveDto {
    /// Maximise the spacing of the reference row, m.
    Spacing,
    /// Minimise the power density indicator D_P, W/(lx·m²) (EN 13201-5).
    Dp,
    /// Minimise the annual energy consumption indicator D_E, Wh/(m²·yr) (EN 13201-5).
    De,
    /// Minimise the installed power per km of road, W/km.
    WPerKm,
    /// Minimise the poles per km of road.
    PolesPerKm,
}

impl From<ObjectiveDto> for Objective {
    fn from(o: ObjectiveDto) -> Self {
        match o {
            ObjectiveDto::Spacing => Objective::Spacing,
            ObjectiveDto::Dp => Objective::Dp,
            ObjectiveDto::De => Objective::De,
            ObjectiveDto::WPerKm => Objective::WPerKm,
            ObjectiveDto::PolesPerKm => Objective::PolesPerKm,
        }
    }
}

/// Which strips count as lit areas for D_P and D_E.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum EnergyAreasDto {
    /// The strips with a lighting class (default).
    Classed,
    All,
}

/// Energy settings (EN 13201-5).
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EnergyDto {
    /// Operating hours per year at full power (default 4000 h).
    #[serde(default)]
    pub hours_per_year: Option<f64>,
    /// Poles per spacing of the reference row (default: from the arrangement).
    #[serde(default)]
    pub poles_per_spacing: Option<f64>,
    #[serde(default)]
    pub power_model: Option<PowerModelDto>,
    #[serde(default)]
    pub areas: Option<EnergyAreasDto>,
}

/// An optimisation: a base scheme, what varies, how options are ranked.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "base": {"profile": [{"id": "road", "kind": "carriageway", "width": 7.0, "lanes": 2, "surface": "R3", "class": "M3"}],
             "arrangements": [{"kind": "single_left", "photometry": {"id": "e3b0c442…"}, "spacing": 30.0,
                               "height": 10.0, "overhang": 1.0, "maintenance_factor": 0.8, "power_w": 60.0}]},
    "vary": {"height": [8.0, 10.0], "flux_factor": {"min": 0.6, "max": 1.0, "step": 0.2},
             "arrangement": ["single_left", "staggered"]},
    "spacing": {"max": {"min": 20.0, "max": 50.0, "step": 2.0, "refine": 0.5}},
    "rank_by": "w_per_km", "top_k": 5, "pareto": ["spacing", "w_per_km"]
}))]
pub struct OptimiseRequest {
    /// The base scheme (same shape as POST /v1/evaluate). Its classes are the requirements.
    pub base: SchemeRequest,
    #[serde(default)]
    pub vary: VaryDto,
    #[serde(default)]
    pub spacing: SpacingDto,
    /// Objective of the top-K list (default `w_per_km`).
    #[serde(default)]
    pub rank_by: Option<ObjectiveDto>,
    /// Options returned by `rank_by`, 1 … 100 (default 10).
    #[serde(default)]
    pub top_k: Option<usize>,
    /// Objectives of the Pareto front, ≥ 2 distinct ones, or `[]` for no front
    /// (default `["spacing", "w_per_km"]`). At most 200 front options are returned.
    #[serde(default)]
    pub pareto: Option<Vec<ObjectiveDto>>,
    #[serde(default)]
    pub energy: EnergyDto,
}

/// Maps a path of the optimiser's validation onto the request's JSON names.
fn json_path_of_optimiser(path: &str, spacing: &SpacingDto) -> String {
    if let Some(rest) = path.strip_prefix("base.") {
        return format!("base.{}", json_path_of_engine(rest));
    }
    if path.starts_with("checks.") {
        return "base.profile".into();
    }
    let p = path
        .replace("vary.height_m", "vary.height")
        .replace("vary.overhang_m", "vary.overhang")
        .replace("vary.row_y_m", "vary.row_y")
        .replace("vary.tilt_deg", "vary.tilt")
        .replace("ranking.top_k", "top_k")
        .replace("ranking.pareto", "pareto");
    if p == "spacing" || (p.starts_with("spacing") && !p.starts_with("spacing.max")) {
        let key = if spacing.fixed.is_some() {
            "spacing.fixed"
        } else {
            "spacing.values"
        };
        return format!("{key}{}", &p["spacing".len()..]);
    }
    p
}

/// Why an optimisation request cannot run.
pub enum OptimiseRefusal {
    Invalid(Vec<FieldError>),
    /// Over the combination cap: (path, message).
    TooMany(FieldError),
}

/// Converts and plans an optimisation request (validation, combination count, cap).
/// `prefix` is prepended to every path (`items[3].optimise.` in a batch).
pub fn plan_request(
    req: &OptimiseRequest,
    res: &dyn Resolver,
    limits: &crate::config::Limits,
    prefix: &str,
) -> Result<optimise::Plan, OptimiseRefusal> {
    let mut errors = Vec::new();
    let base = base_spec(req, res, &mut errors);
    let photometry = candidates_of(req, res, &mut errors);
    let spacing = spacing_of(&req.spacing, &mut errors);
    let top_k = top_k_of(req, &mut errors);
    check_energy(&req.energy, &mut errors);
    let pre = |mut e: FieldError| {
        e.path = format!("{prefix}{}", e.path);
        e
    };
    if !errors.is_empty() {
        return Err(OptimiseRefusal::Invalid(
            errors.into_iter().map(pre).collect(),
        ));
    }
    let request = Request {
        base,
        surfaces: Vec::new(),
        checks: Checks {
            standard: req.base.standard.clone(),
            ..Checks::default()
        },
        vary: vary_of(req, photometry),
        spacing,
        ranking: ranking_of(req, top_k),
        energy: energy_settings_of(&req.energy),
        limits: optimise::Limits {
            max_combinations: limits.max_optimise_combinations,
            max_front: MAX_FRONT,
            scheme: limits.scheme_limits(),
            ..optimise::Limits::default()
        },
    };
    optimise::plan(&request).map_err(|e| refusal_of(e, &req.spacing, pre))
}

/// The base scheme's spec (errors under `base.`), its named surfaces resolved: the built-in
/// tables, else uploaded ones by id.
fn base_spec(
    req: &OptimiseRequest,
    res: &dyn Resolver,
    errors: &mut Vec<FieldError>,
) -> SchemeSpec {
    let (mut base, base_errors) = to_spec(&req.base, res);
    errors.extend(base_errors.into_iter().map(|mut e| {
        e.path = format!("base.{}", e.path);
        e
    }));
    for s in &mut base.profile {
        if let SurfaceRef::Named(n) = &s.surface
            && let Some(sf) = res.surface(n)
        {
            s.surface = SurfaceRef::Resolved {
                name: n.clone(),
                surface: sf,
            };
        }
    }
    base
}

/// The photometry candidates (`vary.photometry[i]`), each resolved; a candidate without a
/// name is called "candidate i".
fn candidates_of(
    req: &OptimiseRequest,
    res: &dyn Resolver,
    errors: &mut Vec<FieldError>,
) -> Vec<Candidate> {
    let mut photometry = Vec::with_capacity(req.vary.photometry.len());
    for (i, c) in req.vary.photometry.iter().enumerate() {
        let p = format!("vary.photometry[{i}]");
        if let Some(ph) = photometry_of(&c.photometry, &format!("{p}.photometry"), res, errors) {
            photometry.push(Candidate {
                name: c.name.clone().unwrap_or_else(|| format!("candidate {i}")),
                photometry: ph,
                power_w: c.power_w,
            });
        }
    }
    photometry
}

/// The spacing to try: one fixed value, a list, a largest-passing search, or the base's.
fn spacing_of(sp: &SpacingDto, errors: &mut Vec<FieldError>) -> Spacing {
    let given = [sp.fixed.is_some(), sp.values.is_some(), sp.max.is_some()]
        .iter()
        .filter(|b| **b)
        .count();
    if given > 1 {
        errors.push(FieldError::new(
            "spacing",
            "give at most one of \"fixed\", \"values\" or \"max\"",
        ));
    }
    if let Some(f) = sp.fixed {
        Spacing::Values(Values::List(vec![f]))
    } else if let Some(v) = &sp.values {
        Spacing::Values(ValuesDto::engine(&Some(v.clone())))
    } else if let Some(m) = &sp.max {
        Spacing::Max(SpacingSearch {
            min_m: m.min,
            max_m: m.max,
            step_m: m.step,
            refine_m: m.refine,
        })
    } else {
        Spacing::Base
    }
}

/// `top_k`, default 10, checked against 1 … [`MAX_TOP_K`].
fn top_k_of(req: &OptimiseRequest, errors: &mut Vec<FieldError>) -> usize {
    let top_k = req.top_k.unwrap_or(10);
    if !(1..=MAX_TOP_K).contains(&top_k) {
        errors.push(FieldError::new(
            "top_k",
            format!("must be 1 … {MAX_TOP_K}, got {top_k}"),
        ));
    }
    top_k
}

/// The energy settings' ranges: hours per year 0 … 8760, poles per spacing ≥ 0.
fn check_energy(e: &EnergyDto, errors: &mut Vec<FieldError>) {
    if let Some(h) = e.hours_per_year
        && !(h.is_finite() && (0.0..=8760.0).contains(&h))
    {
        errors.push(FieldError::new(
            "energy.hours_per_year",
            format!("must be 0 … 8760 h, got {h}"),
        ));
    }
    if let Some(p) = e.poles_per_spacing
        && !(p.is_finite() && p >= 0.0)
    {
        errors.push(FieldError::new(
            "energy.poles_per_spacing",
            format!("must be ≥ 0, got {p}"),
        ));
    }
}

/// The variables of the search, with the resolved photometry candidates.
fn vary_of(req: &OptimiseRequest, photometry: Vec<Candidate>) -> Vary {
    let v = &req.vary;
    Vary {
        height_m: ValuesDto::engine(&v.height),
        overhang_m: ValuesDto::engine(&v.overhang),
        row_y_m: ValuesDto::engine(&v.row_y),
        tilt_deg: ValuesDto::engine(&v.tilt),
        photometry,
        flux_factor: ValuesDto::engine(&v.flux_factor),
        arrangement: v.arrangement.iter().map(|k| (*k).into()).collect(),
    }
}

/// Ranking: by W/km unless named, `top_k` options, the Pareto front over spacing and W/km
/// unless named.
fn ranking_of(req: &OptimiseRequest, top_k: usize) -> Ranking {
    Ranking {
        rank_by: req.rank_by.unwrap_or(ObjectiveDto::WPerKm).into(),
        top_k: top_k.clamp(1, MAX_TOP_K),
        pareto: req
            .pareto
            .clone()
            .unwrap_or_else(|| vec![ObjectiveDto::Spacing, ObjectiveDto::WPerKm])
            .into_iter()
            .map(Objective::from)
            .collect(),
    }
}

/// EN 13201-5 settings (STANDARDS.md §7): 4 000 h at full power unless given, the classed
/// areas unless all are asked for.
fn energy_settings_of(e: &EnergyDto) -> EnergySettings {
    EnergySettings {
        profile: OperatingProfile::full_power(e.hours_per_year.unwrap_or(4000.0)),
        poles_per_spacing: e.poles_per_spacing,
        power_model: PowerModelDto::engine(e.power_model),
        areas: match e.areas {
            Some(EnergyAreasDto::All) => EnergyAreas::All,
            _ => EnergyAreas::Classed,
        },
    }
}

/// The engine's refusal of a plan as the API's: field errors at their JSON paths, or too
/// many combinations / layouts for one job.
fn refusal_of(
    e: optimise::RequestError,
    sp: &SpacingDto,
    pre: impl Fn(FieldError) -> FieldError,
) -> OptimiseRefusal {
    match e {
        optimise::RequestError::Invalid(ps) => OptimiseRefusal::Invalid(
            ps.into_iter()
                .map(|p| {
                    pre(FieldError::new(
                        json_path_of_optimiser(&p.path, sp),
                        p.message,
                    ))
                })
                .collect(),
        ),
        optimise::RequestError::TooManyCombinations {
            combinations,
            layouts,
            max_combinations,
            max_layouts,
        } => {
            let e = if combinations > max_combinations {
                FieldError::new(
                    "vary",
                    format!(
                        "the variables give {combinations} combinations; at most \
                         {max_combinations} are allowed per job (ROADLUX_MAX_OPTIMISE_COMBINATIONS): \
                         use fewer values or coarser steps"
                    ),
                )
            } else {
                FieldError::new(
                    "spacing.max",
                    format!(
                        "{combinations} combinations × the spacing samples give {layouts} layouts; \
                         at most {max_layouts} are allowed per job: use a coarser step"
                    ),
                )
            };
            OptimiseRefusal::TooMany(pre(e))
        }
    }
}

// ---------------------------------------------------------------- results

/// Objective values of an option (from its full re-evaluation). `null` = undefined (e.g. no
/// lit area with Ē > 0).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ObjectivesDto {
    /// Spacing of the reference row, m.
    pub spacing: f64,
    /// D_P, W/(lx·m²).
    pub dp: Option<f64>,
    /// D_E, Wh/(m²·yr).
    pub de: Option<f64>,
    /// W/km.
    pub w_per_km: Option<f64>,
    /// Poles per km.
    pub poles_per_km: Option<f64>,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl From<&ObjectiveValues> for ObjectivesDto {
    fn from(v: &ObjectiveValues) -> Self {
        ObjectivesDto {
            spacing: v.spacing_m,
            dp: finite(v.dp),
            de: finite(v.de),
            w_per_km: finite(v.w_per_km),
            poles_per_km: finite(v.poles_per_km),
        }
    }
}

/// The values one combination takes (absent = the base value).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct CombinationDto {
    /// Position in the combination grid.
    pub index: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub overhang: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub row_y: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tilt: Option<f64>,
    /// Name of the photometry candidate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub photometry: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flux_factor: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arrangement: Option<String>,
    /// Fixed spacing of this combination (`spacing.fixed` / `spacing.values`), m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spacing: Option<f64>,
}

/// One scored spacing of a largest-spacing search.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SpacingSampleDto {
    pub spacing: f64,
    pub pass: bool,
    /// Smallest margin over the counting criteria.
    pub min_margin: Option<f64>,
    /// Scored by the refinement, not the sweep.
    pub refined: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The largest-spacing search of one combination.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct MaxSpacingResultDto {
    /// Largest passing spacing, m.
    pub spacing: Option<f64>,
    /// Every scored value, ascending.
    pub samples: Vec<SpacingSampleDto>,
}

/// Compliance of one classed strip.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct OptionAreaDto {
    pub id: String,
    pub compliance: ComplianceDto,
}

/// One returned option, re-verified by a full evaluation (the figures are the full
/// evaluation's, not the fast scorer's).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct OptionDto {
    pub combination: CombinationDto,
    /// Spacing of the option, m.
    pub spacing: f64,
    pub objectives: ObjectivesDto,
    /// Every counting criterion of every classed strip passes (always true for a returned
    /// option: one that fails its re-verification is dropped and counted).
    pub pass: bool,
    /// Smallest margin over the counting criteria.
    pub min_margin: Option<f64>,
    /// Full compliance checks with margins, per classed strip.
    pub areas: Vec<OptionAreaDto>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_spacing: Option<MaxSpacingResultDto>,
    pub notes: Vec<String>,
}

/// Result of an optimisation job (complete, or `partial` when cancelled).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct OptimiseResultDto {
    /// Always `optimise`.
    pub kind: String,
    /// Combinations in the grid / finished.
    pub total: u64,
    pub done: u64,
    /// True when the job was cancelled: the lists hold what was finished.
    pub partial: bool,
    /// Layouts scored by the fast path (bit-identical to the full evaluation) and layouts
    /// re-evaluated in full.
    pub layouts_evaluated: u64,
    pub layouts_verified: u64,
    /// Combinations with a passing layout; combinations that were not a valid scheme.
    pub passing: u64,
    pub invalid: u64,
    /// Options dropped because the full evaluation did not confirm the pass.
    pub reverify_failures: u64,
    pub rank_by: ObjectiveDto,
    /// Top-K by `rank_by`, best first.
    pub top: Vec<OptionDto>,
    /// Pareto front, sorted by `rank_by`; no option dominates another.
    pub pareto: Vec<OptionDto>,
    pub notes: Vec<String>,
}

fn arrangement_name(k: crate::scheme::ArrangementKind) -> &'static str {
    use crate::scheme::ArrangementKind as K;
    match k {
        K::SingleLeft => "single_left",
        K::SingleRight => "single_right",
        K::Opposite => "opposite",
        K::Staggered => "staggered",
        K::TwinCentral => "twin_central",
        K::TwinCentralOpposite => "twin_central_opposite",
    }
}

fn option_dto(o: &optimise::OptionResult) -> OptionDto {
    let c = &o.combination;
    let v = &o.verified;
    OptionDto {
        combination: CombinationDto {
            index: c.index,
            height: c.height_m,
            overhang: c.overhang_m,
            row_y: c.row_y_m,
            tilt: c.tilt_deg,
            photometry: c.photometry.as_ref().map(|(_, n)| n.clone()),
            flux_factor: c.flux_factor,
            arrangement: c.arrangement.map(|k| arrangement_name(k).to_string()),
            spacing: c.spacing_m,
        },
        spacing: o.spacing_m,
        objectives: (&v.objectives).into(),
        pass: v.pass,
        min_margin: v.min_margin,
        areas: v
            .compliance
            .iter()
            .map(|a| OptionAreaDto {
                id: a.strip_id.clone(),
                compliance: crate::api::service::compliance_dto(a),
            })
            .collect(),
        max_spacing: o.max_spacing.as_ref().map(|m| MaxSpacingResultDto {
            spacing: m.spacing_m,
            samples: m
                .samples
                .iter()
                .map(|s| SpacingSampleDto {
                    spacing: s.spacing_m,
                    pass: s.pass,
                    min_margin: s.min_margin,
                    refined: s.refined,
                    error: s.error.clone(),
                })
                .collect(),
        }),
        notes: v.notes.clone(),
    }
}

/// The result document of an optimisation of `request`; its notes state the power rule.
pub fn outcome_dto(o: &optimise::Outcome, request: &optimise::Request) -> OptimiseResultDto {
    let rank_by = request.ranking.rank_by;
    let mut notes = vec![power_rule(request.energy.power_model)];
    notes.extend(o.notes.iter().cloned());
    OptimiseResultDto {
        kind: "optimise".into(),
        total: o.total,
        done: o.done,
        partial: o.cancelled,
        layouts_evaluated: o.layouts_evaluated,
        layouts_verified: o.layouts_verified,
        passing: o.passing,
        invalid: o.invalid,
        reverify_failures: o.reverify_failures,
        rank_by: match rank_by {
            Objective::Spacing => ObjectiveDto::Spacing,
            Objective::Dp => ObjectiveDto::Dp,
            Objective::De => ObjectiveDto::De,
            Objective::WPerKm => ObjectiveDto::WPerKm,
            Objective::PolesPerKm => ObjectiveDto::PolesPerKm,
        },
        top: o.top.iter().map(option_dto).collect(),
        pareto: o.pareto.iter().map(option_dto).collect(),
        notes,
    }
}

// ---------------------------------------------------------------- batch

/// Kind of a batch item.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, ToSchema, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum ItemKindDto {
    /// Evaluate `scheme` (as POST /v1/evaluate; `include_grids` defaults to false here).
    #[default]
    Evaluate,
    /// Run the optimisation `optimise`.
    Optimise,
}

/// One batch item: `{"kind": "evaluate", "scheme": {...}}` or
/// `{"kind": "optimise", "optimise": {...}}`.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BatchItemDto {
    /// Free label, echoed in the item's result.
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub kind: ItemKindDto,
    #[serde(default)]
    pub scheme: Option<SchemeRequest>,
    #[serde(default)]
    pub optimise: Option<Box<OptimiseRequest>>,
}

/// Many schemes in one job (e.g. every street of a district). Each item is validated and run
/// on its own: a malformed item gets its own problem, the others still run. At most
/// `ROADLUX_MAX_BATCH_ITEMS` (1 000) items; the optimisation items together at most
/// `ROADLUX_MAX_OPTIMISE_COMBINATIONS` combinations.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BatchRequest {
    /// The items, evaluated in parallel; results come back in this order.
    #[schema(value_type = Vec<BatchItemDto>)]
    pub items: Vec<serde_json::Value>,
}

/// Result of one batch item: its result or its problem.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct BatchItemResultDto {
    /// Position in the request's `items`.
    pub index: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    pub kind: ItemKindDto,
    /// `ok`, `invalid` (see `problem`), `cancelled` or `failed`.
    pub status: String,
    /// An evaluation result (kind `evaluate`) or an optimisation result (kind `optimise`).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<ItemResultSchema>)]
    pub result: Option<serde_json::Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub problem: Option<Problem>,
}

/// Result of a batch job. GET /v1/jobs/{id}?offset=&limit= pages `items` (default: the first
/// 100; `page` says which were returned).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct BatchResultDto {
    /// Always `batch`.
    pub kind: String,
    /// Items in the request / items with a result.
    pub total: usize,
    pub ok: usize,
    /// True when the job was cancelled (items not run say `cancelled`).
    pub partial: bool,
    pub items: Vec<BatchItemResultDto>,
}

/// Documentation only: what a batch item's `result` holds.
#[derive(Serialize, ToSchema)]
#[serde(untagged)]
#[allow(dead_code, clippy::large_enum_variant)] // never built: it only names the schema
pub enum ItemResultSchema {
    Evaluation(EvaluationResult),
    Optimisation(OptimiseResultDto),
}

/// Documentation only: what a job's `result` holds, by the kind of job.
#[derive(Serialize, ToSchema)]
#[serde(untagged)]
#[allow(dead_code, clippy::large_enum_variant)] // never built: it only names the schema
pub enum JobResultSchema {
    /// POST /v1/jobs
    Evaluation(EvaluationResult),
    /// POST /v1/jobs/optimise
    Optimisation(OptimiseResultDto),
    /// POST /v1/jobs/batch
    Batch(BatchResultDto),
}
