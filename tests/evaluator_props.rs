//! Property tests of the evaluator (issue 4 "How it is checked").

#[path = "evaluator/support.rs"]
mod support;

use std::sync::Arc;

use proptest::prelude::*;
use roadlux::calc::{Calculator, Control, Evaluation, Observer, evaluate};
use roadlux::photometry::{IntensityTable, Metadata, Photometry, SourceFormat, Symmetry};
use roadlux::scheme::{Direction, Orientation, RowSpec, Rules, Scheme, Side, State};
use roadlux::surface::Surface;
use support::*;

/// A road-like distribution symmetric about the C90–C270 plane (I(C) = I(180° − C)), brighter
/// towards the street side and along the road, cut off at 80°.
fn road_optic() -> Arc<Photometry> {
    Arc::new(Photometry::analytic("road optic", |c, g| {
        if g > 80.0 {
            return 0.0;
        }
        let (s, co) = c.to_radians().sin_cos();
        let gr = g.to_radians();
        800.0 * gr.cos() + 1200.0 * gr.sin().powi(2) * (0.6 + 0.4 * s) * (0.5 + 0.5 * co * co)
    }))
}

fn scheme(w: f64, lanes: usize, surface: Surface, rows: Vec<RowSpec>) -> Scheme {
    road(w, lanes, surface, rows, Rules::default())
}

fn row(y: f64, s: f64, h: f64, tilt: f64, side: Side, ff: f64) -> RowSpec {
    let mut r = RowSpec::new(road_optic(), y, s, h);
    r.tilt_deg = tilt;
    r.flux_factor = ff;
    r.maintenance_factor = 0.8;
    r.orientation = Orientation::Facing { side };
    r.street_side_c_deg = Some(90.0);
    r
}

