//! Early rejection (docs/OPTIMISE.md): an optimisation that stops scoring a layout after its
//! luminance pass when a luminance criterion fails, or after its TI pass when a TI criterion
//! fails, returns the same outcome, bit for bit, as one that scores every layout in full: the same options, objectives, compliance, margins and
//! max-spacing traces (every number compared through its shortest round-trip representation).
//! The plans put the best options next to the luminance boundary (M4 at H 10 m fails on L̄
//! from ≈ 33 m), with flux-factor groups, refinement, fixed spacing lists and classed footways;
//! low mounting heights with high tilts give layouts that fail on TI alone.
//! A max-spacing plan rejects early only with more than 2·K combinations (`top_k` K): each
//! plan here has more.

#[path = "optimise/support.rs"]
mod support;

use support::{outcome, ranked_request};

use roadlux::optimise::*;
use roadlux::scheme::SchemeSpec;

/// Every field of both outcomes, f64 in shortest round-trip form (equal text ⇔ equal bits,
/// NaN aside, which `{:?}` prints as NaN on both sides).
fn assert_same(req: &Request, what: &str) {
    let (fast, full) = (outcome(req, true), outcome(req, false));
    assert!(
        !full.top.is_empty(),
        "{what}: nothing passes, the plan tests nothing"
    );
    assert_eq!(format!("{fast:?}"), format!("{full:?}"), "{what}");
}

fn search(min_m: f64, max_m: f64, step_m: f64, refine_m: Option<f64>) -> Spacing {
    Spacing::Max(SpacingSearch {
        min_m,
        max_m,
        step_m,
        refine_m,
    })
}

#[test]
fn max_spacing_search_with_refinement_next_to_the_luminance_boundary() {
    let vary = Vary {
        tilt_deg: Values::List(vec![0.0, 5.0, 10.0, 15.0, 20.0]),
        ..Vary::default()
    };
    let req = ranked_request(
        support::standard("M4"),
        vary,
        search(20.0, 60.0, 2.0, Some(0.25)),
    );
    let out = outcome(&req, true);
    let best = out.top[0].spacing_m;
    // the best option sits just below the spacing where L̄ starts to fail
    assert!((32.0..34.0).contains(&best), "best {best}");
    let trace = out.top[0].max_spacing.as_ref().unwrap();
    assert!(trace.samples.iter().filter(|s| !s.pass).count() > 10);
    assert_same(&req, "M4, 20–60 m");
}

#[test]
fn flux_factor_groups_heights_and_tilts_in_a_max_spacing_search() {
    let vary = Vary {
        height_m: Values::List(vec![8.0, 10.0]),
        tilt_deg: Values::List(vec![0.0, 10.0]),
        flux_factor: Values::List(vec![0.7, 0.85, 1.0]),
        ..Vary::default()
    };
    let req = ranked_request(
        support::standard("M4"),
        vary,
        search(16.0, 48.0, 2.0, Some(0.5)),
    );
    assert_same(&req, "M4, groups of three flux factors");
}

#[test]
fn fixed_spacings_across_the_boundary_with_flux_groups() {
    let vary = Vary {
        tilt_deg: Values::List(vec![0.0, 5.0]),
        flux_factor: Values::List(vec![0.9, 1.0]),
        ..Vary::default()
    };
    let spacing = Spacing::Values(Values::Range {
        min: 30.0,
        max: 38.0,
        step: 0.25,
    });
    assert_same(
        &ranked_request(support::standard("M4"), vary, spacing),
        "M4, fixed 30–38 m",
    );
}

#[test]
fn other_classes_and_classed_footways() {
    for class in ["M3", "M5"] {
        let mut base = support::standard(class);
        for s in [0, 2] {
            base.profile[s].class = Some("P4".into());
        }
        let vary = Vary {
            height_m: Values::List(vec![8.0, 9.0, 11.0]),
            flux_factor: Values::List(vec![0.8, 1.0]),
            ..Vary::default()
        };
        let req = ranked_request(base, vary, search(14.0, 60.0, 3.0, Some(1.0)));
        assert_same(&req, class);
    }
}

