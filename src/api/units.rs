//! Jobs as work units (the shared PostgreSQL mode, ARCHITECTURE.md "Workers and work units"):
//! how a validated job is split, how one unit runs, how the units' results are written to the
//! store and merged into the job's result — the same bytes as the single-process run.
//!
//! - an evaluation is one unit (its result is the job's result), and so is a fit (the unit
//!   also stores the fitted table in the shared store, like an upload);
//! - a batch is one unit per item (the items' JSON, put together in order);
//! - an optimisation is one unit per range of geometry groups, about `unit_combinations`
//!   combinations each ([`crate::optimise::run_groups`]); the merge unit merges the partials
//!   and re-verifies ([`crate::optimise::finish`]). Partials are stored with every float as
//!   its IEEE-754 bits, so nothing is lost through the store.

use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;

use crate::api::dto::optimise::outcome_dto;
use crate::api::error::{ApiError, Problem};
use crate::api::optimise_service::{
    PreparedBatch, prepare_batch, prepare_optimise, run_batch_item,
};
use crate::api::routes::jobs::{JobRequest, to_json};
use crate::api::service::{self, EvalFailure, Prepared};
use crate::api::{AppState, JobResult};
use crate::jobs::Ctl;
use crate::optimise::{self, MaxSpacing, ObjectiveValues, Partial, Plan, SpacingSample};
use crate::persist::UnitRange;

/// A validated job, ready to run unit by unit.
pub enum JobWork {
    Evaluate(Box<Prepared>),
    Optimise(Box<Plan>),
    Batch(Box<PreparedBatch>),
    Fit(Box<crate::api::routes::fit::FitPlan>),
}

/// Validates a job request into its work (blocking: on the pool).
pub fn prepare(
    s: &AppState,
    req: JobRequest,
    res: &(dyn crate::api::dto::scheme::Resolver + Sync),
) -> Result<JobWork, ApiError> {
    Ok(match req {
        JobRequest::Evaluate(r) => JobWork::Evaluate(Box::new(
            service::prepare(&r, res, &s.limits)
                .map_err(|es| ApiError::invalid("The scheme is not valid", es))?,
        )),
        JobRequest::Optimise(r) => {
            JobWork::Optimise(Box::new(prepare_optimise(&r, res, &s.limits)?))
        }
        JobRequest::Batch(r) => JobWork::Batch(Box::new(prepare_batch(&r, res, &s.limits)?)),
        JobRequest::Fit(r) => JobWork::Fit(Box::new(crate::api::routes::fit::prepare_fit(
            &r, res, &s.limits,
        )?)),
    })
}

/// The work units of a job; an optimisation's hold `unit_combinations` combinations or the
/// one geometry group (all flux factors) that is more.
pub fn split(work: &JobWork, unit_combinations: u64) -> Vec<UnitRange> {
    let one = |lo: u64, hi: u64| UnitRange {
        lo: lo as i64,
        hi: hi as i64,
    };
    match work {
        JobWork::Evaluate(_) | JobWork::Fit(_) => vec![one(0, 1)],
        JobWork::Batch(b) => (0..b.len() as u64).map(|i| one(i, i + 1)).collect(),
        JobWork::Optimise(p) => {
            let groups = p.groups();
            let per = (unit_combinations / p.combinations_in(0, 1).max(1)).max(1);
            (0..groups.div_ceil(per))
                .map(|u| one(u * per, ((u + 1) * per).min(groups)))
                .collect()
        }
    }
}

/// Why a unit ended without a result.
pub enum UnitError {
    /// Stopped by the cancel flag (the job was cancelled or the lease lost).
    Cancelled,
    /// The job fails with this problem.
    Failed(Box<Problem>),
}