fn all_finite(ev: &Evaluation) -> bool {
    let g = |g: &roadlux::calc::Grid| g.values.iter().all(|v| v.is_finite());
    ev.carriageways.iter().all(|c| {
        c.worst.lav.is_finite()
            && c.worst.uo.is_finite()
            && c.worst.ti.is_none_or(f64::is_finite)
            && c.eir.sr.is_finite()
            && c.observers.iter().all(|o| {
                g(&o.grid)
                    && g(&o.grid_initial)
                    && o.metrics.uo.is_finite()
                    && o.metrics.ul.is_none_or(f64::is_finite)
                    && o.ti
                        .as_ref()
                        .is_none_or(|t| t.lv.is_finite() && t.ti.is_none_or(f64::is_finite))
            })
    }) && ev.strips.iter().all(|s| {
        let m = s.metrics;
        g(&s.grids.eh)
            && g(&s.grids.ehs)
            && g(&s.grids.esc_facing_pos_x)
            && g(&s.grids.ev_facing_neg_x)
            && [m.eav, m.emin, m.emax, m.uo, m.ehs_uo, m.esc_min, m.ev_min]
                .iter()
                .all(|v| v.is_finite())
    })
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-12)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// A3: on a Lambertian road L = Q·E_h at every point, for any layout and photometry.
    #[test]
    fn lambertian_l_equals_q_eh(
        h in 4.0f64..15.0, s in 15.0f64..50.0, y in -2.0f64..2.0, tilt in 0.0f64..15.0,
        w in 5.0f64..12.0, lanes in 1usize..4, q in 0.02f64..0.2,
        px in -40.0f64..40.0, py in 0.0f64..1.0,
    ) {
        let sc = scheme(w, lanes, Surface::Lambertian { q }, vec![row(y, s, h, tilt, Side::PosY, 1.0)]);
        let c = Calculator::new(&sc);
        let obs = Observer { x: px - 60.0, y: w / 2.0, z: 1.5, direction: Direction::PosX, lane: None };
        // the luminance window is along the road only; the illuminance window is radial:
        // compare against E_h with every luminaire of the luminance window
        let (x, yy) = (px, py * w);
        let l = c.luminance(&Surface::Lambertian { q }, x, yy, &obs)[1];
        let mut e = 0.0;
        let r = &sc.rows[0];
        let att = roadlux::calc::Attitude::new(r.rotation_deg, r.tilt_delta_deg);
        let k0 = ((x - 5.0 * h - r.spec.x_offset_m) / s).ceil() as i64;
        let k1 = ((x + 12.0 * h - r.spec.x_offset_m) / s).floor() as i64;
        for k in k0..=k1 {
            let dx = x - k as f64 * s;
            let dy = yy - y;
            let (cc, g) = att.c_gamma([dx, dy, -h]);
            let i = r.spec.photometry.intensity(cc, g) * 0.8;
            let d2 = dx * dx + dy * dy + h * h;
            e += i * h / (d2 * d2.sqrt());
        }
        prop_assert!(close(l, q * e, 1e-9), "L {} vs Q·E {}", l, q * e);
        // and at every point of the luminance grid, with a finite row inside every window so
        // that the luminance and illuminance windows hold the same luminaires
        let rules = Rules { illum_window_h: 100.0, window_towards_h: 100.0, window_beyond_h: 100.0, ..Rules::default() };
        let mut finite_row = row(y, s, h, tilt, Side::PosY, 1.0);
        finite_row.k_range = Some((-3, 3));
        let sc = road(w, lanes, Surface::Lambertian { q }, vec![finite_row], rules);
        let c = Calculator::new(&sc);
        for xi in 0..sc.field.n {
            let x = sc.field.x(xi);
            for &yy in &roadlux::calc::luminance_points_across(&sc.strips[0], &sc.rules) {
                let l = c.luminance(&Surface::Lambertian { q }, x, yy, &obs)[1];
                let e = c.eh(x, yy)[1];
                prop_assert!(close(l, q * e, 1e-9), "L {} vs Q·E {} at ({}, {})", l, q * e, x, yy);
            }
        }
    }

    /// A layout mirrored across the road axis gives mirrored grids (observer lanes swap).
    #[test]
    fn mirrored_layout_gives_mirrored_grids(
        h in 5.0f64..14.0, s in 20.0f64..45.0, y in -1.5f64..1.5, tilt in 0.0f64..15.0,
        w in 6.0f64..11.0,
    ) {
        let a = evaluate(&scheme(w, 2, table("R3"), vec![row(y, s, h, tilt, Side::PosY, 1.0)]), &Control::none()).unwrap();
        let b = evaluate(&scheme(w, 2, table("R3"), vec![row(w - y, s, h, tilt, Side::NegY, 1.0)]), &Control::none()).unwrap();
        let (ca, cb) = (&a.carriageways[0], &b.carriageways[0]);
        for o in 0..2 {
            let ga = &ca.observers[o].grid;
            let gb = &cb.observers[1 - o].grid;
            let ny = ga.y.len();
            for i in 0..ga.x.len() {
                for j in 0..ny {
                    prop_assert!(close(ga.at(i, j), gb.at(i, ny - 1 - j), 1e-9),
                        "obs {} L[{}][{}] {} vs mirrored {}", o, i, j, ga.at(i, j), gb.at(i, ny - 1 - j));
                }
            }
            let (ta, tb) = (ca.observers[o].ti.as_ref().unwrap(), cb.observers[1 - o].ti.as_ref().unwrap());
            prop_assert!(close(ta.lv, tb.lv, 1e-9));
        }
        let (ea, eb) = (&a.strips[0].grids.eh, &b.strips[0].grids.eh);
        let ny = ea.y.len();
        for i in 0..ea.x.len() {
            for j in 0..ny {
                prop_assert!(close(ea.at(i, j), eb.at(i, ny - 1 - j), 1e-9));
            }
        }
    }

    /// T4.14: doubling the flux doubles L and E, multiplies TI by 2^0.2 (L̄ ≤ 5), keeps Uo.
    #[test]
    fn doubling_flux(h in 5.0f64..14.0, s in 20.0f64..45.0, y in -1.5f64..1.5, ff in 0.2f64..1.0) {
        let a = evaluate(&scheme(7.0, 2, table("R3"), vec![row(y, s, h, 5.0, Side::PosY, ff)]), &Control::none()).unwrap();
        let b = evaluate(&scheme(7.0, 2, table("R3"), vec![row(y, s, h, 5.0, Side::PosY, 2.0 * ff)]), &Control::none()).unwrap();
        for (oa, ob) in a.carriageways[0].observers.iter().zip(&b.carriageways[0].observers) {
            for (va, vb) in oa.grid.values.iter().zip(&ob.grid.values) {
                prop_assert!(close(2.0 * va, *vb, 1e-12));
            }
            prop_assert!(close(oa.metrics.uo, ob.metrics.uo, 1e-12));
            let (ta, tb) = (oa.ti.as_ref().unwrap().ti.unwrap(), ob.ti.as_ref().unwrap().ti.unwrap());
            if ob.metrics_initial.lav <= 5.0 && oa.metrics_initial.lav > 0.0 {
                prop_assert!(close(tb / ta, 2f64.powf(0.2), 1e-9), "TI ratio {}", tb / ta);
            }
        }
        prop_assert!(close(2.0 * a.strips[0].metrics.eav, b.strips[0].metrics.eav, 1e-12));
    }

    /// An opposite arrangement equals the sum of its two single-sided rows (L and E grids).
    #[test]
    fn opposite_is_sum_of_single_sides(h in 5.0f64..14.0, s in 20.0f64..45.0, over in -1.0f64..2.0, w in 6.0f64..12.0) {
        let left = row(over, s, h, 5.0, Side::PosY, 1.0);
        let right = row(w - over, s, h, 5.0, Side::NegY, 1.0);
        let both = evaluate(&scheme(w, 2, table("R3"), vec![left.clone(), right.clone()]), &Control::none()).unwrap();
        let l = evaluate(&scheme(w, 2, table("R3"), vec![left]), &Control::none()).unwrap();
        let r = evaluate(&scheme(w, 2, table("R3"), vec![right]), &Control::none()).unwrap();
        for o in 0..2 {
            let (gb, gl, gr) = (&both.carriageways[0].observers[o].grid, &l.carriageways[0].observers[o].grid, &r.carriageways[0].observers[o].grid);
            for i in 0..gb.x.len() {
                for j in 0..gb.y.len() {
                    prop_assert!(close(gb.at(i, j), gl.at(i, j) + gr.at(i, j), 1e-12));
                }
            }
        }
        let (eb, el, er) = (&both.strips[0].grids.eh, &l.strips[0].grids.eh, &r.strips[0].grids.eh);
        for i in 0..eb.x.len() {
            for j in 0..eb.y.len() {
                prop_assert!(close(eb.at(i, j), el.at(i, j) + er.at(i, j), 1e-12));
            }
        }
    }

    /// Results are bit-identical whatever the thread count.
    #[test]
    fn bit_identical_across_thread_counts(h in 5.0f64..14.0, s in 20.0f64..45.0, y in -1.5f64..1.5) {
        let sc = scheme(7.0, 2, table("R3"), vec![row(y, s, h, 5.0, Side::PosY, 1.0), row(7.0 - y, s, h, 5.0, Side::NegY, 1.0)]);
        let run = |n: usize| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap().install(|| evaluate(&sc, &Control::none()).unwrap());
        let (a, b, c) = (run(1), run(2), run(3));
        prop_assert_eq!(&a, &b);
        prop_assert_eq!(&a, &c);
    }
}