#[test]
fn max_spacing_reports_the_exhaustive_trace() {
    let s = SpacingSearch {
        min_m: 20.0,
        max_m: 60.0,
        step_m: 2.0,
        refine_m: Some(0.5),
    };
    let ms = max_spacing(
        &support::standard("M4"),
        &Checks::default(),
        s,
        &Control::none(),
    )
    .unwrap();
    let req = Request {
        base: support::standard("M4"),
        spacing: Spacing::Max(s),
        ranking: Ranking {
            pareto: vec![],
            ..Ranking::default()
        },
        ..Request::default()
    };
    let full = outcome(&req, false);
    let trace = full.top[0].max_spacing.as_ref().unwrap();
    assert_eq!(format!("{:?}", ms.samples), format!("{:?}", trace.samples));
    assert_eq!(ms.spacing_m, trace.spacing_m);
}

/// The gate's luminance figures are the full evaluation's: worst maintained L̄, Uo, Ul and
/// the observers that set them, bit for bit, for one and two rows, tilts, heights and dimming.
#[test]
fn gate_luminance_figures_equal_the_full_evaluation() {
    use roadlux::calc;
    use roadlux::optimise::fast::{Needs, Raw, factors_of};
    use roadlux::scheme::{ArrangementKind, Scheme};
    use roadlux::surface::Surface;
    let mut n = 0;
    for kind in [ArrangementKind::SingleLeft, ArrangementKind::Opposite] {
        for (s, h, tilt, f) in [
            (24.0, 8.0, 0.0, 1.0),
            (33.0, 10.0, 5.0, 0.8),
            (41.5, 12.0, 15.0, 0.6),
        ] {
            let spec = support::arranged("M4", kind, (s, h, tilt, f));
            let scheme =
                Scheme::new_with(spec, Default::default(), &|n| Surface::builtin(n)).unwrap();
            let full = calc::evaluate(&scheme, &calc::Control::none()).unwrap();
            let raw = Raw::luminance(&scheme, Needs::default());
            let got = raw.luminance_worst_maintained(&factors_of(&scheme));
            assert_eq!(got.len(), full.carriageways.len());
            for ((si, w), cw) in got.iter().zip(&full.carriageways) {
                let e = &cw.worst;
                assert_eq!(*si, cw.strip);
                assert_eq!(
                    (
                        w.lav,
                        w.lav_observer,
                        w.uo,
                        w.uo_observer,
                        w.ul,
                        w.ul_observer
                    ),
                    (
                        e.lav,
                        e.lav_observer,
                        e.uo,
                        e.uo_observer,
                        e.ul,
                        e.ul_observer
                    ),
                    "{kind:?} S {s} H {h} tilt {tilt} f {f}"
                );
                n += 1;
            }
        }
    }
    assert_eq!(n, 6);
}

/// Whether the full evaluation of `spec` (`verify_spec`: `calc::evaluate`, then
/// `compliance::assess`) fails on counting TI criteria alone: every luminance criterion holds.
fn fails_only_on_ti(spec: SchemeSpec, checks: &Checks) -> bool {
    use roadlux::compliance::Metric;
    let v = verify_spec(spec, &[], checks, &EnergySettings::default()).unwrap();
    let failing: Vec<Metric> = v
        .compliance
        .iter()
        .flat_map(|a| a.check.failures().map(|c| c.metric))
        .collect();
    !failing.is_empty() && failing.iter().all(|m| *m == Metric::Ti)
}

