//! The early-rejection gate of `search` against the full score of every layout.

use super::*;
use crate::optimise::{Combination, Request, Values};

/// The builders the integration tests share (they name the crate `roadlux`: `lib.rs` gives
/// the crate that name for its own tests).
#[path = "../../tests/optimise/support.rs"]
mod support;

/// The standard case of the optimiser tests (footway 2 m | 2 lanes 7 m, R3, M4 | footway
/// 2 m, one row on the low-y kerb, H 10 m, the AEC Italo 1 IES).
fn standard() -> SchemeSpec {
    support::standard("M4")
}

/// The gate against the full score of every layout of the standard case from 20 m to 60 m
/// (M4 fails on L̄ from ≈ 33 m, on Ul too from ≈ 45 m): it rejects exactly layouts that fail,
/// it does reject some, and its margin bounds the full `min_margin` from above.
#[test]
fn the_gate_rejects_only_failing_layouts_and_bounds_their_margin() {
    let req = Request {
        base: standard(),
        spacing: Spacing::Values(Values::Range {
            min: 20.0,
            max: 60.0,
            step: 0.5,
        }),
        ..Request::default()
    };
    let plan = super::super::plan(&req).unwrap();
    let gated = Ctx::of(&plan);
    assert!(gated.gate.is_some());
    let full = Ctx {
        gate: None,
        ..Ctx::of(&plan)
    };
    let (mut rejected, mut on_ul) = (0, 0);
    for i in 0..plan.total() {
        let c: Combination = plan.combination(i);
        let spec = plan.spec_for(&c, None);
        let scheme = plan.scheme(spec.clone()).unwrap();
        let raw = fast::Raw::luminance(&scheme, plan.needs);
        let lines = fast::Raw::luminance_ul_lines(&scheme, plan.needs);
        let exact = score(&plan, &full, spec.clone()).unwrap();
        let fast = score(&plan, &gated, spec).unwrap();
        assert_eq!(fast.pass, exact.pass, "S = {:?}", c.spacing_m);
        // a layout the Ul lines reject is one the whole luminance pass rejects, with a bound
        // (the Ul margin) no smaller than that pass's (the smallest over L̄, Uo and Ul)
        let ul_bound = rejected_on_ul(&gated, &lines, &scheme, &fast::factors_of(&scheme))
            .map(|s| s.min_margin);
        if let Some(b) = ul_bound {
            on_ul += 1;
            let whole = rejected_by(&gated, &raw, &scheme).expect("the whole pass rejects it");
            if let (Some(b), Some(w)) = (b, whole) {
                assert!(w <= b, "{w} > {b}");
            }
        }
        match ul_bound.or_else(|| rejected_by(&gated, &raw, &scheme)) {
            Some(bound) => {
                rejected += 1;
                assert!(!exact.pass);
                assert_eq!(fast.min_margin, bound);
                match (bound, exact.min_margin) {
                    (Some(b), Some(m)) => assert!(m <= b, "{m} > {b}"),
                    (None, m) => assert_eq!(m, None),
                    (Some(_), None) => {}
                }
            }
            None => assert_eq!(
                (fast.min_margin, fast.objectives),
                (exact.min_margin, exact.objectives)
            ),
        }
    }
    // 20 … 32.5 m pass; most of 33 … 60 m fail on L̄, the longest on Ul too
    assert!(rejected > 40, "{rejected} rejected");
    assert!(on_ul > 5, "{on_ul} rejected on the Ul lines");
}

fn rejected_by(ctx: &Ctx<'_>, raw: &fast::Raw<'_>, scheme: &Scheme) -> Option<Option<f64>> {
    rejected(ctx, raw, scheme, &fast::factors_of(scheme)).map(|s| s.min_margin)
}

/// Early rejection is on for a fixed-spacing plan and a max-spacing plan of more than 2·K
/// combinations, off for a max-spacing plan of at most 2·K (its traces would cost more).
#[test]
fn early_rejection_is_off_where_the_returned_traces_would_cost_more() {
    let search = Spacing::Max(SpacingSearch {
        min_m: 20.0,
        max_m: 40.0,
        step_m: 2.0,
        refine_m: None,
    });
    let with = |spacing: Spacing, tilts: usize| Request {
        base: standard(),
        spacing,
        vary: crate::optimise::Vary {
            tilt_deg: Values::List((0..tilts).map(|i| i as f64).collect()),
            ..Default::default()
        },
        ..Request::default()
    };
    let on = |r: &Request| {
        let p = super::super::plan(r).unwrap();
        (p.rejects_early(), Ctx::of(&p).gate.is_some())
    };
    // K = 10 by default
    assert_eq!(on(&with(search.clone(), 21)), (true, true));
    assert_eq!(on(&with(search.clone(), 20)), (false, false));
    assert_eq!(on(&with(Spacing::Base, 1)), (true, true));
    let off = super::super::plan(&with(Spacing::Base, 1))
        .unwrap()
        .with_early_rejection(false);
    assert!(Ctx::of(&off).gate.is_none());
}

/// A group of flux factors searched together (sweep values and shared refinement values
/// scored once per geometry) gives each combination the search it gets on its own, bit for
/// bit: samples, margins, best spacing and its score, with and without early rejection.
#[test]
fn a_group_search_equals_the_search_of_each_combination() {
    let search = SpacingSearch {
        min_m: 16.0,
        max_m: 50.0,
        step_m: 2.0,
        refine_m: Some(0.25),
    };
    let req = Request {
        base: standard(),
        spacing: Spacing::Max(search),
        vary: crate::optimise::Vary {
            height_m: Values::List(vec![8.0, 10.0, 12.0]),
            // L̄ binds the low factors (its boundary moves with f_Φ), Uo or Ul the high ones
            // (ratios: the same boundary for every f_Φ, so refinement values are shared)
            flux_factor: Values::List(vec![0.8, 1.0, 1.4, 1.7, 2.0]),
            ..Default::default()
        },
        // more than 2·K combinations: early rejection applies
        ranking: crate::optimise::Ranking {
            top_k: 2,
            ..Default::default()
        },
        ..Request::default()
    };
    let plan = super::super::plan(&req).unwrap();
    let mut shared_values = 0;
    for early in [true, false] {
        let plan = plan.clone().with_early_rejection(early);
        let ctx = Ctx::of(&plan);
        assert_eq!(ctx.gate.is_some(), early);
        let control = Control::none();
        for g in 0..plan.groups() {
            let combos: Vec<Combination> =
                (g * 5..g * 5 + 5).map(|i| plan.combination(i)).collect();
            let together =
                search_max_group(&plan, &ctx, &combos, &search, &control, false).unwrap();
            let mut fine: Vec<u64> = Vec::new();
            for (c, t) in combos.iter().zip(&together) {
                let alone = search_max(&plan, &ctx, c, &search, &control, false).unwrap();
                assert_eq!(
                    format!("{t:?}"),
                    format!("{alone:?}"),
                    "combination {}",
                    c.index
                );
                fine.extend(
                    t.0.samples
                        .iter()
                        .filter(|s| s.refined)
                        .map(|s| s.spacing_m.to_bits()),
                );
            }
            let n = fine.len();
            fine.sort_unstable();
            fine.dedup();
            shared_values += n - fine.len();
        }
    }
    // the plan does exercise the sharing: some refinement values serve several flux factors
    assert!(shared_values > 0);
}
