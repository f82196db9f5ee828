//! Optimiser acceptance tests: TESTCASES.md part 2 T4.16 (max spacing) and T4.17 (optimiser),
//! non-domination of the Pareto front, cancellation with a partial front, combination cap,
//! batch with a malformed item.

#[path = "optimise/support.rs"]
mod support;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use roadlux::calc;
use roadlux::compliance::{self, AssessOptions};
use roadlux::optimise::*;
use roadlux::scheme::{Scheme, SchemeSpec};
use roadlux::surface::Surface;

/// Independent check of one layout: the public evaluator and compliance, nothing of optimise.
fn passes(spec: &SchemeSpec) -> bool {
    let s = Scheme::new_with(spec.clone(), Default::default(), &|n| Surface::builtin(n)).unwrap();
    let ev = calc::evaluate(&s, &calc::Control::none()).unwrap();
    let areas = compliance::assess(&s, &ev, &AssessOptions::default()).unwrap();
    !areas.is_empty() && areas.iter().all(|a| a.check.pass)
}

fn with_spacing(class: &str, s: f64) -> SchemeSpec {
    let mut spec = support::standard(class);
    spec.arrangements[0].row.spacing_m = s;
    spec
}

fn sweep() -> SpacingSearch {
    SpacingSearch {
        min_m: 20.0,
        max_m: 60.0,
        step_m: 2.0,
        refine_m: None,
    }
}

#[test]
fn t4_16_max_spacing_is_the_largest_passing_sample_and_reverifies() {
    for class in ["M3", "M4", "M5"] {
        let ms = max_spacing(
            &support::standard(class),
            &Checks::default(),
            sweep(),
            &Control::none(),
        )
        .unwrap();
        // 21 samples 20, 22, …, 60, every one scored
        assert_eq!(ms.samples.len(), 21, "{class}");
        let best = ms.spacing_m.expect("something passes");
        // brute force with the full evaluator: every larger sample fails, the result passes
        let mut s = 60.0;
        while s > best + 1e-9 {
            assert!(!passes(&with_spacing(class, s)), "{class}: S = {s} passes");
            s -= 2.0;
        }
        assert!(passes(&with_spacing(class, best)), "{class}: S = {best}");
        let v = ms.verified.as_ref().unwrap();
        assert!(v.pass && v.objectives.spacing_m == best);
        assert_eq!(v.evaluation.rules.field_length_m, best);
    }
}

#[test]
fn max_spacing_refinement_scans_each_change_and_stays_the_largest_pass() {
    let mut search = sweep();
    search.refine_m = Some(0.5);
    let ms = max_spacing(
        &support::standard("M4"),
        &Checks::default(),
        search,
        &Control::none(),
    )
    .unwrap();
    let best = ms.spacing_m.unwrap();
    // every refined value lies strictly inside a sweep interval whose ends differ
    let sweep: Vec<_> = ms.samples.iter().filter(|s| !s.refined).collect();
    for r in ms.samples.iter().filter(|s| s.refined) {
        let i = sweep
            .iter()
            .rposition(|s| s.spacing_m < r.spacing_m)
            .unwrap();
        assert_ne!(sweep[i].pass, sweep[i + 1].pass);
        assert!(r.spacing_m < sweep[i + 1].spacing_m);
    }
    assert!(ms.samples.iter().any(|s| s.refined));
    // the largest passing value of all scored values, checked independently
    for s in ms.samples.iter().filter(|s| s.spacing_m > best) {
        assert!(
            !passes(&with_spacing("M4", s.spacing_m)),
            "S = {}",
            s.spacing_m
        );
    }
    assert!(passes(&with_spacing("M4", best)));
    let coarse_best = sweep.iter().rev().find(|s| s.pass).unwrap().spacing_m;
    assert!(best >= coarse_best && best < coarse_best + 2.0);
}

fn t4_17_request() -> Request {
    Request {
        base: support::standard("M4"),
        vary: Vary {
            height_m: Values::List(vec![8.0, 10.0]),
            tilt_deg: Values::List(vec![0.0, 10.0]),
            flux_factor: Values::List(vec![0.7, 1.0]),
            ..Vary::default()
        },
        ranking: Ranking {
            rank_by: Objective::WPerKm,
            top_k: 8,
            pareto: vec![Objective::WPerKm, Objective::Dp],
        },
        ..Request::default()
    }
}