/// Low mounting heights with high tilts: at 5 m (and at 6 m with 15°), fTI exceeds the 15 % of
/// M4 while L̄, Uo and Ul still hold at the short spacings, so the gate rejects those layouts
/// after the TI pass. With a 5-point relaxation most of them pass: a gate that ignored it
/// would reject passing layouts and change the largest spacings. The searches with both stages of the gate, with the luminance stage only
/// and with none return the same outcome bit for bit, with and without an fTI relaxation.
#[test]
fn layouts_that_fail_only_on_ti() {
    let heights = vec![5.0, 6.0, 7.0, 8.0];
    let tilts = vec![15.0, 20.0, 25.0, 30.0];
    let vary = Vary {
        height_m: Values::List(heights.clone()),
        tilt_deg: Values::List(tilts.clone()),
        ..Vary::default()
    };
    let spacing = search(12.0, 40.0, 2.0, Some(0.5));
    for relaxation in [0.0, 5.0] {
        let mut req = ranked_request(support::standard("M4"), vary.clone(), spacing.clone());
        req.checks.ti_relaxation_pp = relaxation;
        // the layouts of the sweep that fail on TI alone
        let mut ti_only = 0;
        for &h in &heights {
            for &t in &tilts {
                for s in (6..=20).map(|i| 2.0 * i as f64) {
                    let mut spec = support::standard("M4");
                    let row = &mut spec.arrangements[0].row;
                    (row.height_m, row.tilt_deg, row.spacing_m) = (h, t, s);
                    ti_only += fails_only_on_ti(spec, &req.checks) as usize;
                }
            }
        }
        // 17 without the relaxation (H 5 m, S 14–22 m; H 6 m, tilt 15°, S 26 m), 2 with it
        let least = if relaxation == 0.0 { 10 } else { 2 };
        assert!(
            ti_only >= least,
            "relaxation {relaxation}: {ti_only} TI-only failures, the plan tests nothing"
        );
        let on = outcome(&req, true);
        let p = plan(&req).unwrap().with_ti_rejection(false);
        let lum = run(&p, &Control::none()).unwrap();
        assert_eq!(
            format!("{on:?}"),
            format!("{lum:?}"),
            "relaxation {relaxation}"
        );
        assert_same(&req, &format!("TI-only failures, relaxation {relaxation}"));
    }
}

/// The gate's figures after the TI pass are the full evaluation's: the whole worst record of
/// each carriageway (L̄, Uo, Ul, fTI and the observers that set them), bit for bit, for one
/// and two rows, tilts, heights, dimming and fTI of the initial and of the maintained state.
#[test]
fn gate_ti_figures_equal_the_full_evaluation() {
    use roadlux::calc;
    use roadlux::optimise::fast::{Needs, Raw, factors_of};
    use roadlux::scheme::{ArrangementKind, Scheme, State};
    use roadlux::surface::Surface;
    let mut n = 0;
    for kind in [
        ArrangementKind::SingleLeft,
        ArrangementKind::Opposite,
        ArrangementKind::Staggered,
    ] {
        for (s, h, tilt, f) in [
            (18.0, 6.0, 20.0, 1.0),
            (24.0, 8.0, 0.0, 1.0),
            (33.0, 10.0, 5.0, 0.8),
            (41.5, 12.0, 15.0, 0.6),
        ] {
            for state in [State::Initial, State::Maintained] {
                let mut spec = support::arranged("M4", kind, (s, h, tilt, f));
                spec.rules.ti.state = state;
                let scheme =
                    Scheme::new_with(spec, Default::default(), &|n| Surface::builtin(n)).unwrap();
                let full = calc::evaluate(&scheme, &calc::Control::none()).unwrap();
                let mut raw = Raw::luminance(&scheme, Needs::default());
                raw.complete_ti();
                let got = raw.ti_worst(&factors_of(&scheme));
                assert_eq!(got.len(), full.carriageways.len());
                for ((si, w), cw) in got.iter().zip(&full.carriageways) {
                    assert_eq!(*si, cw.strip);
                    assert!(w.ti.is_some(), "{kind:?} S {s} H {h}: no fTI");
                    assert_eq!(
                        w, &cw.worst,
                        "{kind:?} S {s} H {h} tilt {tilt} f {f} {state:?}"
                    );
                    n += 1;
                }
            }
        }
    }
    assert_eq!(n, 24);
}
