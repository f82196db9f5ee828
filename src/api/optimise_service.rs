//! Optimisation and batch jobs: validation (on the sync pool, before the job is accepted) and
//! the work that runs on the job pool. The engine's `optimise` module does the calculation;
//! this module converts requests and results and bridges progress and cancellation.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use axum::http::StatusCode;
use rayon::prelude::*;

use crate::api::dto::optimise::{
    BatchItemDto, BatchItemResultDto, BatchRequest, BatchResultDto, ItemKindDto, OptimiseRefusal,
    OptimiseRequest, OptimiseResultDto, outcome_dto, plan_request,
};
use crate::api::dto::scheme::Resolver;
use crate::api::error::{ApiError, FieldError, Problem};
use crate::api::extract::parse_json;
use crate::api::service::{self, EvalFailure, Prepared};
use crate::calc;
use crate::config::Limits;
use crate::jobs::Ctl;
use crate::optimise::{self, Plan, Progress};

/// 422 for an over-cap request, naming the field.
pub fn too_many(e: FieldError) -> ApiError {
    ApiError::new(
        StatusCode::UNPROCESSABLE_ENTITY,
        "too-many-combinations",
        "Too many combinations",
        e.message.clone(),
    )
    .with_errors(vec![e])
}

fn refusal_error(r: OptimiseRefusal) -> ApiError {
    match r {
        OptimiseRefusal::Invalid(es) => {
            ApiError::invalid("The optimisation request is not valid", es)
        }
        OptimiseRefusal::TooMany(e) => too_many(e),
    }
}

/// Validates and plans an optimisation request.
pub fn prepare_optimise(
    req: &OptimiseRequest,
    res: &dyn Resolver,
    limits: &Limits,
) -> Result<Plan, ApiError> {
    plan_request(req, res, limits, "").map_err(refusal_error)
}

/// Runs a planned optimisation under the job's control: the cancel flag reaches the engine's
/// parallel loop, progress = combinations done / total. A cancelled run returns its partial
/// result (re-verified front and top-K so far) with `partial: true`.
pub fn run_optimise(plan: &Plan, ctl: &Ctl) -> OptimiseResultDto {
    let progress = Progress::default();
    let finished = AtomicBool::new(false);
    let control = optimise::Control {
        cancel: ctl.cancel_flag(),
        progress: Some(&progress),
    };
    let copy = |ctl: &Ctl| {
        ctl.set_total(progress.combinations_total.load(Ordering::Relaxed) as usize);
        ctl.done_counter().store(
            progress.combinations_done.load(Ordering::Relaxed) as usize,
            Ordering::Relaxed,
        );
    };
    // The engine counts in its own counters; a sleeping watcher copies them to the job's.
    let outcome = std::thread::scope(|sc| {
        sc.spawn(|| {
            while !finished.load(Ordering::Relaxed) {
                copy(ctl);
                std::thread::sleep(Duration::from_millis(20));
            }
        });
        let r = optimise::run(plan, &control);
        finished.store(true, Ordering::Relaxed);
        r
    });
    copy(ctl);
    let o = match outcome {
        Ok(o) => o,
        Err(c) => *c.partial,
    };
    outcome_dto(&o, &plan.request)
}

/// An item's result as JSON, or the 422 problem when it would hold a non-finite number.
fn checked_value<T: serde::Serialize>(v: &T) -> Result<serde_json::Value, Box<Problem>> {
    crate::api::finite::check(v).map_err(|n| crate::api::finite::problem(&n).problem)?;
    serde_json::to_value(v)
        .map_err(|e| ApiError::internal(format!("could not serialise: {e}")).problem)
}

enum ItemWork {
    Evaluate(Box<Prepared>),
    Optimise(Box<Plan>),
    Invalid(Box<Problem>),
}

/// A validated batch: each item ready to run, or its problem.
pub struct PreparedBatch {
    items: Vec<(Option<String>, ItemKindDto, ItemWork)>,
}

