//! Evaluator acceptance tests: TESTCASES.md part 1 (A1–A6, B) and part 2 (T4.8–T4.14, T4.21).
//! Expected values come from TESTCASES.md or from closed-form maths, never from our output.

#[path = "evaluator/support.rs"]
mod support;

use std::sync::Arc;

use roadlux::calc::{
    self, Calculator, Control, Observer, age_factor, evaluate, f_ti, illuminance_at, luminance_at,
};
use roadlux::photometry::Photometry;
use roadlux::scheme::{
    Direction, Orientation, Rules, Scheme, SchemeSpec, Side, State, StripSpec, centred_points,
    illuminance_n_across, longitudinal_n,
};
use roadlux::surface::Surface;
use support::*;

fn obs(x: f64, y: f64) -> Observer {
    Observer {
        x,
        y,
        z: 1.5,
        direction: Direction::PosX,
        lane: None,
    }
}

// ---------------------------------------------------------------- A1

#[test]
fn a1_horizontal_illuminance_cos3() {
    let s = road(
        12.0,
        2,
        table("R3"),
        vec![single(isotropic(), 0.0, 0.0, 10.0)],
        Rules::default(),
    );
    // closed form E = I cos³ε / H² and the rounded values of TESTCASES A1
    for (x, y, tan, expect) in [
        (0.0, 0.0, 0.0, 10.0000),
        (-10.0, 0.0, 1.0, 3.5355),
        (0.0, 10.0, 1.0, 3.5355),
        (-20.0, 0.0, 2.0, 0.8944),
    ] {
        let exact = 1000.0 / 100.0 / (1.0f64 + tan * tan).powf(1.5);
        let e = illuminance_at(&s, x, y, State::Maintained);
        assert!(
            rel(e, exact) < 1e-6,
            "E({x},{y}) = {e}, closed form {exact}"
        );
        assert!(
            (e - expect).abs() < 5e-5,
            "E({x},{y}) = {e}, TESTCASES {expect}"
        );
    }
}

// ---------------------------------------------------------------- A2

#[test]
#[allow(clippy::approx_constant)] // 0.3180 is a TESTCASES value, not 1/π
fn a2_luminance_on_table_nodes() {
    let cases = [
        ((-60.0, 0.0), (0.0, 0.0)),
        ((-60.0, 0.0), (-10.0, 0.0)),
        ((-60.0, 0.0), (10.0, 0.0)),
        ((-60.0, 10.0), (0.0, 10.0)),
        ((-60.0, 0.0), (-20.0, 0.0)),
    ];
    for (name, expect) in [
        ("R3", [0.2940, 0.3620, 0.1000, 0.1000, 0.3260]),
        ("C2", [0.3290, 0.3720, 0.1280, 0.1300, 0.3180]),
        ("R1", [0.6550, 0.3410, 0.2780, 0.2690, 0.1620]),
    ] {
        let s = road(
            12.0,
            2,
            table(name),
            vec![single(isotropic(), 0.0, 0.0, 10.0)],
            Rules::default(),
        );
        for (((ox, oy), (px, py)), e) in cases.iter().zip(expect) {
            let l = luminance_at(&s, *px, *py, &obs(*ox, *oy), State::Maintained);
            assert!(
                rel(l, e) < 1e-6,
                "{name}: L at ({px},{py}) from ({ox},{oy}) = {l}, expected {e}"
            );
        }
    }
}

// ---------------------------------------------------------------- A3 (Lambertian) and T4.11

#[test]
fn a3_t4_11_lambertian_identity_on_tan_nodes() {
    let q = 0.07;
    let s = road(
        12.0,
        2,
        Surface::Lambertian { q },
        vec![single(isotropic(), 0.0, 0.0, 10.0)],
        Rules::default(),
    );
    for tan in [0.0, 1.0, 3.0] {
        let (px, py) = (-10.0 * tan, 0.0);
        let l = luminance_at(&s, px, py, &obs(-60.0, 0.0), State::Maintained);
        let e = illuminance_at(&s, px, py, State::Maintained);
        assert!(rel(l, q * e) < 1e-12, "tan {tan}: L {l} vs Q·E {}", q * e);
    }
}

