//! Ul lines first (docs/OPTIMISE.md): the optimiser computes each observer's Ul line (the
//! lane-centre points) before the rest of the luminance pass and rejects a layout whose Ul
//! fails there. These tests check that the split pass gives the whole pass's numbers bit for
//! bit, that the Ul it reads is the full evaluation's, and that searches across the Ul
//! boundary give the same outcome as scoring every layout in full.

#[path = "optimise/support.rs"]
mod support;

use support::{outcome, ranked_request};

use roadlux::calc;
use roadlux::optimise::fast::{Needs, Raw, factors_of};
use roadlux::optimise::*;
use roadlux::scheme::{ArrangementKind, Scheme};
use roadlux::surface::Surface;

/// The standard case (M4) with one arrangement changed.
fn layout(kind: ArrangementKind, s: f64, h: f64, tilt: f64, f: f64) -> Scheme {
    let spec = support::arranged("M4", kind, (s, h, tilt, f));
    Scheme::new_with(spec, Default::default(), &|n| Surface::builtin(n)).unwrap()
}

const LAYOUTS: [(f64, f64, f64, f64); 4] = [
    (24.0, 8.0, 0.0, 1.0),
    (33.0, 10.0, 5.0, 0.8),
    (41.5, 12.0, 15.0, 0.6),
    (52.0, 10.0, 0.0, 1.0),
];

/// The Ul lines, then the rest, give the same grid-free evaluation as the whole pass: every
/// field compared through `{:?}` (shortest round-trip floats: equal text ⇔ equal bits).
#[test]
fn ul_lines_then_the_rest_equal_the_whole_pass() {
    for kind in [ArrangementKind::SingleLeft, ArrangementKind::Opposite] {
        for (s, h, tilt, f) in LAYOUTS {
            let scheme = layout(kind, s, h, tilt, f);
            let factors = factors_of(&scheme);
            let mut whole = Raw::luminance(&scheme, Needs::default());
            let mut split = Raw::luminance_ul_lines(&scheme, Needs::default());
            split.luminance_rest();
            // a second call has nothing left to do
            split.luminance_rest();
            whole.complete();
            split.complete();
            assert_eq!(
                format!("{:?}", split.finish(&factors)),
                format!("{:?}", whole.finish(&factors)),
                "{kind:?} S {s} H {h} tilt {tilt} f {f}"
            );
        }
    }
}

/// The worst maintained Ul from the Ul lines alone, and the observer that sets it, are the
/// full evaluation's, bit for bit.
#[test]
fn ul_from_the_lines_equals_the_full_evaluation() {
    let mut n = 0;
    for kind in [ArrangementKind::SingleLeft, ArrangementKind::Opposite] {
        for (s, h, tilt, f) in LAYOUTS {
            let scheme = layout(kind, s, h, tilt, f);
            let full = calc::evaluate(&scheme, &calc::Control::none()).unwrap();
            let lines = Raw::luminance_ul_lines(&scheme, Needs::default());
            let got = lines.ul_worst_maintained(&factors_of(&scheme));
            assert_eq!(got.len(), full.carriageways.len());
            for ((si, w), cw) in got.iter().zip(&full.carriageways) {
                assert_eq!(*si, cw.strip);
                assert!(cw.worst.ul.is_some(), "the lane observers have a Ul");
                assert_eq!(
                    (w.ul, w.ul_observer),
                    (cw.worst.ul, cw.worst.ul_observer),
                    "{kind:?} S {s} H {h} tilt {tilt} f {f}"
                );
                n += 1;
            }
        }
    }
    assert_eq!(n, 8);
}

/// Searches whose layouts fail on Ul (M4 at low mounting heights and long spacings, and a
/// class with a stricter Ul) give the same outcome as scoring every layout in full: options,
/// objectives, compliance, margins and traces.
#[test]
fn searches_across_the_ul_boundary_equal_full_scoring() {
    // the plans below do reach layouts whose Ul fails on its lines: M4 and M2 ask Ul ≥ 0.6
    // and ≥ 0.7 (EN 13201-2 Table 1)
    for (h, s) in [(6.0, 56.0), (8.0, 48.0)] {
        let scheme = layout(ArrangementKind::SingleLeft, s, h, 0.0, 1.0);
        let lines = Raw::luminance_ul_lines(&scheme, Needs::default());
        let ul = lines.ul_worst_maintained(&factors_of(&scheme))[0]
            .1
            .ul
            .unwrap();
        assert!(ul < 0.6, "H {h} S {s}: Ul {ul}");
    }
    for (class, heights) in [("M4", vec![6.0, 7.0, 8.0]), ("M2", vec![8.0, 10.0])] {
        let vary = Vary {
            height_m: Values::List(heights.clone()),
            flux_factor: Values::List(vec![1.0, 1.5, 2.5]),
            ..Vary::default()
        };
        for spacing in [
            Spacing::Max(SpacingSearch {
                min_m: 16.0,
                max_m: 60.0,
                step_m: 4.0,
                refine_m: Some(1.0),
            }),
            Spacing::Values(Values::Range {
                min: 18.0,
                max: 58.0,
                step: 5.0,
            }),
        ] {
            let req = ranked_request(support::standard(class), vary.clone(), spacing);
            let (fast, full) = (outcome(&req, true), outcome(&req, false));
            assert!(!full.top.is_empty(), "{class}: nothing passes");
            assert_eq!(
                format!("{fast:?}"),
                format!("{full:?}"),
                "{class} {heights:?}"
            );
        }
    }
}
