//! Optimiser and batch: the widest spacing and the cheapest layout that passes, for many
//! combinations and many roads in one job (issue 8).
//!
//! * [`max_spacing`]: the largest spacing of a sampled range at which every requirement holds
//!   ([`search`] documents the method: full sweep + refinement around every pass/fail change).
//! * [`plan`] + [`run`]: a base scheme plus ranges/lists of mounting height, overhang or row
//!   position, tilt, photometry candidates, flux factor, arrangement and spacing (fixed, range,
//!   or "max" per combination) → the top-K by one objective and the Pareto front over two or
//!   more objectives ([`Objective`]), each option re-verified by a full evaluation.
//! * [`batch`]: a list of schemes (evaluate or optimise), each result or error in order.
//!
//! Speed: every layout of the sweep is scored with [`fast::evaluate_metrics`] (the evaluator's
//! formulas and summation order, no grids, bit-identical metrics) and the compliance checks of
//! [`crate::compliance`]; combinations that differ only in the flux factor share one set of
//! geometry sums ([`fast::Raw`], finished per f_Φ, same numbers); per-photometry work that does not depend on the layout (the street
//! side detected from the throw direction) is done once per candidate. A layout that fails a
//! luminance criterion (L̄, Uo, Ul) after the luminance pass is rejected without its TI, EIR and
//! illuminance sums ([`search`], "Early rejection"; same outcome, docs/OPTIMISE.md). Combinations run in
//! parallel on the current rayon pool, merged in combination order, so results are identical
//! whatever the thread count. Returned options are re-evaluated with [`crate::calc::evaluate`]
//! and re-assessed; an option that fails its re-verification is dropped and counted.
//!
//! Engine module: plain synchronous Rust (rayon), no HTTP, no JSON.

pub mod batch;
pub mod fast;
pub mod front;
pub mod plan;
pub mod search;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crate::calc::Evaluation;
use crate::compliance::{
    AreaCompliance, AssessOptions, CriteriaSet, EnergyReport, OperatingProfile, Problem, Rp8Params,
    StripClass,
};
use crate::photometry::Photometry;
use crate::scheme::{ArrangementKind, SchemeSpec};
use crate::surface::Surface;

pub use batch::{BatchItem, EvaluateItem, ItemError, ItemResult, batch, evaluate_item};
pub use front::{dominates, pareto_front};
pub use plan::{Plan, plan};
pub use search::{
    INVALID_NOTES, Kept, MaxSpacing, Partial, Payload, SpacingSample, finish, max_spacing, run,
    run_groups, verify_spec,
};

/// The compliance checks applied to every layout (owned form of [`AssessOptions`]).
#[derive(Debug, Clone, Default)]
pub struct Checks {
    /// Standard edition for strip classes (`None` = EN 13201-2:2015).
    pub standard: Option<String>,
    /// A user-posted criteria set; class names are looked up here first.
    pub criteria_set: Option<Arc<CriteriaSet>>,
    /// Per-strip class overrides (replace the classes of the scheme's strips).
    pub classes: Vec<StripClass>,
    /// Check the P-class facial-recognition criteria.
    pub facial_recognition: bool,
    /// fTI relaxation in percentage points (STANDARDS.md §6.1 footnote [L]); 0 = off.
    pub ti_relaxation_pp: f64,
    pub rp8: Rp8Params,
}

impl Checks {
    /// The borrowed options `compliance::assess` takes.
    pub fn options(&self) -> AssessOptions<'_> {
        AssessOptions {
            standard: self.standard.clone(),
            criteria_set: self.criteria_set.as_deref(),
            classes: self.classes.clone(),
            facial_recognition: self.facial_recognition,
            ti_relaxation_pp: self.ti_relaxation_pp,
            rp8: self.rp8.clone(),
        }
    }
}

/// The power model of the energy figures: one rule with POST /v1/evaluate (see
/// [`compliance::energy::PowerModel`]).
pub use crate::compliance::PowerModel;

/// Which strips count as lit areas for D_P and D_E (EN 13201-5, STANDARDS.md §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EnergyAreas {
    /// The strips with a lighting class (all strips when none has one) [default].
    #[default]
    Classed,
    /// Every strip of the profile.
    All,
}