// ---------------------------------------------------------------- A4

#[test]
fn a4_other_illuminances() {
    // luminaire 8.5 m above the 1.5 m plane: H = 10
    let s = road(
        12.0,
        2,
        table("R3"),
        vec![single(isotropic(), 0.0, 0.0, 10.0)],
        Rules::default(),
    );
    let c = Calculator::new(&s);
    let p = c.illuminance(-8.5, 0.0);
    // E_sc facing the luminaire (curved face towards +x), closed form I(1+cos0)cos²ε sinε/(πH'²)
    let esc = 1000.0 * 2.0 * 0.5 * 0.5f64.sqrt() / (std::f64::consts::PI * 8.5 * 8.5);
    assert!(rel(p.esc_facing_pos_x[1], esc) < 1e-9);
    assert!((p.esc_facing_pos_x[1] - 3.1153).abs() < 5e-4);
    // facing away: 0
    assert!(p.esc_facing_neg_x[1].abs() < 1e-12);
    let ev = 1000.0 * 0.5f64.sqrt() * 0.5 / (8.5 * 8.5);
    assert!(rel(p.ev_facing_pos_x[1], ev) < 1e-9);
    assert!((p.ev_facing_pos_x[1] - 4.8935).abs() < 5e-4);
    assert_eq!(p.ev_facing_neg_x[1], 0.0);
    // E_hs at ground, P = (−10, 0, 0): I(1 + cos ε)/(4d²)
    let p = c.illuminance(-10.0, 0.0);
    let ehs = 1000.0 * (1.0 + 0.5f64.sqrt()) / (4.0 * 200.0);
    assert!(rel(p.ehs[1], ehs) < 1e-9);
    assert!((p.ehs[1] - 2.1339).abs() < 5e-4);
}

// ---------------------------------------------------------------- A5 and T4.1–T4.7

#[test]
fn a5_grid_geometry() {
    let r = Rules::default();
    for (s, n, d, first) in [
        (25.0, 10, 2.5, 1.25),
        (30.0, 10, 3.0, 1.5),
        (30.01, 11, 2.7282, 1.3641),
        (35.0, 12, 2.9167, 1.4583),
        (40.0, 14, 2.8571, 1.4286),
        (50.0, 17, 2.9412, 1.4706),
        (36.0, 12, 3.0, 1.5),
        (37.0, 13, 37.0 / 13.0, 37.0 / 26.0),
        (45.0, 15, 3.0, 1.5),
        (54.0, 18, 3.0, 1.5),
        (75.0, 25, 3.0, 1.5),
        (20.0, 10, 2.0, 1.0),
    ] {
        assert_eq!(longitudinal_n(s, &r), n, "S = {s}");
        let dd = s / n as f64;
        assert!((dd - d).abs() < 5e-5, "S = {s}: D {dd}");
        assert!((dd / 2.0 - first).abs() < 5e-5);
    }
    // scheme-level: field, transverse points, observers
    let s = road(
        7.0,
        2,
        table("R3"),
        vec![support::single(cosine(), 0.0, 0.0, 10.0)],
        Rules::default(),
    );
    let mut row = s.rows[0].spec.clone();
    row.k_range = None;
    let s = road(7.0, 2, table("R3"), vec![row], Rules::default());
    assert_eq!(s.field.n, 10);
    assert!((s.field.x(0) - 1.5).abs() < 1e-12);
    let strip = &s.strips[0];
    let ys = calc::luminance_points_across(strip, &s.rules);
    let expect = [0.5833, 1.75, 2.9167, 4.0833, 5.25, 6.4167];
    assert_eq!(ys.len(), 6);
    for (a, b) in ys.iter().zip(expect) {
        assert!((a - b).abs() < 5e-5);
    }
    let ob = calc::observers_of(&s, strip);
    assert_eq!(ob.len(), 2);
    for (o, y) in ob.iter().zip([1.75, 5.25]) {
        assert_eq!(
            (o.x, o.y, o.z, o.direction),
            (-60.0, y, 1.5, Direction::PosX)
        );
    }
    assert_eq!(illuminance_n_across(7.0, &s.rules), 5);
    assert_eq!(illuminance_n_across(2.0, &s.rules), 3);
    let yi = centred_points(0.0, 7.0, 5);
    for (a, b) in yi.iter().zip([0.7, 2.1, 3.5, 4.9, 6.3]) {
        assert!((a - b).abs() < 1e-12);
    }
    let y6 = centred_points(1.0, 3.0, illuminance_n_across(3.0, &s.rules));
    assert!((y6[0] - 1.5).abs() < 1e-12 && (y6[y6.len() - 1] - 3.5).abs() < 1e-12);
}

