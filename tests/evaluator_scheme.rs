//! Scheme validation (every problem named, before any work) and arrangements.

#[path = "evaluator/support.rs"]
mod support;

use roadlux::calc::{Control, evaluate};
use roadlux::scheme::{
    Arrangement, ArrangementKind, Direction, Limits, ObserverSpec, Orientation, RowSpec, Rules,
    Scheme, SchemeSpec, Side, State, StripKind, StripSpec, Traffic, TwoWayObservers,
};
use roadlux::surface::Surface;
use support::*;

fn resolver(name: &str) -> Option<Surface> {
    match name {
        "R3" => Some(table("R3")),
        _ => None,
    }
}

#[test]
fn bad_scheme_lists_every_problem_with_its_path() {
    let mut bad_row = RowSpec::new(cosine(), 100.0, 0.0, 1.0);
    bad_row.maintenance_factor = 1.5;
    let spec = SchemeSpec {
        profile: vec![
            StripSpec::other("fw", StripKind::Footway, -2.0),
            StripSpec::carriageway("c", 7.0, 0, "R9"),
        ],
        rows: vec![RowSpec::new(cosine(), 0.0, 30.0, 10.0), bad_row],
        arrangements: vec![],
        rules: Rules::default(),
    };
    let errs = Scheme::new_with(spec, Limits::default(), &resolver).unwrap_err();
    let paths: Vec<&str> = errs.iter().map(|e| e.path.as_str()).collect();
    for p in [
        "profile[0].width",
        "profile[1].lanes",
        "profile[1].surface",
        "rows[1].spacing",
        "rows[1].height",
        "rows[1].y",
        "rows[1].maintenance_factor",
    ] {
        assert!(paths.contains(&p), "missing {p} in {errs:#?}");
    }
    let msg = |p: &str| errs.iter().find(|e| e.path == p).unwrap().message.clone();
    assert!(msg("profile[1].surface").contains("R9"));
    assert!(msg("rows[1].height").contains("1.5"));
    assert!(msg("profile[0].width").contains("-2"));
}

#[test]
fn limits_refuse_before_work() {
    let spec = SchemeSpec {
        profile: vec![StripSpec::carriageway("c", 7.0, 2, "R3")],
        rows: vec![RowSpec::new(cosine(), 0.0, 30.0, 10.0)],
        ..Default::default()
    };
    let errs = Scheme::new_with(
        spec.clone(),
        Limits {
            max_points: 50,
            max_luminaires: 5,
            ..Limits::default()
        },
        &resolver,
    )
    .unwrap_err();
    // the point budget is checked first and names the largest factor (N from the spacing)
    assert!(
        errs.iter()
            .any(|e| e.message.contains("calculation points") && e.message.contains("exceed")),
        "{errs:?}"
    );
    let errs = Scheme::new_with(
        spec.clone(),
        Limits {
            max_luminaires: 5,
            ..Limits::default()
        },
        &resolver,
    )
    .unwrap_err();
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert_eq!(errs[0].path, "rows[0].spacing");
    assert!(errs[0].message.contains("luminaires in reach exceed"));
    assert!(Scheme::new_with(spec, Limits::default(), &resolver).is_ok());
}

#[test]
fn no_rows_and_empty_profile_are_refused() {
    let errs = Scheme::new(SchemeSpec::default()).unwrap_err();
    let paths: Vec<&str> = errs.iter().map(|e| e.path.as_str()).collect();
    assert!(paths.contains(&"profile") && paths.contains(&"rows"));
}

fn dual() -> Vec<StripSpec> {
    vec![
        StripSpec::carriageway_with("a", 7.0, 2, "R3", table("R3")),
        StripSpec::other("m", StripKind::Median, 2.0),
        StripSpec::carriageway_with("b", 7.0, 2, "R3", table("R3")),
    ]
}

fn arr(kind: ArrangementKind, overhang: f64) -> Arrangement {
    Arrangement {
        kind,
        carriageway: "a".into(),
        second_carriageway: Some("b".into()),
        row: RowSpec::new(cosine(), 0.0, 30.0, 10.0),
        overhang_m: overhang,
        setback_m: 0.5,
        arm_m: 1.5,
        pole_y_m: None,
    }
}