fn prefixed(mut es: Vec<FieldError>, prefix: &str) -> Vec<FieldError> {
    for e in &mut es {
        e.path = if e.path.is_empty() {
            prefix.trim_end_matches('.').to_string()
        } else {
            format!("{prefix}{}", e.path)
        };
    }
    es
}

fn invalid_item(es: Vec<FieldError>) -> ItemWork {
    ItemWork::Invalid(ApiError::invalid("The batch item is not valid", es).problem)
}

/// Every item in its documented shape (`BatchItemDto`), or 422 naming each item that is not
/// (unknown or mistyped properties): the schema of the body forbids them, so the whole batch is
/// refused, as any other body that does not match its schema. Only the values inside a
/// well-formed item are validated item by item.
fn parse_items(req: &BatchRequest) -> Result<Vec<BatchItemDto>, ApiError> {
    let mut items = Vec::with_capacity(req.items.len());
    let mut errors = Vec::new();
    for (i, v) in req.items.iter().enumerate() {
        // Through the bytes, for the JSON paths of serde_path_to_error.
        let bytes = serde_json::to_vec(v).unwrap_or_default();
        match parse_json::<BatchItemDto>(&bytes) {
            Ok(it) => items.push(it),
            // serde_json classes some shape errors (an object where an enum string belongs)
            // as syntax errors without a path: the item is then named as a whole.
            Err(e) if e.problem.errors.is_empty() => {
                errors.push(FieldError::new(format!("items[{i}]"), e.problem.detail))
            }
            Err(e) => errors.extend(prefixed(e.problem.errors, &format!("items[{i}]."))),
        }
    }
    if errors.is_empty() {
        Ok(items)
    } else {
        Err(ApiError::invalid("The batch is not valid", errors))
    }
}

/// Validates every item on its own (a malformed item becomes that item's problem); refuses
/// the whole batch only above the item count or the combined combination cap.
pub fn prepare_batch(
    req: &BatchRequest,
    res: &(dyn Resolver + Sync),
    limits: &Limits,
) -> Result<PreparedBatch, ApiError> {
    if req.items.is_empty() {
        return Err(ApiError::invalid(
            "The batch is not valid",
            vec![FieldError::new("items", "the batch has no items")],
        ));
    }
    if req.items.len() > limits.max_batch_items {
        return Err(ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "too-many-items",
            "Too many batch items",
            format!(
                "{} items; at most {} are allowed per batch (ROADLUX_MAX_BATCH_ITEMS)",
                req.items.len(),
                limits.max_batch_items
            ),
        )
        .with_errors(vec![FieldError::new(
            "items",
            format!("at most {} items", limits.max_batch_items),
        )]));
    }
    let items = parse_items(req)?;
    let prepared: Vec<(Option<String>, ItemKindDto, ItemWork)> = items
        .into_par_iter()
        .enumerate()
        .map(|(i, item)| {
            let prefix = format!("items[{i}].");
            let work = match (item.kind, &item.scheme, &item.optimise) {
                (ItemKindDto::Evaluate, Some(s), None) => match service::prepare(s, res, limits) {
                    Ok(mut p) => {
                        p.include_grids = s.include_grids.unwrap_or(false);
                        ItemWork::Evaluate(Box::new(p))
                    }
                    Err(es) => invalid_item(prefixed(es, &format!("{prefix}scheme."))),
                },
                (ItemKindDto::Optimise, None, Some(o)) => {
                    match plan_request(o, res, limits, &format!("{prefix}optimise.")) {
                        Ok(p) => ItemWork::Optimise(Box::new(p)),
                        Err(r) => ItemWork::Invalid(refusal_error(r).problem),
                    }
                }
                (ItemKindDto::Evaluate, _, _) => invalid_item(vec![FieldError::new(
                    format!("{prefix}scheme"),
                    "an evaluate item needs \"scheme\" (and no \"optimise\")",
                )]),
                (ItemKindDto::Optimise, _, _) => invalid_item(vec![FieldError::new(
                    format!("{prefix}optimise"),
                    "an optimise item needs \"optimise\" (and no \"scheme\")",
                )]),
            };
            (item.name, item.kind, work)
        })
        .collect();
    let combinations: u64 = prepared
        .iter()
        .map(|(_, _, w)| match w {
            ItemWork::Optimise(p) => p.total(),
            _ => 0,
        })
        .fold(0u64, |a, b| a.saturating_add(b));
    if combinations > limits.max_optimise_combinations {
        return Err(too_many(FieldError::new(
            "items",
            format!(
                "the optimisation items give {combinations} combinations together; at most {} \
                 are allowed per job (ROADLUX_MAX_OPTIMISE_COMBINATIONS): split the batch",
                limits.max_optimise_combinations
            ),
        )));
    }
    Ok(PreparedBatch { items: prepared })
}