// ---------------------------------------------------------------- A6 and T4.21

#[test]
fn a6_ti_formulas() {
    let k = age_factor(23.0);
    assert!(rel(k, 9.86 * (1.0 + (23.0f64 / 66.4).powi(4))) < 1e-12);
    assert!((k - 10.0019).abs() < 5e-5);
    for (lav, expect) in [
        (0.5, 11.3172),
        (1.0, 6.5000),
        (2.0, 3.7333),
        (5.0, 1.7936),
        (10.0, 0.8467),
    ] {
        let exact = if lav <= 5.0 {
            65.0 * 0.1 / f64::powf(lav, 0.8)
        } else {
            95.0 * 0.1 / f64::powf(lav, 1.05)
        };
        let t = f_ti(0.1, lav).unwrap();
        assert!(rel(t, exact) < 1e-12);
        assert!((t - expect).abs() < 5e-5, "fTI(0.1, {lav}) = {t}");
    }
    // first TI position 2.75·(H − 1.5) before the field: −23.375 m for H = 10
    let mut row = support::single(cosine(), 0.0, 0.0, 10.0);
    row.k_range = None;
    let s = road(7.0, 2, table("R3"), vec![row], Rules::default());
    let ev = evaluate(&s, &Control::none()).unwrap();
    let ti = ev.carriageways[0].observers[0].ti.as_ref().unwrap();
    assert!((ti.positions[0].x + 23.375).abs() < 1e-12);
    assert_eq!(ti.positions.len(), 10);
    assert!((ti.positions[9].x - (-23.375 + 27.0)).abs() < 1e-12);
}

fn ti_scene(x: f64, y: f64, h: f64) -> Scheme {
    let mut r = support::single(isotropic(), x, y, h);
    r.orientation = Orientation::Rotation(0.0);
    road(7.0, 2, table("R3"), vec![r], Rules::default())
}

#[test]
fn t4_21_hand_calc_ti_anchor() {
    let s = ti_scene(50.0, 0.0, 10.0);
    let c = Calculator::new(&s);
    let mut screened = Vec::new();
    let eye = obs(0.0, 0.0);
    let (lv, n) = calc::ti::veiling_luminance(&c, &eye, &s.rules.ti, State::Initial, &mut screened);
    assert_eq!((n, screened.len()), (1, 0));
    // closed form: d, θ, E_eye = I cos θ / d², L_v = k·E/θ²
    let d = (50.0f64 * 50.0 + 8.5 * 8.5).sqrt();
    let theta = (8.5f64 / 50.0).atan().to_degrees() + 1.0;
    let e = 1000.0 * theta.to_radians().cos() / (d * d);
    let exact = age_factor(23.0) * e / (theta * theta);
    assert!(rel(lv, exact) < 1e-9, "{lv} vs {exact}");
    assert!((lv - 0.033705).abs() < 5e-7);
    assert!((f_ti(lv, 1.0).unwrap() - 2.191).abs() < 5e-4);
    assert!((f_ti(lv, 2.0).unwrap() - 1.258).abs() < 5e-4);
    assert!((f_ti(lv, 6.0).unwrap() - 0.488).abs() < 5e-4);
}