#[test]
fn arrangements_expand_to_rows() {
    let build = |kind| {
        Scheme::new(SchemeSpec {
            profile: dual(),
            arrangements: vec![arr(kind, 1.0)],
            ..Default::default()
        })
        .unwrap()
    };
    let s = build(ArrangementKind::SingleLeft);
    assert_eq!(s.rows.len(), 1);
    assert_eq!((s.rows[0].spec.y_m, s.rows[0].rotation_deg), (1.0, 0.0));
    let s = build(ArrangementKind::SingleRight);
    assert_eq!((s.rows[0].spec.y_m, s.rows[0].rotation_deg), (6.0, 180.0));
    let s = build(ArrangementKind::Opposite);
    assert_eq!(s.rows.len(), 2);
    assert_eq!(s.rows[1].spec.x_offset_m, 0.0);
    let s = build(ArrangementKind::Staggered);
    assert_eq!(s.rows[1].spec.x_offset_m, 15.0);
    let s = build(ArrangementKind::TwinCentral);
    // pole line at the median centre y = 8, arms 1.5 m: 6.5 facing −y, 9.5 facing +y
    assert_eq!(s.rows.len(), 2);
    assert_eq!((s.rows[0].spec.y_m, s.rows[0].rotation_deg), (6.5, 180.0));
    assert_eq!((s.rows[1].spec.y_m, s.rows[1].rotation_deg), (9.5, 0.0));
    let s = build(ArrangementKind::TwinCentralOpposite);
    assert_eq!(s.rows.len(), 4);
    assert_eq!(s.rows[2].spec.y_m, 1.0);
    assert_eq!(s.rows[3].spec.y_m, 15.0);
    // dual carriageway: observers only in their own lanes
    let ev = evaluate(&s, &Control::none()).unwrap();
    assert_eq!(ev.carriageways.len(), 2);
    for c in &ev.carriageways {
        let strip = &s.strips[c.strip];
        assert_eq!(c.observers.len(), 2);
        assert!(c.observers.iter().all(|o| strip.contains(o.observer.y)));
    }
}

#[test]
fn arrangement_errors_are_named() {
    let mut a = arr(ArrangementKind::SingleLeft, 1.0);
    a.carriageway = "zz".into();
    a.row.spacing_m = -3.0;
    let mut b = arr(ArrangementKind::TwinCentral, 1.0);
    b.second_carriageway = Some("m".into());
    let errs = Scheme::new(SchemeSpec {
        profile: dual(),
        arrangements: vec![a, b],
        ..Default::default()
    })
    .unwrap_err();
    let paths: Vec<&str> = errs.iter().map(|e| e.path.as_str()).collect();
    assert!(paths.contains(&"arrangements[0].carriageway"), "{errs:#?}");
    assert!(
        paths.contains(&"arrangements[1].second_carriageway"),
        "{errs:#?}"
    );
}

/// A scheme of the carriageway `c` alone under one row of the cosine luminaire (at y = 0,
/// 30 m apart, 10 m high), with `rules`.
fn under_one_row(c: StripSpec, rules: Rules) -> Scheme {
    Scheme::new(SchemeSpec {
        profile: vec![c],
        rows: vec![RowSpec::new(cosine(), 0.0, 30.0, 10.0)],
        rules,
        ..Default::default()
    })
    .unwrap()
}

#[test]
fn two_way_observers_from_traffic_side_and_custom_observers() {
    let mut c = StripSpec::carriageway_with("c", 7.0, 2, "R3", table("R3"));
    c.traffic = Traffic::TwoWay;
    let rules = Rules {
        two_way_observers: TwoWayObservers::FromTrafficSide,
        ..Rules::default()
    };
    let s = under_one_row(c.clone(), rules);
    let ev = evaluate(&s, &Control::none()).unwrap();
    let o = &ev.carriageways[0].observers;
    assert_eq!(
        (o[0].observer.direction, o[0].observer.x),
        (Direction::PosX, -60.0)
    );
    assert_eq!(
        (o[1].observer.direction, o[1].observer.x),
        (Direction::NegX, 90.0)
    );
    let ti = o[1].ti.as_ref().unwrap();
    assert!((ti.positions[0].x - (30.0 + 23.375)).abs() < 1e-12);

    let rules = Rules {
        observers: vec![(
            "c".into(),
            vec![ObserverSpec {
                x: -20.0,
                y: 2.0,
                z: 2.5,
                direction: Direction::PosX,
            }],
        )],
        ..Rules::default()
    };
    let s = under_one_row(c, rules);
    let ev = evaluate(&s, &Control::none()).unwrap();
    let o = &ev.carriageways[0].observers;
    assert_eq!(o.len(), 1);
    assert_eq!(o[0].observer.lane, Some(0));
    assert!(o[0].metrics.ul.is_some());
}