/// Energy settings of an optimisation or evaluation (EN 13201-5, STANDARDS.md §7).
#[derive(Debug, Clone, PartialEq)]
pub struct EnergySettings {
    /// Operating profile for D_E (default: 4000 h/yr at full power, no standby) [M].
    pub profile: OperatingProfile,
    /// Poles per spacing of the reference row; `None` = from the arrangement (single 1,
    /// opposite / staggered 2, twin central 1, twin central + opposite 3) plus 1 per explicit row.
    pub poles_per_spacing: Option<f64>,
    pub power_model: PowerModel,
    pub areas: EnergyAreas,
}

impl Default for EnergySettings {
    fn default() -> Self {
        Self {
            profile: OperatingProfile::full_power(4000.0),
            poles_per_spacing: None,
            power_model: PowerModel::ProportionalToFlux,
            areas: EnergyAreas::Classed,
        }
    }
}

/// A set of values of one variable.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Values {
    /// Keep the base scheme's value.
    #[default]
    Base,
    /// Exactly these values, in this order.
    List(Vec<f64>),
    /// min, min + step, … ≤ max (+1e-9·step); max itself only when it lies on the lattice.
    Range { min: f64, max: f64, step: f64 },
}

/// A photometry candidate.
#[derive(Debug, Clone)]
pub struct Candidate {
    pub name: String,
    pub photometry: Arc<Photometry>,
    /// System power at f_Φ = 1, W; `None` = keep the row's `power_w`.
    pub power_w: Option<f64>,
}

/// What varies between combinations; every variable applies to every row of the base scheme
/// (explicit rows and arrangement templates).
#[derive(Debug, Clone, Default)]
pub struct Vary {
    /// Light-centre height H, m.
    pub height_m: Values,
    /// Overhang of the arrangements, m (needs an arrangement in the base scheme).
    pub overhang_m: Values,
    /// y of the first explicit row, m; the other explicit rows move by the same amount (needs
    /// explicit rows in the base scheme).
    pub row_y_m: Values,
    /// Tilt in application, degrees.
    pub tilt_deg: Values,
    /// Photometry candidates (empty = the base rows' photometry).
    pub photometry: Vec<Candidate>,
    /// Flux factor f_Φ (dimming / lumen package), ≥ 0.
    pub flux_factor: Values,
    /// Arrangement kinds applied to every arrangement (empty = base).
    pub arrangement: Vec<ArrangementKind>,
}

/// The largest spacing search (see [`search`] for the method).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpacingSearch {
    /// Sampled set: min + i·step ≤ max, m.
    pub min_m: f64,
    pub max_m: f64,
    pub step_m: f64,
    /// Finer resolution scanned (every value, not bisected) inside each sweep interval whose
    /// ends differ in verdict; `None` = no refinement.
    pub refine_m: Option<f64>,
}

/// Spacing of the combinations.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Spacing {
    /// The base rows' spacing.
    #[default]
    Base,
    /// A dimension of the combination grid (list or range of spacings, m).
    Values(Values),
    /// Per combination, the largest passing spacing of the search.
    Max(SpacingSearch),
}

/// What an option is ranked on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Objective {
    /// Maximise the spacing, m.
    Spacing,
    /// Minimise D_P, W/(lx·m²).
    Dp,
    /// Minimise D_E, Wh/(m²·yr).
    De,
    /// Minimise W/km.
    WPerKm,
    /// Minimise poles/km.
    PolesPerKm,
}

impl Objective {
    pub const ALL: [Objective; 5] = [
        Objective::Spacing,
        Objective::Dp,
        Objective::De,
        Objective::WPerKm,
        Objective::PolesPerKm,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Objective::Spacing => "spacing",
            Objective::Dp => "dp",
            Objective::De => "de",
            Objective::WPerKm => "w_per_km",
            Objective::PolesPerKm => "poles_per_km",
        }
    }
    /// The value as a cost (smaller is better); NaN counts as the worst cost.
    pub fn cost(self, v: &ObjectiveValues) -> f64 {
        let c = match self {
            Objective::Spacing => -v.spacing_m,
            Objective::Dp => v.dp,
            Objective::De => v.de,
            Objective::WPerKm => v.w_per_km,
            Objective::PolesPerKm => v.poles_per_km,
        };
        if c.is_nan() { f64::INFINITY } else { c }
    }
}