#[test]
fn t4_17_eight_combinations_sorted_by_w_per_km_each_reverifies() {
    let req = t4_17_request();
    let p = plan(&req).unwrap();
    assert_eq!(p.total(), 8);
    let out = run(&p, &Control::none()).unwrap();
    assert_eq!((out.total, out.done, out.layouts_evaluated), (8, 8, 8));
    assert!(!out.top.is_empty() && out.top.len() as u64 == out.passing);
    for w in out.top.windows(2) {
        assert!(w[0].verified.objectives.w_per_km <= w[1].verified.objectives.w_per_km);
    }
    for o in &out.top {
        assert!(o.verified.pass);
        assert!(
            passes(&o.verified.spec),
            "combination {}",
            o.combination.index
        );
        // W/km closed form: 76.7 W × f_Φ per luminaire, one per 30 m (T4.15 formula)
        let f = o.combination.flux_factor.unwrap();
        let expect = 76.7 * f * 1000.0 / 30.0;
        assert!((o.verified.objectives.w_per_km - expect).abs() < 1e-9 * expect);
        assert!(!o.verified.compliance.is_empty());
        assert!(
            o.verified.compliance[0]
                .check
                .criteria
                .iter()
                .all(|c| c.margin.is_some())
        );
    }
    // the failing combinations really fail
    let listed: Vec<u64> = out.top.iter().map(|o| o.combination.index).collect();
    for i in 0..8 {
        let c = p.combination(i);
        assert_eq!(
            passes(&p.spec_for(&c, None)),
            listed.contains(&i),
            "combination {i}"
        );
    }
}

#[test]
fn pareto_front_is_non_dominated_and_complete() {
    let req = Request {
        base: support::standard("M4"),
        vary: Vary {
            height_m: Values::List(vec![8.0, 10.0, 12.0]),
            tilt_deg: Values::List(vec![0.0, 5.0, 10.0]),
            flux_factor: Values::List(vec![0.6, 0.8, 1.0]),
            ..Vary::default()
        },
        spacing: Spacing::Max(SpacingSearch {
            min_m: 24.0,
            max_m: 48.0,
            step_m: 4.0,
            refine_m: None,
        }),
        ranking: Ranking {
            rank_by: Objective::Spacing,
            top_k: 5,
            pareto: vec![Objective::Spacing, Objective::WPerKm, Objective::Dp],
        },
        ..Request::default()
    };
    let out = optimise(&req, &Control::none()).unwrap();
    assert_eq!(out.total, 27);
    assert!(out.pareto.len() >= 2, "a trade-off exists");
    let objs = &req.ranking.pareto;
    for a in &out.pareto {
        assert!(a.verified.pass);
        for b in &out.pareto {
            assert!(
                !dominates(&b.verified.objectives, &a.verified.objectives, objs),
                "{} dominates {}",
                b.combination.index,
                a.combination.index
            );
        }
    }
    // no returned top option is dominated on spacing by a later one (sorted)
    for w in out.top.windows(2) {
        assert!(w[0].spacing_m >= w[1].spacing_m);
    }
    assert_eq!(out.top[0].spacing_m, out.pareto[0].spacing_m);
    // max-spacing options carry their search trace and the spacing is its result
    for o in out.top.iter().chain(&out.pareto) {
        let ms = o.max_spacing.as_ref().unwrap();
        assert_eq!(ms.spacing_m, Some(o.spacing_m));
        assert_eq!(o.verified.objectives.spacing_m, o.spacing_m);
    }
}

#[test]
fn domination_rule() {
    let v = |s, w| ObjectiveValues {
        spacing_m: s,
        w_per_km: w,
        ..Default::default()
    };
    let o = [Objective::Spacing, Objective::WPerKm];
    assert!(dominates(&v(40.0, 2000.0), &v(30.0, 2000.0), &o));
    assert!(dominates(&v(40.0, 1000.0), &v(30.0, 2000.0), &o));
    assert!(!dominates(&v(40.0, 3000.0), &v(30.0, 2000.0), &o));
    assert!(!dominates(&v(30.0, 2000.0), &v(30.0, 2000.0), &o));
    let vals = [
        v(40.0, 3000.0),
        v(30.0, 2000.0),
        v(30.0, 2500.0),
        v(40.0, 3000.0),
    ];
    assert_eq!(pareto_front(&vals, &o), vec![0, 1, 3]);
}