/// Runs one unit; its result as stored bytes. `st` is the worker's state (a fit stores its
/// table through it).
pub fn run_unit(
    st: &AppState,
    work: &JobWork,
    r: UnitRange,
    ctl: &Ctl,
) -> Result<Vec<u8>, UnitError> {
    match work {
        JobWork::Fit(plan) => match crate::api::routes::fit::run_fit(st, plan, ctl) {
            _ if ctl.is_cancelled() => Err(UnitError::Cancelled),
            Ok(v) => Ok(v.as_bytes().to_vec()),
            Err(p) => Err(UnitError::Failed(Box::new(p))),
        },
        JobWork::Evaluate(p) => match service::run(p, ctl) {
            Ok(v) => to_json(&v)
                .map(|s| s.as_bytes().to_vec())
                .map_err(|p| UnitError::Failed(Box::new(p))),
            Err(EvalFailure::Cancelled) => Err(UnitError::Cancelled),
            Err(EvalFailure::Invalid(e)) => Err(UnitError::Failed(
                ApiError::invalid("The scheme is not valid", e).problem,
            )),
        },
        JobWork::Batch(b) => {
            let item = run_batch_item(b, r.lo.max(0) as usize, ctl);
            if ctl.is_cancelled() {
                return Err(UnitError::Cancelled);
            }
            serde_json::to_vec(&item).map_err(|e| {
                UnitError::Failed(ApiError::internal(format!("could not serialise: {e}")).problem)
            })
        }
        JobWork::Optimise(plan) => {
            let control = optimise::Control {
                cancel: ctl.cancel_flag(),
                progress: None,
            };
            let part = optimise::run_groups(plan, &control, r.lo as u64, r.hi as u64);
            if part.cancelled {
                return Err(UnitError::Cancelled);
            }
            serde_json::to_vec(&PartialBits::from(&part)).map_err(|e| {
                UnitError::Failed(ApiError::internal(format!("could not serialise: {e}")).problem)
            })
        }
    }
}

fn corrupt(what: &str) -> Box<Problem> {
    ApiError::internal(format!("a stored unit result could not be read: {what}")).problem
}

/// The job's result from its units' results (in unit order); the optimisation's options are
/// re-verified here.
#[allow(clippy::result_large_err)]
pub fn merge(work: &JobWork, results: &[Vec<u8>]) -> Result<JobResult, Box<Problem>> {
    match work {
        JobWork::Evaluate(_) | JobWork::Fit(_) => {
            let r = results.first().ok_or_else(|| corrupt("no result"))?;
            std::str::from_utf8(r)
                .map(JobResult::from)
                .map_err(|_| corrupt("not UTF-8"))
        }
        JobWork::Batch(_) => merge_batch(results),
        JobWork::Optimise(plan) => {
            let mut parts = Vec::with_capacity(results.len());
            for r in results {
                let b: PartialBits =
                    serde_json::from_slice(r).map_err(|e| corrupt(&e.to_string()))?;
                parts.push(b.into_partial());
            }
            let o = match optimise::finish(plan, parts) {
                Ok(o) => o,
                Err(c) => *c.partial,
            };
            to_json(&outcome_dto(&o, &plan.request)).map_err(Box::new)
        }
    }
}

/// A batch result written as [`crate::api::dto::optimise::BatchResultDto`] is (same field
/// order), each item's JSON text as its unit wrote it.
#[derive(Serialize)]
struct MergedBatch<'a> {
    kind: &'static str,
    total: usize,
    ok: usize,
    partial: bool,
    items: Vec<&'a RawValue>,
}

#[derive(Deserialize)]
struct ItemStatus {
    status: String,
}

#[allow(clippy::result_large_err)]
fn merge_batch(results: &[Vec<u8>]) -> Result<JobResult, Box<Problem>> {
    let mut items = Vec::with_capacity(results.len());
    let mut ok = 0;
    for r in results {
        let raw: &RawValue = serde_json::from_slice(r).map_err(|e| corrupt(&e.to_string()))?;
        let st: ItemStatus =
            serde_json::from_str(raw.get()).map_err(|e| corrupt(&e.to_string()))?;
        ok += usize::from(st.status == "ok");
        items.push(raw);
    }
    let m = MergedBatch {
        kind: "batch",
        total: items.len(),
        ok,
        partial: false,
        items,
    };
    serde_json::to_string(&m)
        .map(JobResult::from)
        .map_err(|e| corrupt(&e.to_string()))
}

/// A float as its bits.
type Bits = u64;

fn b(x: f64) -> Bits {
    x.to_bits()
}

fn f(x: Bits) -> f64 {
    f64::from_bits(x)
}

#[derive(Serialize, Deserialize)]
struct SampleBits {
    s: Bits,
    pass: bool,
    margin: Option<Bits>,
    refined: bool,
    error: Option<String>,
}

