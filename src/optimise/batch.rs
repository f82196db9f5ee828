//! Batch: many schemes (e.g. every street of a district) in one job. Each item is evaluated or
//! optimised on its own; its result or its problems come back in input order, and one bad item
//! does not fail the others.

use rayon::prelude::*;

use crate::compliance::Problem;
use crate::scheme::SchemeSpec;
use crate::surface::Surface;

use super::search::verify_spec;
use super::{Checks, Control, EnergySettings, Outcome, Request, RequestError, Verified};

/// One scheme to evaluate and check.
#[derive(Debug, Clone, Default)]
pub struct EvaluateItem {
    pub spec: SchemeSpec,
    pub surfaces: Vec<(String, Surface)>,
    pub checks: Checks,
    pub energy: EnergySettings,
}

/// One batch item.
#[derive(Debug, Clone)]
pub enum BatchItem {
    Evaluate(Box<EvaluateItem>),
    Optimise(Box<Request>),
}

/// The result of one item.
#[derive(Debug, Clone)]
pub enum ItemResult {
    Evaluated(Box<Verified>),
    Optimised(Box<Outcome>),
}

/// Why one item has no (complete) result.
#[derive(Debug, Clone)]
pub enum ItemError {
    /// The item is malformed; every problem has a path inside the item.
    Invalid(Vec<Problem>),
    /// An optimisation item above the combination limit.
    TooManyCombinations(RequestError),
    /// The batch was cancelled before or while this item ran (`partial` for an optimisation
    /// that had started).
    Cancelled(Option<Box<Outcome>>),
}

/// Evaluate one scheme fully: validation, `calc::evaluate`, compliance with margins, energy.
pub fn evaluate_item(item: &EvaluateItem) -> Result<Verified, Vec<Problem>> {
    verify_spec(
        item.spec.clone(),
        &item.surfaces,
        &item.checks,
        &item.energy,
    )
}

/// Run every item; results in input order. Items run in parallel (each evaluation is itself
/// parallel; rayon balances both levels). Progress counts finished items in
/// `combinations_done` / `combinations_total`.
pub fn batch(items: &[BatchItem], control: &Control<'_>) -> Vec<Result<ItemResult, ItemError>> {
    control.set_total(items.len() as u64);
    let inner = Control {
        cancel: control.cancel,
        progress: None,
    };
    items
        .par_iter()
        .map(|it| {
            if control.cancelled() {
                return Err(ItemError::Cancelled(None));
            }
            let r = match it {
                BatchItem::Evaluate(e) => evaluate_item(e)
                    .map(|v| ItemResult::Evaluated(Box::new(v)))
                    .map_err(ItemError::Invalid),
                BatchItem::Optimise(req) => match super::plan(req) {
                    Err(RequestError::Invalid(ps)) => Err(ItemError::Invalid(ps)),
                    Err(e) => Err(ItemError::TooManyCombinations(e)),
                    Ok(p) => super::run(&p, &inner)
                        .map(|o| ItemResult::Optimised(Box::new(o)))
                        .map_err(|c| ItemError::Cancelled(Some(c.partial))),
                },
            };
            control.add_done(1);
            r
        })
        .collect()
}