/// Objective values of one layout.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObjectiveValues {
    /// Spacing of the reference row, m.
    pub spacing_m: f64,
    /// D_P, W/(lx·m²) (EN 13201-5).
    pub dp: f64,
    /// D_E, Wh/(m²·yr) (EN 13201-5).
    pub de: f64,
    pub w_per_km: f64,
    pub poles_per_km: f64,
}

/// Ranking: top-K by `rank_by`, Pareto front over `pareto` (empty = no front; otherwise ≥ 2
/// distinct objectives).
#[derive(Debug, Clone, PartialEq)]
pub struct Ranking {
    pub rank_by: Objective,
    pub top_k: usize,
    pub pareto: Vec<Objective>,
}

impl Default for Ranking {
    fn default() -> Self {
        Self {
            rank_by: Objective::WPerKm,
            top_k: 10,
            pareto: vec![Objective::Spacing, Objective::WPerKm],
        }
    }
}

/// Work limits of one optimisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Maximum number of combinations (above it [`plan`] refuses with the count).
    pub max_combinations: u64,
    /// Maximum number of layouts (combinations × spacing samples of a "max" search).
    pub max_layouts: u64,
    /// Maximum number of Pareto-front options returned (the rest is cut by `rank_by`, noted).
    pub max_front: usize,
    /// Limits every layout's scheme is validated with (points, luminaires, contributions).
    pub scheme: crate::scheme::Limits,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_combinations: 1_000_000,
            max_layouts: 20_000_000,
            max_front: 200,
            scheme: crate::scheme::Limits::default(),
        }
    }
}

/// An optimisation request.
#[derive(Debug, Clone, Default)]
pub struct Request {
    pub base: SchemeSpec,
    /// Named surfaces the base scheme may refer to besides the built-in CIE tables.
    pub surfaces: Vec<(String, Surface)>,
    pub checks: Checks,
    pub vary: Vary,
    pub spacing: Spacing,
    pub ranking: Ranking,
    pub energy: EnergySettings,
    pub limits: Limits,
}

/// The values one combination takes (`None` = base value).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Combination {
    /// Position in the combination grid (mixed radix, see [`Plan::combination`]).
    pub index: u64,
    pub height_m: Option<f64>,
    pub overhang_m: Option<f64>,
    pub row_y_m: Option<f64>,
    pub tilt_deg: Option<f64>,
    /// Index into `vary.photometry` and the candidate's name.
    pub photometry: Option<(usize, String)>,
    pub flux_factor: Option<f64>,
    pub arrangement: Option<ArrangementKind>,
    /// Fixed spacing of this combination (`Spacing::Values`); `None` for base or "max".
    pub spacing_m: Option<f64>,
}

/// A fully evaluated layout: the full evaluation, every class check with margins, energy.
#[derive(Debug, Clone)]
pub struct Verified {
    /// The scheme as evaluated (base with the combination's values applied).
    pub spec: SchemeSpec,
    pub evaluation: Evaluation,
    pub compliance: Vec<AreaCompliance>,
    /// Every counting criterion of every classed strip passes.
    pub pass: bool,
    /// Smallest margin over the counting criteria (`None` when one has no value).
    pub min_margin: Option<f64>,
    pub energy: Option<EnergyReport>,
    pub objectives: ObjectiveValues,
    pub notes: Vec<String>,
}

/// One returned option.
#[derive(Debug, Clone)]
pub struct OptionResult {
    pub combination: Combination,
    /// Spacing of the option, m.
    pub spacing_m: f64,
    /// The max-spacing search of this combination (`Spacing::Max` only).
    pub max_spacing: Option<MaxSpacing>,
    /// Re-verification by a full evaluation (its objectives are the ones reported).
    pub verified: Verified,
}