fn cancelled_problem() -> Box<Problem> {
    ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        "cancelled",
        "Cancelled",
        "the batch was cancelled before this item finished",
    )
    .problem
}

/// Runs every valid item (in parallel on the job pool; each item's own work is parallel too).
/// Progress = items finished / items. Results in input order.
pub fn run_batch(b: &PreparedBatch, ctl: &Ctl) -> BatchResultDto {
    ctl.set_total(b.items.len());
    let items: Vec<BatchItemResultDto> = (0..b.items.len())
        .into_par_iter()
        .map(|index| {
            let out = run_batch_item(b, index, ctl);
            ctl.done_counter().fetch_add(1, Ordering::Relaxed);
            out
        })
        .collect();
    BatchResultDto {
        kind: "batch".into(),
        total: items.len(),
        ok: items.iter().filter(|i| i.status == "ok").count(),
        partial: ctl.is_cancelled(),
        items,
    }
}

impl PreparedBatch {
    /// Items in the batch.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

/// Runs item `index` of a batch (a work unit of a distributed batch).
pub fn run_batch_item(b: &PreparedBatch, index: usize, ctl: &Ctl) -> BatchItemResultDto {
    let control = calc::Control {
        cancel: ctl.cancel_flag(),
        progress: None,
    };
    let ocontrol = optimise::Control {
        cancel: ctl.cancel_flag(),
        progress: None,
    };
    let (name, kind, work) = &b.items[index];
    let base = BatchItemResultDto {
        index,
        name: name.clone(),
        kind: *kind,
        status: "ok".into(),
        result: None,
        problem: None,
    };
    match work {
        ItemWork::Invalid(p) => BatchItemResultDto {
            status: "invalid".into(),
            problem: Some((**p).clone()),
            ..base
        },
        _ if ctl.is_cancelled() => BatchItemResultDto {
            status: "cancelled".into(),
            problem: Some(*cancelled_problem()),
            ..base
        },
        ItemWork::Evaluate(p) => match service::run_with(p, &control) {
            Ok(r) => match checked_value(&r) {
                Ok(v) => BatchItemResultDto {
                    result: Some(v),
                    ..base
                },
                Err(p) => BatchItemResultDto {
                    status: "invalid".into(),
                    problem: Some(*p),
                    ..base
                },
            },
            Err(EvalFailure::Cancelled) => BatchItemResultDto {
                status: "cancelled".into(),
                problem: Some(*cancelled_problem()),
                ..base
            },
            Err(EvalFailure::Invalid(es)) => BatchItemResultDto {
                status: "invalid".into(),
                problem: Some(*ApiError::invalid("The batch item is not valid", es).problem),
                ..base
            },
        },
        ItemWork::Optimise(plan) => {
            let (o, cancelled) = match optimise::run(plan, &ocontrol) {
                Ok(o) => (o, false),
                Err(c) => (*c.partial, true),
            };
            let dto = outcome_dto(&o, &plan.request);
            match checked_value(&dto) {
                Ok(v) => BatchItemResultDto {
                    status: if cancelled { "cancelled" } else { "ok" }.into(),
                    result: Some(v),
                    ..base
                },
                Err(p) => BatchItemResultDto {
                    status: "invalid".into(),
                    problem: Some(*p),
                    ..base
                },
            }
        }
    }
}