#[test]
fn a6_theta_limits_and_screening() {
    let rules = Rules::default();
    let eye = obs(0.0, 0.0);
    let lv_of = |x: f64, y: f64, h: f64| {
        let s = ti_scene(x, y, h);
        let c = Calculator::new(&s);
        let mut sc = Vec::new();
        let r = calc::ti::veiling_luminance(&c, &eye, &rules.ti, State::Initial, &mut sc);
        (r.0, r.1, sc.len())
    };
    // θ = atan(0.1/20) + 1° ≈ 1.29° < 1.5°: not counted
    assert_eq!(lv_of(20.0, 0.0, 1.6), (0.0, 0, 0));
    // to the side but within 60° and below the screen: counted
    let (lv, n, sc) = lv_of(30.0, 9.0, 10.0);
    assert!(n == 1 && lv > 0.0 && sc == 0);
    // far to the side: θ > 60°, not counted
    let s = Scheme::new(SchemeSpec {
        profile: vec![StripSpec::carriageway_with("c", 60.0, 2, "R3", table("R3"))],
        rows: vec![{
            let mut r = support::single(isotropic(), 20.0, 59.0, 10.0);
            r.orientation = Orientation::Rotation(0.0);
            r
        }],
        ..Default::default()
    })
    .unwrap();
    let c = Calculator::new(&s);
    let mut sc = Vec::new();
    assert_eq!(
        calc::ti::veiling_luminance(&c, &eye, &rules.ti, State::Initial, &mut sc),
        (0.0, 0)
    );
    // above 20°: screened
    assert_eq!(lv_of(10.0, 0.0, 10.0), (0.0, 0, 1));
}

// ---------------------------------------------------------------- T4.8–T4.13

#[test]
fn t4_8_cos3_law_with_mf() {
    let mut r = support::single(uniform_lower(), 0.0, 0.0, 10.0);
    r.maintenance_factor = 0.8;
    let s = road(12.0, 2, table("R3"), vec![r], Rules::default());
    for (x, y, e) in [(0.0, 0.0, 8.000), (0.0, 10.0, 2.8284), (5.0, 0.0, 5.7243)] {
        let tan2 = (x * x + y * y) / 100.0;
        let exact = 0.8 * 1000.0 / 100.0 / (1.0f64 + tan2).powf(1.5);
        let v = illuminance_at(&s, x, y, State::Maintained);
        assert!(rel(v, exact) < 1e-9);
        assert!((v - e).abs() < 5e-5, "E({x},{y}) = {v}");
        assert!(rel(illuminance_at(&s, x, y, State::Initial), exact / 0.8) < 1e-9);
    }
}

#[test]
fn t4_9_t4_10_luminance_beta_0_and_180() {
    let mut r = support::single(uniform_lower(), 0.0, 0.0, 10.0);
    r.maintenance_factor = 0.9;
    let s = road(12.0, 2, table("R3"), vec![r], Rules::default());
    let l = luminance_at(&s, -20.0, 0.0, &obs(-80.0, 0.0), State::Maintained);
    assert!(rel(l, 0.9 * 1000.0 * 0.0326 / 100.0) < 1e-9 && (l - 0.29340).abs() < 1e-9);
    let l = luminance_at(&s, 20.0, 0.0, &obs(-40.0, 0.0), State::Maintained);
    assert!(rel(l, 0.9 * 1000.0 * 0.0038 / 100.0) < 1e-9 && (l - 0.03420).abs() < 1e-9);
}

fn half_plane() -> Arc<Photometry> {
    // intensity only for 0° < C < 180° (street side at C90)
    Arc::new(Photometry::analytic("half", |c, g| {
        if c > 0.0 && c < 180.0 && g <= 90.0 {
            1000.0
        } else {
            0.0
        }
    }))
}

#[test]
fn t4_12_facing() {
    for (side, lit, dark) in [(Side::PosY, 5.0, -5.0), (Side::NegY, -5.0, 5.0)] {
        let mut r = support::single(half_plane(), 0.0, 0.0, 10.0);
        r.orientation = Orientation::Facing { side };
        r.street_side_c_deg = Some(90.0);
        let s = road(12.0, 2, table("R3"), vec![r], Rules::default());
        assert!(
            illuminance_at(&s, 0.0, lit, State::Maintained) > 0.0,
            "{side:?}"
        );
        assert_eq!(
            illuminance_at(&s, 0.0, dark, State::Maintained),
            0.0,
            "{side:?}"
        );
    }
}

