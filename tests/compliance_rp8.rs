//! RP-8 metrics against closed-form values (STANDARDS.md §2, §5, §6.8): one isotropic
//! 1000 cd luminaire over a Lambertian road, where L = q·E_h whatever the observer
//! (TESTCASES A3), and L_v = 10·E_eye/θ² for the single luminaire.

use std::sync::Arc;

use roadlux::compliance::{self, Metric, MetricValues, rp8};
use roadlux::photometry::Photometry;
use roadlux::scheme::{Direction, RowSpec, Rules, Scheme, SchemeSpec, StripSpec, Traffic};
use roadlux::surface::Surface;

const I: f64 = 1000.0;
const H: f64 = 10.0;
const Q: f64 = 0.07;
const W: f64 = 8.0;

fn scheme(traffic: Traffic) -> Scheme {
    let mut row = RowSpec::new(
        Arc::new(Photometry::analytic("isotropic 1000 cd", |_, _| I)),
        0.0,
        30.0,
        H,
    );
    row.k_range = Some((0, 0));
    let mut cw = StripSpec::carriageway_with("c", W, 2, "lambert", Surface::Lambertian { q: Q });
    cw.traffic = traffic;
    Scheme::new(SchemeSpec {
        profile: vec![cw],
        rows: vec![row],
        arrangements: vec![],
        rules: Rules::default(),
    })
    .unwrap()
}

/// Closed form for point (x, y): L = q·I·H/d³ and, for the observer 83.07 m before the
/// point at 1.45 m looking at it, L_v = 10·I·cos θ/D²/θ² (θ in degrees).
fn expected_point(x: f64, y: f64, sigma: f64) -> (f64, f64) {
    let d2 = x * x + y * y + H * H;
    let l = Q * I * H / d2.powf(1.5);
    let eye = [x - sigma * 83.07, y, 1.45];
    let sight = [x - eye[0], 0.0, -eye[2]];
    let to_lum = [0.0 - eye[0], 0.0 - eye[1], H - eye[2]];
    let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let dot = sight.iter().zip(&to_lum).map(|(a, b)| a * b).sum::<f64>();
    let cos_t = dot / (n(sight) * n(to_lum));
    let theta = cos_t.acos().to_degrees();
    // The luminaire must be ahead of the eye and not hidden by the 20° roof screen.
    let ahead = sigma * (0.0 - eye[0]);
    assert!(ahead > 0.0 && (H - 1.45) < 20f64.to_radians().tan() * ahead);
    assert!((1.5..=60.0).contains(&theta));
    let big_d2 = n(to_lum).powi(2);
    let lv = 10.0 * I * cos_t / big_d2 / (theta * theta);
    (l, lv)
}

fn expected(traffic_sigma: [f64; 2]) -> (f64, f64, f64, f64) {
    // Field 0…30 m, N = 10 points at 1.5, 4.5 …; 2 lanes of 4 m, quarter points.
    let xs: Vec<f64> = (0..10).map(|i| 1.5 + 3.0 * i as f64).collect();
    let (mut sum, mut n, mut lmin, mut lmax, mut lvmax) = (0.0, 0.0, f64::MAX, 0.0f64, 0.0f64);
    for (lane, ys) in [[1.0, 3.0], [5.0, 7.0]].iter().enumerate() {
        for &y in ys {
            for &x in &xs {
                let (l, lv) = expected_point(x, y, traffic_sigma[lane]);
                sum += l;
                n += 1.0;
                lmin = lmin.min(l);
                lmax = lmax.max(l);
                lvmax = lvmax.max(lv);
            }
        }
    }
    (sum / n, lmin, lmax, lvmax)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    ((a - b) / b).abs() < tol
}

#[test]
fn one_way_matches_closed_form() {
    let s = scheme(Traffic::OneWay(Direction::PosX));
    let r = rp8::evaluate(&s, 0, &rp8::Rp8Params::default()).unwrap();
    assert_eq!(r.points.len(), 40);
    let (lavg, lmin, lmax, lvmax) = expected([1.0, 1.0]);
    assert!(close(r.lavg, lavg, 1e-12), "{} vs {lavg}", r.lavg);
    assert!(close(r.lmin, lmin, 1e-12));
    assert!(close(r.lmax, lmax, 1e-12));
    assert!(close(r.lavg_lmin, lavg / lmin, 1e-12));
    assert!(close(r.lmax_lmin, lmax / lmin, 1e-12));
    assert!(close(r.lv_max, lvmax, 1e-9), "{} vs {lvmax}", r.lv_max);
    assert!(close(r.lv_lavg, lvmax / lavg, 1e-9));
    assert!(r.not_evaluated.iter().any(|s| s.contains("STV")));
}

#[test]
fn two_way_observers_look_from_their_own_traffic_side() {
    // Lane 0 runs +x, lane 1 −x (STANDARDS-free engine convention, scheme::Traffic::TwoWay).
    let s = scheme(Traffic::TwoWay);
    let r = rp8::evaluate(&s, 0, &rp8::Rp8Params::default()).unwrap();
    let (lavg, _, _, lvmax) = expected([1.0, -1.0]);
    assert!(close(r.lavg, lavg, 1e-12));
    assert!(close(r.lv_max, lvmax, 1e-9), "{} vs {lvmax}", r.lv_max);
}

#[test]
fn checked_against_rp8_classes() {
    let s = scheme(Traffic::OneWay(Direction::PosX));
    let r = rp8::evaluate(&s, 0, &rp8::Rp8Params::default()).unwrap();
    let v: MetricValues = r.metric_values();
    assert_eq!(v.get(Metric::Rp8Lavg), Some(r.lavg));
    // One luminaire per 30 m at 1000 cd gives ≈ 0.4 cd/m² average but a very uneven road.
    let c = compliance::find_class(Some("ies_rp8_2025"), "Local-Low").unwrap();
    let chk = compliance::check(c, &v);
    let lavg_ok = r.lavg >= 0.3;
    let lavg_crit = chk
        .criteria
        .iter()
        .find(|k| k.metric == Metric::Rp8Lavg)
        .unwrap();
    assert_eq!(lavg_crit.pass, lavg_ok);
    assert_eq!(chk.criteria.len(), 4);
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let s = scheme(Traffic::TwoWay);
    let e = rp8::evaluate(&s, 3, &rp8::Rp8Params::default()).unwrap_err();
    assert_eq!(e[0].path, "strip");
    let p = rp8::Rp8Params {
        observer_distance_m: -1.0,
        points_per_lane: 0,
        ..Default::default()
    };
    let e = rp8::evaluate(&s, 0, &p).unwrap_err();
    let paths: Vec<&str> = e.iter().map(|e| e.path.as_str()).collect();
    assert!(paths.contains(&"rp8.observer_distance_m") && paths.contains(&"rp8.points_per_lane"));
}
