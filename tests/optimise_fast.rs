//! The grid-free scorer of the optimiser reproduces the full evaluation's metrics bit for bit
//! (it uses the evaluator's formulas in the evaluator's summation order).

#[path = "optimise/support.rs"]
mod support;

use roadlux::calc::{self, Control, Evaluation};
use roadlux::optimise::fast::{Needs, evaluate_metrics};
use roadlux::scheme::{ArrangementKind, Scheme, SchemeSpec};
use roadlux::surface::Surface;

fn scheme(spec: SchemeSpec) -> Scheme {
    Scheme::new_with(spec, Default::default(), &|n| Surface::builtin(n)).unwrap()
}

fn same(full: &Evaluation, fast: &Evaluation) {
    assert_eq!(full.carriageways.len(), fast.carriageways.len());
    for (a, b) in full.carriageways.iter().zip(&fast.carriageways) {
        assert_eq!(a.worst, b.worst, "worst values of {}", a.id);
        assert_eq!(a.eir, b.eir, "EIR of {}", a.id);
        for (oa, ob) in a.observers.iter().zip(&b.observers) {
            assert_eq!(oa.metrics, ob.metrics);
            assert_eq!(oa.metrics_initial, ob.metrics_initial);
            let (ta, tb) = (oa.ti.as_ref().unwrap(), ob.ti.as_ref().unwrap());
            assert_eq!((ta.ti, ta.lv, ta.lav), (tb.ti, tb.lv, tb.lav));
        }
    }
    for (a, b) in full.strips.iter().zip(&fast.strips) {
        assert_eq!(a.metrics, b.metrics, "strip {}", a.id);
        assert_eq!(a.metrics_initial, b.metrics_initial, "strip {}", a.id);
    }
}

/// The standard case as one row on either kerb, opposite and staggered, with other spacings,
/// heights and tilts: every kernel (one row, two rows, tilt) and every quantity runs. The last
/// variants use a US roadway IES file whose street side is at C0 (tilt about the C90–C270
/// axis, rows at ψ = 90° and 270°, a roll), so the general frame of docs/FRAME.md runs too.
fn standard_variants() -> Vec<Scheme> {
    const C0_STREET: &str = "outdoor_roadway_os8988_60w_4000k.ies";
    [
        (30.0, 10.0, 0.0, 0.0, ArrangementKind::SingleLeft, None),
        (37.0, 8.0, 10.0, 0.0, ArrangementKind::SingleRight, None),
        (42.5, 12.0, 5.0, 0.0, ArrangementKind::Opposite, None),
        (33.0, 10.0, 0.0, 0.0, ArrangementKind::Staggered, None),
        (
            36.0,
            8.0,
            15.0,
            0.0,
            ArrangementKind::Opposite,
            Some(C0_STREET),
        ),
        (
            31.0,
            9.0,
            -5.0,
            2.0,
            ArrangementKind::Staggered,
            Some(C0_STREET),
        ),
        (
            34.0,
            10.0,
            0.0,
            0.0,
            ArrangementKind::SingleRight,
            Some(C0_STREET),
        ),
    ]
    .into_iter()
    .map(|(s, h, tilt, roll, kind, file)| {
        let mut spec = support::standard("M3");
        let a = &mut spec.arrangements[0];
        a.kind = kind;
        a.row.spacing_m = s;
        a.row.height_m = h;
        a.row.tilt_deg = tilt;
        a.row.roll_deg = roll;
        if let Some(f) = file {
            a.row.photometry = support::photometry(f);
        }
        scheme(spec)
    })
    .collect()
}

#[test]
fn fast_metrics_equal_full_evaluation_standard_case() {
    for sc in standard_variants() {
        let full = calc::evaluate(&sc, &Control::none()).unwrap();
        let fast = evaluate_metrics(&sc, Needs::default());
        same(&full, &fast);
    }
}

/// The scorer's AVX2 build of the kernels gives the baseline build's numbers bit for bit (the
/// same IEEE operations in the same order).
#[test]
fn avx2_kernels_equal_baseline_kernels() {
    use roadlux::calc::Isa;
    use roadlux::optimise::fast::evaluate_metrics_on;
    if !Isa::has_avx2() {
        eprintln!("this CPU has no AVX2: only the baseline kernels run here");
        return;
    }
    for sc in standard_variants() {
        let base = evaluate_metrics_on(Isa::Baseline, &sc, Needs::default());
        let avx2 = evaluate_metrics_on(Isa::Avx2, &sc, Needs::default());
        same(&base, &avx2);
    }
}