#[test]
fn no_nan_or_infinity_in_edge_cases() {
    // a point right under a luminaire, tan ε > 12 (wide windows), zero flux
    let rules = Rules {
        window_beyond_h: 20.0,
        window_towards_h: 20.0,
        ..Rules::default()
    };
    for ff in [0.0, 1.0] {
        let sc = road(
            7.0,
            2,
            table("R3"),
            vec![row(0.0, 30.0, 10.0, 5.0, Side::PosY, ff)],
            rules.clone(),
        );
        let ev = evaluate(&sc, &Control::none()).unwrap();
        assert!(all_finite(&ev), "flux factor {ff}");
        let c = Calculator::new(&sc);
        let obs = Observer {
            x: -60.0,
            y: 1.75,
            z: 1.5,
            direction: Direction::PosX,
            lane: Some(0),
        };
        for (x, y) in [(0.0, 0.0), (30.0, 0.0), (150.0, 0.0)] {
            let l = c.luminance(&table("R3"), x, y, &obs);
            let e = c.illuminance(x, y);
            assert!(
                l.iter()
                    .chain(&e.eh)
                    .chain(&e.ehs)
                    .chain(&e.esc_facing_pos_x)
                    .chain(&e.ev_facing_pos_x)
                    .all(|v| v.is_finite())
            );
        }
        if ff == 0.0 {
            let w = ev.carriageways[0].worst;
            assert_eq!((w.lav, w.uo, w.ti), (0.0, 0.0, Some(0.0)));
        }
    }
    // γ beyond the photometry: table measured only to 70°
    let t =
        IntensityTable::new(vec![0.0], vec![0.0, 35.0, 70.0], vec![1000.0, 900.0, 500.0]).unwrap();
    let p = Arc::new(Photometry {
        table: t,
        format: SourceFormat::Analytic,
        symmetry: Symmetry::Rotational,
        meta: Metadata::default(),
    });
    let sc = road(
        7.0,
        2,
        table("R3"),
        vec![RowSpec::new(p, 0.0, 30.0, 10.0)],
        Rules::default(),
    );
    let ev = evaluate(&sc, &Control::none()).unwrap();
    assert!(all_finite(&ev));
    // far from the luminaire (γ > 70°) nothing arrives
    assert_eq!(
        roadlux::calc::illuminance_at(&sc, 15.0, 40.0, State::Maintained),
        0.0
    );
}