/// The result of an optimisation (complete, or partial when cancelled).
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    /// Combinations in the grid.
    pub total: u64,
    /// Combinations finished.
    pub done: u64,
    /// Layouts scored (fast path) and fully re-evaluated.
    pub layouts_evaluated: u64,
    pub layouts_verified: u64,
    /// Combinations with at least one passing layout.
    pub passing: u64,
    /// Combinations whose scheme was invalid (e.g. a row outside the profile); first few in notes.
    pub invalid: u64,
    /// Options dropped because the full re-evaluation did not confirm the fast verdict.
    pub reverify_failures: u64,
    /// Top-K by `ranking.rank_by` (ties by the other objectives in `Objective::ALL` order, then
    /// combination index).
    pub top: Vec<OptionResult>,
    /// Pareto front over `ranking.pareto`, sorted by `rank_by`; no option dominates another.
    pub pareto: Vec<OptionResult>,
    pub cancelled: bool,
    pub notes: Vec<String>,
}

/// Progress counters a job can read while [`run`] works.
#[derive(Debug, Default)]
pub struct Progress {
    pub combinations_done: AtomicU64,
    pub combinations_total: AtomicU64,
    pub layouts_evaluated: AtomicU64,
}

/// Cancellation flag and optional progress of an optimisation or batch.
#[derive(Debug, Clone, Copy)]
pub struct Control<'a> {
    /// Checked before every layout; a set flag stops the run within milliseconds.
    pub cancel: &'a AtomicBool,
    pub progress: Option<&'a Progress>,
}

static NEVER: AtomicBool = AtomicBool::new(false);

impl Default for Control<'_> {
    fn default() -> Self {
        Self {
            cancel: &NEVER,
            progress: None,
        }
    }
}

impl Control<'_> {
    pub fn none() -> Self {
        Self::default()
    }
    #[inline]
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
    pub(crate) fn add_layouts(&self, n: u64) {
        if let Some(p) = self.progress {
            p.layouts_evaluated.fetch_add(n, Ordering::Relaxed);
        }
    }
    pub(crate) fn add_done(&self, n: u64) {
        if let Some(p) = self.progress {
            p.combinations_done.fetch_add(n, Ordering::Relaxed);
        }
    }
    pub(crate) fn set_total(&self, n: u64) {
        if let Some(p) = self.progress {
            p.combinations_total.store(n, Ordering::Relaxed);
        }
    }
}

/// Why a request cannot run.
#[derive(Debug, Clone, PartialEq)]
pub enum RequestError {
    /// Field problems, each with a JSON-style path (`vary.height_m[2]`, `base.profile[0].width`).
    Invalid(Vec<Problem>),
    /// More combinations (or layouts) than the limit allows.
    TooManyCombinations {
        combinations: u64,
        layouts: u64,
        max_combinations: u64,
        max_layouts: u64,
    },
}

impl std::fmt::Display for RequestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RequestError::Invalid(ps) => {
                write!(f, "invalid optimisation request:")?;
                for p in ps {
                    write!(f, " {p};")?;
                }
                Ok(())
            }
            RequestError::TooManyCombinations {
                combinations,
                layouts,
                max_combinations,
                max_layouts,
            } => write!(
                f,
                "{combinations} combinations ({layouts} layouts) exceed the limit of \
                 {max_combinations} combinations / {max_layouts} layouts per job"
            ),
        }
    }
}
impl std::error::Error for RequestError {}

/// The optimisation was cancelled; `partial` holds what was finished (its front and top-K
/// re-verified like a complete run's).
#[derive(Debug, Clone)]
pub struct Cancelled {
    pub partial: Box<Outcome>,
}

impl std::fmt::Display for Cancelled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "optimisation cancelled after {} of {} combinations",
            self.partial.done, self.partial.total
        )
    }
}
impl std::error::Error for Cancelled {}

/// Any failure of [`optimise`].
#[derive(Debug, Clone)]
pub enum Error {
    Request(RequestError),
    Cancelled(Cancelled),
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Request(e) => e.fmt(f),
            Error::Cancelled(c) => c.fmt(f),
        }
    }
}
impl std::error::Error for Error {}

/// [`plan`] then [`run`].
pub fn optimise(request: &Request, control: &Control<'_>) -> Result<Outcome, Error> {
    let p = plan(request).map_err(Error::Request)?;
    run(&p, control).map_err(Error::Cancelled)
}