#[test]
fn cancel_stops_within_a_second_with_a_partial_front() {
    let req = Request {
        base: support::standard("M4"),
        vary: Vary {
            height_m: Values::Range {
                min: 8.0,
                max: 12.0,
                step: 0.25,
            },
            tilt_deg: Values::Range {
                min: 0.0,
                max: 15.0,
                step: 1.0,
            },
            flux_factor: Values::Range {
                min: 0.5,
                max: 1.0,
                step: 0.05,
            },
            ..Vary::default()
        },
        spacing: Spacing::Max(sweep()),
        ..Request::default()
    };
    let p = plan(&req).unwrap();
    assert_eq!(p.total(), 17 * 16 * 11);
    let cancel = AtomicBool::new(false);
    let progress = Progress::default();
    let ctl = Control {
        cancel: &cancel,
        progress: Some(&progress),
    };
    let (res, stopped_after) = std::thread::scope(|s| {
        let h = s.spawn(|| run(&p, &ctl));
        // wait until some combinations are done, then cancel
        let t0 = Instant::now();
        while progress.combinations_done.load(Ordering::Relaxed) < 256
            && t0.elapsed() < Duration::from_secs(120)
        {
            std::thread::sleep(Duration::from_millis(5));
        }
        cancel.store(true, Ordering::Relaxed);
        let t = Instant::now();
        let r = h.join().unwrap();
        (r, t.elapsed())
    });
    assert!(
        stopped_after < Duration::from_secs(1),
        "stopped after {stopped_after:?}"
    );
    let partial = res.expect_err("cancelled").partial;
    assert!(partial.cancelled);
    assert_eq!(partial.total, p.total());
    assert!(partial.done >= 256 && partial.done < partial.total);
    assert_eq!(
        progress.combinations_total.load(Ordering::Relaxed),
        p.total()
    );
    assert!(!partial.pareto.is_empty(), "partial front reported");
    for o in &partial.pareto {
        assert!(o.verified.pass);
        assert!(o.combination.index < partial.total);
    }
}

#[test]
fn combination_cap_refuses_with_the_count() {
    let mut req = t4_17_request();
    req.limits.max_combinations = 7;
    match plan(&req) {
        Err(RequestError::TooManyCombinations {
            combinations,
            max_combinations,
            ..
        }) => assert_eq!((combinations, max_combinations), (8, 7)),
        other => panic!("expected the cap, got {other:?}"),
    }
    let msg = plan(&req).unwrap_err().to_string();
    assert!(msg.contains('8') && msg.contains('7'), "{msg}");
}

#[test]
fn bad_request_names_the_fields() {
    let mut req = t4_17_request();
    req.vary.height_m = Values::List(vec![8.0, 1.0]);
    req.vary.overhang_m = Values::List(vec![]);
    req.ranking.pareto = vec![Objective::Dp];
    let Err(RequestError::Invalid(ps)) = plan(&req) else {
        panic!("expected problems")
    };
    let paths: Vec<&str> = ps.iter().map(|p| p.path.as_str()).collect();
    assert!(paths.contains(&"vary.height_m[1]"), "{paths:?}");
    assert!(paths.contains(&"vary.overhang_m"), "{paths:?}");
    assert!(paths.contains(&"ranking.pareto"), "{paths:?}");
    // a bad base scheme is reported with its path under base.
    let mut req = t4_17_request();
    req.base.profile[0].width_m = -1.0;
    let Err(RequestError::Invalid(ps)) = plan(&req) else {
        panic!("expected problems")
    };
    assert!(
        ps.iter().any(|p| p.path == "base.profile[0].width"),
        "{ps:?}"
    );
}

#[test]
fn batch_with_one_malformed_item_returns_every_other_result() {
    let good = |class: &str| {
        BatchItem::Evaluate(Box::new(EvaluateItem {
            spec: support::standard(class),
            ..EvaluateItem::default()
        }))
    };
    let mut bad = support::standard("M4");
    bad.profile[1].width_m = f64::NAN;
    bad.arrangements[0].row.height_m = 1.0;
    let items = vec![
        good("M4"),
        BatchItem::Evaluate(Box::new(EvaluateItem {
            spec: bad,
            ..EvaluateItem::default()
        })),
        BatchItem::Optimise(Box::new(t4_17_request())),
        good("M2"),
    ];
    let out = batch(&items, &Control::none());
    assert_eq!(out.len(), 4);
    match &out[0] {
        Ok(ItemResult::Evaluated(v)) => {
            assert!(v.pass);
            assert_eq!(v.pass, passes(&support::standard("M4")));
        }
        other => panic!("item 0: {other:?}"),
    }
    match &out[1] {
        Err(ItemError::Invalid(ps)) => {
            let paths: Vec<&str> = ps.iter().map(|p| p.path.as_str()).collect();
            assert!(paths.contains(&"profile[1].width"), "{paths:?}");
            assert!(paths.contains(&"arrangements[0].height"), "{paths:?}");
        }
        other => panic!("item 1: {other:?}"),
    }
    match &out[2] {
        Ok(ItemResult::Optimised(o)) => assert_eq!(o.total, 8),
        other => panic!("item 2: {other:?}"),
    }
    match &out[3] {
        Ok(ItemResult::Evaluated(v)) => assert!(!v.pass, "M2 fails at 30 m"),
        other => panic!("item 3: {other:?}"),
    }
}