/// Observers looking both ways along one carriageway (two the same way, one the other way,
/// then the first way again) each get the luminance of their own window (STANDARDS.md §4.4):
/// every grid value of the evaluation, where the observers share one pass over the
/// luminaires and a window is reused between observers looking the same way, equals the
/// single-observer luminance at that point bit for bit.
#[test]
fn observers_looking_both_ways_get_their_own_windows() {
    let mut c = StripSpec::carriageway_with("c", 7.0, 2, "R3", table("R3"));
    c.traffic = Traffic::TwoWay;
    let eye = |x: f64, y: f64, direction| ObserverSpec {
        x,
        y,
        z: 1.5,
        direction,
    };
    let rules = Rules {
        observers: vec![(
            "c".into(),
            vec![
                eye(-60.0, 1.75, Direction::PosX),
                eye(-60.0, 5.25, Direction::PosX),
                eye(90.0, 5.25, Direction::NegX),
                eye(-40.0, 1.75, Direction::PosX),
            ],
        )],
        ..Rules::default()
    };
    let s = under_one_row(c, rules);
    let ev = evaluate(&s, &Control::none()).unwrap();
    let obs = &ev.carriageways[0].observers;
    assert_eq!(obs.len(), 4);
    let mut compared = 0;
    for o in obs {
        let g = &o.grid;
        for (i, &x) in g.x.iter().enumerate() {
            for (j, &y) in g.y.iter().enumerate() {
                let want = roadlux::calc::luminance_at(&s, x, y, &o.observer, State::Maintained);
                let got = g.values[i * g.y.len() + j];
                assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "{:?} at ({x}, {y})",
                    o.observer
                );
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 4 * 60);
}

#[test]
fn orientation_default_and_explicit_rotation_agree() {
    let mut r = RowSpec::new(cosine(), 7.0, 30.0, 10.0);
    r.orientation = Orientation::Facing { side: Side::NegY };
    r.street_side_c_deg = None;
    let s = road(7.0, 2, table("R3"), vec![r.clone()], Rules::default());
    assert_eq!(s.rows[0].rotation_deg, 180.0);
    assert_eq!(s.rows[0].street_side_c_deg, 90.0);
    r.orientation = Orientation::Rotation(180.0);
    let s2 = road(7.0, 2, table("R3"), vec![r], Rules::default());
    let (a, b) = (
        evaluate(&s, &Control::none()).unwrap(),
        evaluate(&s2, &Control::none()).unwrap(),
    );
    assert_eq!(
        a.carriageways[0].observers[0].grid,
        b.carriageways[0].observers[0].grid
    );
}

#[test]
fn cancel_stops_the_evaluation() {
    use std::sync::atomic::{AtomicBool, AtomicUsize};
    let s = road(
        7.0,
        2,
        table("R3"),
        vec![RowSpec::new(cosine(), 0.0, 30.0, 10.0)],
        Rules::default(),
    );
    let flag = AtomicBool::new(true);
    let ctl = Control {
        cancel: &flag,
        progress: None,
    };
    assert!(evaluate(&s, &ctl).is_err());
    let flag = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    let ctl = Control {
        cancel: &flag,
        progress: Some(&done),
    };
    assert!(evaluate(&s, &ctl).is_ok());
    // 60 luminance points + 50 illuminance points + 4 EIR strips × 10 × 3 points
    assert_eq!(done.load(std::sync::atomic::Ordering::Relaxed), 230);
}

#[test]
fn eir_and_sr_of_a_road_with_footways() {
    let s = road_with_footways(
        table("R3"),
        vec![RowSpec::new(cosine(), 2.0, 30.0, 10.0)],
        Rules::default(),
    );
    let ev = evaluate(&s, &Control::none()).unwrap();
    let e = &ev.carriageways[0].eir;
    assert_eq!(e.low_y.width_m, 3.5);
    assert_eq!(e.low_y.adjacent_strip.as_deref(), Some("fw-left"));
    assert_eq!(e.high_y.adjacent_strip.as_deref(), Some("fw-right"));
    assert!(e.low_y.eir > 0.0 && e.high_y.eir > 0.0);
    let sr = (e.low_y.e_outside + e.high_y.e_outside) / (e.low_y.e_inside + e.high_y.e_inside);
    assert!((e.sr - sr).abs() < 1e-15);
    assert_eq!(ev.strips.len(), 3);
}