#[derive(Serialize, Deserialize)]
struct KeptBits {
    /// spacing, D_P, D_E, W/km, poles/km
    v: [Bits; 5],
    index: u64,
    spacing: Bits,
    max: Option<(Option<Bits>, Vec<SampleBits>)>,
}

/// [`Partial`] as stored: floats as bits.
#[derive(Serialize, Deserialize)]
struct PartialBits {
    lo: u64,
    hi: u64,
    done: u64,
    layouts: u64,
    passing: u64,
    invalid: u64,
    notes: Vec<String>,
    top: Vec<KeptBits>,
    front: Vec<KeptBits>,
}

fn kept_bits(k: &optimise::Kept) -> KeptBits {
    let (v, index, (spacing, ms)) = k;
    KeptBits {
        v: [
            b(v.spacing_m),
            b(v.dp),
            b(v.de),
            b(v.w_per_km),
            b(v.poles_per_km),
        ],
        index: *index,
        spacing: b(*spacing),
        max: ms.as_ref().map(|m| {
            (
                m.spacing_m.map(b),
                m.samples
                    .iter()
                    .map(|s| SampleBits {
                        s: b(s.spacing_m),
                        pass: s.pass,
                        margin: s.min_margin.map(b),
                        refined: s.refined,
                        error: s.error.clone(),
                    })
                    .collect(),
            )
        }),
    }
}

fn kept(k: KeptBits) -> optimise::Kept {
    let v = ObjectiveValues {
        spacing_m: f(k.v[0]),
        dp: f(k.v[1]),
        de: f(k.v[2]),
        w_per_km: f(k.v[3]),
        poles_per_km: f(k.v[4]),
    };
    let ms = k.max.map(|(s, samples)| MaxSpacing {
        spacing_m: s.map(f),
        samples: samples
            .into_iter()
            .map(|x| SpacingSample {
                spacing_m: f(x.s),
                pass: x.pass,
                min_margin: x.margin.map(f),
                refined: x.refined,
                error: x.error,
            })
            .collect(),
        verified: None,
    });
    (v, k.index, (f(k.spacing), ms))
}

impl From<&Partial> for PartialBits {
    fn from(p: &Partial) -> Self {
        PartialBits {
            lo: p.lo,
            hi: p.hi,
            done: p.done,
            layouts: p.layouts_evaluated,
            passing: p.passing,
            invalid: p.invalid,
            notes: p.invalid_notes.clone(),
            top: p.top.iter().map(kept_bits).collect(),
            front: p.front.iter().map(kept_bits).collect(),
        }
    }
}

impl PartialBits {
    fn into_partial(self) -> Partial {
        Partial {
            lo: self.lo,
            hi: self.hi,
            done: self.done,
            layouts_evaluated: self.layouts,
            passing: self.passing,
            invalid: self.invalid,
            invalid_notes: self.notes,
            top: self.top.into_iter().map(kept).collect(),
            front: self.front.into_iter().map(kept).collect(),
            cancelled: false,
        }
    }
}

/// Bounds of the unit size, combinations.
pub const MAX_UNIT_COMBINATIONS: u64 = 1_000_000;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_partial_goes_through_the_store_bit_for_bit() {
        let v = ObjectiveValues {
            spacing_m: 31.000000000000004,
            dp: 0.1 + 0.2,
            de: f64::MIN_POSITIVE,
            w_per_km: 1.0 / 3.0,
            poles_per_km: -0.0,
        };
        let ms = MaxSpacing {
            spacing_m: Some(2.0f64.sqrt()),
            samples: vec![SpacingSample {
                spacing_m: std::f64::consts::PI,
                pass: true,
                min_margin: Some(1e-300),
                refined: true,
                error: None,
            }],
            verified: None,
        };
        let p = Partial {
            lo: 3,
            hi: 9,
            done: 17,
            layouts_evaluated: 99,
            passing: 2,
            invalid: 1,
            invalid_notes: vec!["n".into()],
            top: vec![(v, 5, (0.7, Some(ms)))],
            front: vec![(v, 5, (0.7, None))],
            cancelled: false,
        };
        let bytes = serde_json::to_vec(&PartialBits::from(&p)).unwrap();
        let back: PartialBits = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(format!("{:?}", back.into_partial()), format!("{p:?}"));
        assert!(format!("{p:?}").contains("-0.0"));
    }
}