#[test]
fn t4_13_tilt_moves_a_cone_across() {
    let cone = Arc::new(Photometry::analytic("10° cone", |_, g| {
        if g <= 10.0 { 1000.0 } else { 0.0 }
    }));
    let at = |tilt: f64| {
        let mut r = support::single(cone.clone(), 0.0, 0.0, 10.0);
        r.tilt_deg = tilt;
        let s = road(12.0, 2, table("R3"), vec![r], Rules::default());
        illuminance_at(&s, 0.0, 4.0, State::Maintained)
    };
    assert_eq!(at(0.0), 0.0);
    assert!(at(15.0) > 0.0);
}

#[test]
fn t4_14_ti_flux_law() {
    let eval_at = |ff: f64| {
        let mut r = roadlux::scheme::RowSpec::new(cosine(), -1.0, 35.0, 10.0);
        r.maintenance_factor = 0.8;
        r.flux_factor = ff;
        let s = road(7.0, 2, table("R3"), vec![r], Rules::default());
        evaluate(&s, &Control::none()).unwrap()
    };
    let (a, b) = (eval_at(0.5), eval_at(1.0));
    let (wa, wb) = (a.carriageways[0].worst, b.carriageways[0].worst);
    assert!(wb.lav <= 5.0);
    assert!(rel(wb.ti.unwrap() / wa.ti.unwrap(), 2f64.powf(0.2)) < 1e-9);
    assert!(rel(wb.uo, wa.uo) < 1e-12);
    assert!(rel(wb.lav, 2.0 * wa.lav) < 1e-12);
}

// ---------------------------------------------------------------- B

fn scenario_b(p: Arc<Photometry>, surface: Surface) -> roadlux::calc::Evaluation {
    let r = roadlux::scheme::RowSpec::new(p, 0.0, 30.0, 10.0);
    let s = road(7.0, 2, surface, vec![r], Rules::default());
    evaluate(&s, &Control::none()).unwrap()
}

const B_E: [[f64; 5]; 10] = [
    [9.6775, 8.9923, 7.8266, 6.4672, 5.1519],
    [7.0970, 6.6702, 5.9269, 5.0299, 4.1260],
    [4.3861, 4.1862, 3.8269, 3.3720, 2.8862],
    [2.7327, 2.6441, 2.4800, 2.2627, 2.0171],
    [2.0154, 1.9663, 1.8736, 1.7467, 1.5972],
    [2.0154, 1.9663, 1.8736, 1.7467, 1.5972],
    [2.7327, 2.6441, 2.4800, 2.2627, 2.0171],
    [4.3861, 4.1862, 3.8269, 3.3720, 2.8862],
    [7.0970, 6.6702, 5.9269, 5.0299, 4.1260],
    [9.6775, 8.9923, 7.8266, 6.4672, 5.1519],
];

const B_L1: [[f64; 6]; 10] = [
    [0.37770, 0.34670, 0.29216, 0.23925, 0.19898, 0.16452],
    [0.32419, 0.29639, 0.24790, 0.20240, 0.16889, 0.14114],
    [0.27430, 0.24390, 0.19637, 0.15948, 0.13267, 0.11071],
    [0.25886, 0.22848, 0.17775, 0.14190, 0.11572, 0.09710],
    [0.26901, 0.23567, 0.18480, 0.14450, 0.11280, 0.09352],
    [0.29372, 0.25765, 0.20136, 0.15924, 0.12674, 0.10125],
    [0.33022, 0.29001, 0.22241, 0.17952, 0.14332, 0.11574],
    [0.36679, 0.32756, 0.26937, 0.21909, 0.16901, 0.12863],
    [0.39713, 0.35798, 0.30353, 0.24347, 0.19664, 0.15762],
    [0.40437, 0.36647, 0.30906, 0.25655, 0.21069, 0.17091],
];

const B_L2: [[f64; 6]; 10] = [
    [0.34898, 0.36018, 0.32808, 0.26805, 0.21175, 0.17255],
    [0.29889, 0.31157, 0.28511, 0.23152, 0.18428, 0.14958],
    [0.25146, 0.26061, 0.23540, 0.18541, 0.14901, 0.12065],
    [0.23940, 0.24764, 0.21787, 0.16801, 0.13201, 0.10671],
    [0.25086, 0.25460, 0.22170, 0.17207, 0.13207, 0.10360],
    [0.27638, 0.27924, 0.23848, 0.18386, 0.14448, 0.11330],
    [0.31271, 0.31001, 0.25922, 0.20106, 0.15952, 0.12529],
    [0.35057, 0.34602, 0.29981, 0.23969, 0.18654, 0.13905],
    [0.38195, 0.37384, 0.33085, 0.26449, 0.20962, 0.16601],
    [0.39101, 0.38285, 0.33333, 0.27521, 0.22126, 0.17811],
];