/// The evaluator's AVX2 build of its per-point kernels (`calc::evaluate_on`) gives the
/// baseline build's evaluation bit for bit: every grid value, TI position and metric (Debug
/// prints each f64 as its shortest round-trip text, so equal texts are equal bits).
#[test]
fn evaluator_avx2_equals_evaluator_baseline() {
    use roadlux::calc::{Isa, evaluate_on};
    if !Isa::has_avx2() {
        eprintln!("this CPU has no AVX2: only the baseline kernels run here");
        return;
    }
    for sc in standard_variants() {
        let base = evaluate_on(Isa::Baseline, &sc, &Control::none()).unwrap();
        let avx2 = evaluate_on(Isa::Avx2, &sc, &Control::none()).unwrap();
        assert_eq!(format!("{base:?}"), format!("{avx2:?}"));
    }
}

#[test]
fn fast_metrics_equal_full_evaluation_two_way_observers_from_traffic_side() {
    let mut spec = support::standard("M3");
    spec.rules.two_way_observers = roadlux::scheme::TwoWayObservers::FromTrafficSide;
    let sc = scheme(spec);
    let full = calc::evaluate(&sc, &Control::none()).unwrap();
    same(&full, &evaluate_metrics(&sc, Needs::default()));
}

/// The geometry sums of one layout, finished with other flux factors, equal the full
/// evaluation of the layout built with those flux factors (the optimiser shares one set of
/// sums between combinations that differ only in f_Φ).
#[test]
fn raw_sums_finished_with_other_flux_factors_equal_full_evaluation() {
    use roadlux::optimise::fast::{Raw, factors_of};
    let mut spec = support::standard("M3");
    spec.arrangements[0].kind = ArrangementKind::Opposite;
    spec.arrangements[0].row.tilt_deg = 5.0;
    let sc = scheme(spec.clone());
    let mut raw = Raw::luminance(&sc, Needs::default());
    raw.complete();
    for f in [0.55, 1.0, 1.37] {
        let mut sf = spec.clone();
        sf.arrangements[0].row.flux_factor = f;
        let sf = scheme(sf);
        let full = calc::evaluate(&sf, &Control::none()).unwrap();
        same(&full, &raw.finish(&factors_of(&sf)));
    }
}

/// Strips without a class that are not lit areas of D_P are skipped by the scorer: the plan
/// marks the two footways of the standard case (not with `EnergyAreas::All`), and with them
/// skipped everything compliance and energy read — the carriageway, its EIR, luminance, TI —
/// is still the full evaluation's, bit for bit, while the footways come out NaN.
#[test]
fn unclassed_strips_are_skipped_and_nothing_read_changes() {
    use roadlux::optimise::{EnergyAreas, Request, Spacing, Values, plan};
    let mut req = Request {
        base: support::standard("M4"),
        spacing: Spacing::Values(Values::List(vec![30.0])),
        ..Request::default()
    };
    let needs = plan(&req).unwrap().needs();
    assert_eq!(needs.skip_strips, 0b101, "footways 0 and 2 have no class");
    req.energy.areas = EnergyAreas::All;
    assert_eq!(plan(&req).unwrap().needs().skip_strips, 0);

    let sc = scheme(support::standard("M4"));
    let full = calc::evaluate(&sc, &Control::none()).unwrap();
    let fast = evaluate_metrics(&sc, needs);
    let (a, b) = (&full.carriageways[0], &fast.carriageways[0]);
    assert_eq!(a.worst, b.worst);
    assert_eq!(a.eir, b.eir);
    // the carriageway's own illuminance (D_P reads its Ē); E_sc/E_v are not needed by M4
    for (m, n) in [
        (&full.strips[1].metrics, &fast.strips[1].metrics),
        (
            &full.strips[1].metrics_initial,
            &fast.strips[1].metrics_initial,
        ),
    ] {
        assert_eq!((m.eav, m.emin, m.emax, m.uo), (n.eav, n.emin, n.emax, n.uo));
        assert_eq!((m.ehs_av, m.ehs_min), (n.ehs_av, n.ehs_min));
        assert!(n.esc_min.is_nan() && !needs.vertical);
    }
    for i in [0, 2] {
        assert!(fast.strips[i].metrics.eav.is_nan() && !full.strips[i].metrics.eav.is_nan());
    }
}