#[test]
fn b_cosine_emitter_r3() {
    let ev = scenario_b(cosine(), table("R3"));
    let st = &ev.strips[0];
    let m = st.metrics;
    assert_eq!(m, st.grids.metrics());
    assert!(rel(m.eav, 4.2784) < 0.005, "Ē {}", m.eav);
    assert!(rel(m.emin, 1.5972) < 0.005, "Emin {}", m.emin);
    assert!(rel(m.emax, 9.6775) < 0.005, "Emax {}", m.emax);
    assert!((m.uo - 0.3733).abs() < 0.005, "Uo(E) {}", m.uo);
    for (i, row) in B_E.iter().enumerate() {
        for (j, e) in row.iter().enumerate() {
            let v = st.grids.eh.at(i, j);
            assert!(rel(v, *e) < 0.005, "E[{i}][{j}] = {v}, expected {e}");
        }
    }
    let c = &ev.carriageways[0];
    for (o, (lav, uo, ul, ti), grid) in [
        (0usize, (0.2242, 0.4171, 0.6235, 6.03), &B_L1),
        (1usize, (0.2379, 0.4355, 0.5966, 4.53), &B_L2),
    ] {
        let r = &c.observers[o];
        let m = r.metrics;
        assert!(rel(m.lav, lav) < 0.02, "obs {o} Lav {}", m.lav);
        assert!((m.uo - uo).abs() < 0.01, "obs {o} Uo {}", m.uo);
        assert!((m.ul.unwrap() - ul).abs() < 0.01, "obs {o} Ul {:?}", m.ul);
        let t = r.ti.as_ref().unwrap().ti.unwrap();
        assert!(rel(t, ti) < 0.10, "obs {o} TI {t}");
        for (i, row) in grid.iter().enumerate() {
            for (j, l) in row.iter().enumerate() {
                let v = r.grid.at(i, j);
                assert!(rel(v, *l) < 0.02, "obs {o} L[{i}][{j}] = {v}, expected {l}");
            }
        }
    }
    let w = c.worst;
    assert!(rel(w.lav, 0.2242) < 0.02 && w.lav_observer == 0);
    assert!((w.uo - 0.4171).abs() < 0.01 && w.uo_observer == 0);
    assert!((w.ul.unwrap() - 0.5966).abs() < 0.01 && w.ul_observer == Some(1));
    assert!(rel(w.ti.unwrap(), 6.03) < 0.10 && w.ti_observer == Some(0));
}

#[test]
fn b_lambertian_lav_equals_q_times_e_on_luminance_grid() {
    let ev = scenario_b(cosine(), Surface::Lambertian { q: 0.07 });
    for o in &ev.carriageways[0].observers {
        assert!(
            (o.metrics.lav - 0.2999).abs() < 5e-5,
            "Lav {}",
            o.metrics.lav
        );
    }
}

#[test]
fn b_isotropic_variant() {
    let ev = scenario_b(isotropic(), table("R3"));
    let m = ev.strips[0].metrics;
    assert!(rel(m.eav, 5.6974) < 0.005, "Ē {}", m.eav);
    assert!(rel(m.emin, 3.1269) < 0.005);
    assert!((m.uo - 0.5488).abs() < 0.005);
    let c = &ev.carriageways[0];
    for (o, (lav, uo, ul, ti)) in [
        (0usize, (0.4540, 0.4716, 0.9043, 38.79)),
        (1, (0.5017, 0.5028, 0.8700, 30.18)),
    ] {
        let m = c.observers[o].metrics;
        assert!(rel(m.lav, lav) < 0.02, "obs {o} Lav {}", m.lav);
        assert!((m.uo - uo).abs() < 0.01, "obs {o} Uo {}", m.uo);
        assert!((m.ul.unwrap() - ul).abs() < 0.01, "obs {o} Ul {:?}", m.ul);
        let t = c.observers[o].ti.as_ref().unwrap().ti.unwrap();
        assert!(rel(t, ti) < 0.10, "obs {o} TI {t}");
    }
}

#[test]
#[ignore = "prints the scenario-B figures for the report"]
fn print_b_figures() {
    for (name, p) in [("cosine", cosine()), ("isotropic", isotropic())] {
        let ev = scenario_b(p, table("R3"));
        let m = ev.strips[0].metrics;
        println!(
            "{name}: Eav {:.4} Emin {:.4} Emax {:.4} Uo {:.4}",
            m.eav, m.emin, m.emax, m.uo
        );
        for o in &ev.carriageways[0].observers {
            let t = o.ti.as_ref().unwrap();
            println!(
                "  obs y {}: Lav {:.4} Uo {:.4} Ul {:.4} TI {:.2} Lv {:.4}",
                o.observer.y,
                o.metrics.lav,
                o.metrics.uo,
                o.metrics.ul.unwrap(),
                t.ti.unwrap(),
                t.lv
            );
        }
    }
}

// ---------------------------------------------------------------- α planes, Q0, real files

#[test]
fn informative_luminance_at_the_real_observation_angle() {
    use roadlux::surface::RTable;
    // planes α = 1° (R3) and α = 2° (R3 × 2): r at α ∈ [1°, 2°] is R3 × α (linear in α), so
    // the informative luminance is the α = 1° luminance × the point's real α (in degrees)
    let Surface::Table(r3) = table("R3") else {
        unreachable!()
    };
    let r3x2 = r3.scaled(2.0);
    let t = RTable::stack("R3 α 1/2", &[(1.0, &r3), (2.0, &r3x2)]).unwrap();
    let surface = Surface::Table(Arc::new(t));
    let observers = vec![(
        "c".into(),
        vec![
            roadlux::scheme::ObserverSpec {
                x: -60.0,
                y: 1.75,
                z: 1.5,
                direction: Direction::PosX,
            },
            // a truck driver: 2.5 m eye, 20 m before the field
            roadlux::scheme::ObserverSpec {
                x: -20.0,
                y: 1.75,
                z: 2.5,
                direction: Direction::PosX,
            },
        ],
    )];
    let rules = Rules {
        observers,
        ..Rules::default()
    };
    let s = road(
        7.0,
        2,
        surface,
        vec![roadlux::scheme::RowSpec::new(cosine(), 0.0, 30.0, 10.0)],
        rules,
    );
    let ev = evaluate(&s, &Control::none()).unwrap();
    for o in &ev.carriageways[0].observers {
        let ra = o.grid_real_alpha.as_ref().expect("table has α planes");
        for (i, &x) in o.grid.x.iter().enumerate() {
            for (j, &y) in o.grid.y.iter().enumerate() {
                let hd = ((x - o.observer.x).powi(2) + (y - o.observer.y).powi(2)).sqrt();
                let alpha = o.observer.z.atan2(hd).to_degrees().clamp(1.0, 2.0);
                let want = o.grid.at(i, j) * alpha;
                assert!(
                    rel(ra.at(i, j), want) < 1e-12,
                    "({x},{y}): {} vs {want}",
                    ra.at(i, j)
                );
            }
        }
    }
    // a 2-D table has no informative grid
    let ev = scenario_b(cosine(), table("R3"));
    assert!(ev.carriageways[0].observers[0].grid_real_alpha.is_none());
}

#[test]
fn declared_q0_scales_luminance_linearly() {
    let mk = |q0: Option<f64>| {
        let mut c = StripSpec::carriageway("c", 7.0, 2, "R3");
        c.q0 = q0;
        let s = Scheme::new(SchemeSpec {
            profile: vec![c],
            rows: vec![roadlux::scheme::RowSpec::new(cosine(), 0.0, 30.0, 10.0)],
            ..Default::default()
        })
        .unwrap();
        evaluate(&s, &Control::none()).unwrap().carriageways[0]
            .worst
            .lav
    };
    // STANDARDS §8.1: r_used = r_table × Q0 / Q0_nominal (0.07 for R3)
    assert!(rel(mk(Some(0.105)), 1.5 * mk(None)) < 1e-12);
}

fn fixture(name: &str) -> Arc<Photometry> {
    let path = format!(
        "{}/tests/fixtures/photometry/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).unwrap();
    Arc::new(
        roadlux::photometry::parse(&text, &Default::default())
            .unwrap()
            .photometry,
    )
}

#[test]
fn real_luminaires_evaluate_with_their_street_side() {
    for name in [
        "aec_italo1_5p5_s05_3.140-3m.ies",
        "outdoor_roadway_os8988_60w_4000k.ies",
        "son_tpp250_road_isym3_nonequidistant.ldt",
    ] {
        let p = fixture(name);
        let (c_street, _) = p.default_street_side_c();
        let mut row = roadlux::scheme::RowSpec::new(p, 0.0, 30.0, 10.0);
        row.maintenance_factor = 0.8;
        let s = road_with_footways(table("R3"), vec![row], Rules::default());
        assert_eq!(s.rows[0].street_side_c_deg, c_street, "{name}");
        let ev = evaluate(&s, &Control::none()).unwrap();
        let w = ev.carriageways[0].worst;
        assert!(
            w.lav > 0.0 && w.uo > 0.0 && w.ti.unwrap() > 0.0,
            "{name}: {w:?}"
        );
        // turned the wrong way round (street side towards the footway), the road gets less light
        let mut away = s.rows[0].spec.clone();
        away.orientation = Orientation::Facing { side: Side::NegY };
        away.street_side_c_deg = Some(c_street);
        let s2 = road_with_footways(table("R3"), vec![away], Rules::default());
        let ev2 = evaluate(&s2, &Control::none()).unwrap();
        assert!(
            ev2.strips[1].metrics.eav < ev.strips[1].metrics.eav,
            "{name}"
        );
    }
}

/// The inner EIR strips of a two-lane road (width = lane width, 3 points across) share their
/// points with the luminance grid, so the evaluator takes their E_h from the luminance pass.
/// Ē_inside must still be exactly the mean of `Calculator::eh` over the strip's points, bit for
/// bit: with the default windows (taken from the luminance pass) and with a luminance window
/// shorter than the illuminance window (computed again), and for a staggered pair of rows.
#[test]
fn eir_inner_strips_equal_the_direct_illuminance() {
    for towards in [5.0, 3.0] {
        for staggered in [false, true] {
            let rules = Rules {
                window_towards_h: towards,
                ..Rules::default()
            };
            let mut rows = vec![roadlux::scheme::RowSpec::new(cosine(), -0.5, 30.0, 10.0)];
            if staggered {
                let mut r = roadlux::scheme::RowSpec::new(cosine(), 7.5, 30.0, 9.0);
                r.x_offset_m = 15.0;
                r.maintenance_factor = 0.8;
                rows.push(r);
            }
            let s = road(7.0, 2, table("R3"), rows, rules);
            let ev = evaluate(&s, &Control::none()).unwrap();
            let c = Calculator::new(&s);
            let cw = &s.strips[ev.carriageways[0].strip];
            let w = 3.5;
            let n = illuminance_n_across(w, &s.rules);
            assert_eq!(
                n, s.rules.points_per_lane,
                "the case must share the lane points"
            );
            let mean = |y0: f64| {
                let (mut sum, mut count) = (0.0, 0);
                for i in 0..s.field.n {
                    for y in centred_points(y0, w, n) {
                        sum += c.eh(s.field.x(i), y)[1];
                        count += 1;
                    }
                }
                sum / count as f64
            };
            let eir = &ev.carriageways[0].eir;
            assert_eq!(eir.low_y.e_inside.to_bits(), mean(cw.y0).to_bits());
            assert_eq!(eir.high_y.e_inside.to_bits(), mean(cw.y1 - w).to_bits());
            assert_eq!(eir.low_y.e_outside.to_bits(), mean(cw.y0 - w).to_bits());
            assert!(eir.low_y.e_inside > 0.0 && eir.high_y.e_inside > 0.0);
        }
    }
}
