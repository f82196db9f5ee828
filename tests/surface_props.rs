//! Property tests of the r-table look-up, scaling and readers (issue 3).

use proptest::prelude::*;
use roadlux::surface::{
    self, AlphaPlane, LookupOptions, RInterpolation, RTable, Surface, UndefinedCells, fold_beta,
    parse, read_csv, read_radiance, write_csv, write_radiance,
};

fn builtin_name() -> impl Strategy<Value = &'static str> {
    prop::sample::select(surface::builtin_names().to_vec())
}

fn all_options() -> [LookupOptions; 4] {
    let mut out = [LookupOptions::default(); 4];
    let mut k = 0;
    for interpolation in [RInterpolation::Bilinear, RInterpolation::Quadratic] {
        for undefined in [UndefinedCells::Zero, UndefinedCells::ClampToLastDefined] {
            out[k] = LookupOptions {
                interpolation,
                undefined,
            };
            k += 1;
        }
    }
    out
}

/// A random table on a random grid: tan ε multiples of 0.05, β whole degrees, values r × 10⁴
/// with at most two decimals (the precision of the published tables), 1–3 α planes.
fn random_table() -> impl Strategy<Value = RTable> {
    (
        prop::collection::btree_set(0u32..=240, 2..8),
        prop::collection::btree_set(0u32..=180, 1..6),
        prop::collection::btree_set(0u32..=40, 1..4),
    )
        .prop_flat_map(|(tan, beta, alpha)| {
            let n = tan.len() * beta.len() * alpha.len();
            (
                Just(tan),
                Just(beta),
                Just(alpha),
                prop::collection::vec(0u32..=200_000, n),
            )
        })
        .prop_map(|(tan, beta, alpha, vals)| {
            let tan: Vec<f64> = tan.into_iter().map(|k| k as f64 / 20.0).collect();
            let beta: Vec<f64> = beta.into_iter().map(|b| b as f64).collect();
            let per = tan.len() * beta.len();
            let planes = alpha
                .into_iter()
                .enumerate()
                .map(|(k, a)| AlphaPlane {
                    alpha_deg: a as f64 / 4.0,
                    // v / 100 is r × 10⁴ with two decimals
                    r: vals[k * per..(k + 1) * per]
                        .iter()
                        .map(|&v| (v as f64 / 100.0) / 1e4)
                        .collect(),
                })
                .collect();
            RTable::new("random", tan, beta, planes).unwrap()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// At every node every interpolation gives the node value back, bit for bit (the clamp option
    /// changes only "not defined" cells, which are 0).
    #[test]
    fn lookup_is_exact_at_nodes(name in builtin_name(), i in 0usize..29, j in 0usize..20) {
        let t = surface::builtin(name).unwrap();
        let (te, b) = (t.tan_eps()[i], t.beta()[j]);
        let node = t.node(i, j);
        for o in all_options() {
            let v = t.r_with(b, te, &o);
            if node != 0.0 || o.undefined == UndefinedCells::Zero {
                prop_assert_eq!(v, node, "{} ({}, {}°) {:?}", name, te, b, o);
            } else {
                prop_assert!(v > 0.0, "clamped undefined cell must take the row's last value");
            }
        }
        prop_assert_eq!(t.r(b, te), node);
        prop_assert_eq!(t.r_alpha(b, te, 1.0), node);
    }

    /// r(β) = r(−β) = r(360° − β) = r(β + 360° k) (STANDARDS.md §1.3).
    #[test]
    fn folding_symmetry(name in builtin_name(), beta in 0.0f64..180.0, tan in 0.0f64..12.0, k in -3i32..4) {
        let t = surface::builtin(name).unwrap();
        let v = t.r(beta, tan);
        prop_assert_eq!(t.r(-beta, tan), v);
        // 360° − β rounds β by up to 2 ulp(360°) ≈ 1.2e-13°: r moves by that times its slope
        // in β (at most r_max over the smallest β gap), which near a "not defined" 0 cell is
        // large relative to r itself (R1, β 24.998°, tan ε 10.12 exceeded a purely relative
        // 1e-12 once)
        let r_max = t.reference_plane().r.iter().cloned().fold(0.0, f64::max);
        let gap = t.beta().windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
        let tol = 1e-12 * v.max(1e-6) + r_max / gap * 1.2e-13;
        prop_assert!((t.r(360.0 - beta, tan) - v).abs() <= tol);
        prop_assert!((t.r(beta + 360.0 * k as f64, tan) - v).abs() <= tol);
        let f = fold_beta(beta + 360.0 * k as f64);
        prop_assert!((0.0..=180.0).contains(&f));
    }

    /// Scaling to a measured Q0 multiplies every look-up by Q0_actual / Q0_nominal (§8.1).
    #[test]
    fn scaling_is_linear(name in builtin_name(), q in 0.01f64..0.5, beta in -400.0f64..400.0, tan in 0.0f64..12.5) {
        let t = surface::builtin(name).unwrap();
        let s = t.scaled_to_q0(q).unwrap();
        let k = q / t.q0_nominal.unwrap();
        for o in all_options() {
            let (a, b) = (t.r_with(beta, tan, &o), s.r_with(beta, tan, &o));
            // Scaling multiplies every node by k, so r scales by k up to rounding; the quadratic
            // (Lagrange) weights can be negative, so the rounding is a few hundred ulp, not one
            // (W4, quadratic, tan ε 6.34 gave 1.15e-14 relative: the saved regression case).
            prop_assert!((b - a * k).abs() <= 1e-12 * (a * k).max(1e-12), "{:?}: {} vs {}", o, b, a * k);
        }
        let d0 = surface::descriptors(&t);
        let d1 = surface::descriptors(&s);
        prop_assert!((d1.q0 - d0.q0 * k).abs() <= 1e-12 * d0.q0 * k);
    }

    /// Bilinear values stay within the four surrounding nodes; outside tan ε ≤ 12 they are 0.
    #[test]
    fn bilinear_is_bounded_by_its_cell(name in builtin_name(), beta in 0.0f64..180.0, tan in 0.0f64..14.0) {
        let t = surface::builtin(name).unwrap();
        let v = t.r(beta, tan);
        if tan > 12.0 {
            prop_assert_eq!(v, 0.0);
        } else {
            let ti = t.tan_eps().partition_point(|&x| x <= tan).clamp(1, 28) - 1;
            let bj = t.beta().partition_point(|&x| x <= beta).clamp(1, 19) - 1;
            let c = [t.node(ti, bj), t.node(ti, bj + 1), t.node(ti + 1, bj), t.node(ti + 1, bj + 1)];
            let lo = c.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = c.iter().cloned().fold(0.0, f64::max);
            prop_assert!(v >= lo - 1e-15 && v <= hi + 1e-15);
        }
    }

    /// A table with only the 1° plane is the 2-D table at every α.
    #[test]
    fn one_plane_table_ignores_alpha(name in builtin_name(), beta in 0.0f64..180.0, tan in 0.0f64..12.0, alpha in -10.0f64..100.0) {
        let t = surface::builtin(name).unwrap();
        for o in all_options() {
            prop_assert_eq!(t.r_alpha_with(beta, tan, alpha, &o), t.r_with(beta, tan, &o));
        }
        let s = Surface::Table(t.clone());
        prop_assert_eq!(s.r_alpha(beta, tan, alpha), s.r(beta, tan));
    }

    /// Between two planes r is a convex combination of the planes' values; outside, the end plane's.
    #[test]
    fn alpha_interpolation_is_between_planes(t in random_table(), beta in 0.0f64..180.0, tan in 0.0f64..12.0, alpha in 0.0f64..12.0) {
        let o = LookupOptions::default();
        let p = t.planes();
        let at = |k: usize| {
            let one = RTable::new("p", t.tan_eps().to_vec(), t.beta().to_vec(), vec![p[k].clone()]).unwrap();
            one.r(beta, tan)
        };
        let v = t.r_alpha_with(beta, tan, alpha, &o);
        let k = p.partition_point(|q| q.alpha_deg <= alpha);
        if k == 0 {
            prop_assert_eq!(v, at(0));
        } else if k == p.len() {
            prop_assert_eq!(v, at(p.len() - 1));
        } else {
            let (a, b) = (at(k - 1), at(k));
            prop_assert!(v >= a.min(b) - 1e-15 && v <= a.max(b) + 1e-15);
        }
    }

    /// CSV and Radiance writers read back to the same table (values to the files' precision,
    /// tan ε grids with ≤ 3 decimals exactly).
    #[test]
    fn writers_round_trip(t in random_table()) {
        let c = read_csv(&write_csv(&t)).unwrap();
        prop_assert_eq!(c.tan_eps(), t.tan_eps());
        prop_assert_eq!(c.beta(), t.beta());
        prop_assert_eq!(c.planes(), t.planes());
        let all_zero_end = |k: usize| t.planes()[k].r.iter().all(|&v| v == 0.0);
        if !all_zero_end(0) && !all_zero_end(t.planes().len() - 1) {
            let r = read_radiance(&write_radiance(&t, false)).unwrap();
            prop_assert_eq!(r.tan_eps(), t.tan_eps());
            prop_assert_eq!(r.beta(), t.beta());
            prop_assert_eq!(r.planes(), t.planes());
        }
    }

    /// The Lambertian surface is q·cos³ε everywhere (STANDARDS.md §2).
    #[test]
    fn lambertian_is_q_cos3(q in 0.0f64..1.0, beta in -720.0f64..720.0, tan in 0.0f64..50.0) {
        let s = Surface::Lambertian { q };
        let eps = tan.atan();
        prop_assert!((s.r(beta, tan) - q * eps.cos().powi(3)).abs() <= 1e-14);
    }

    /// Whatever the text, a reader returns Ok or an error with a line inside the text — no panic.
    #[test]
    fn parse_never_panics(text in "[-0-9.,e# \\n\\rtaRbl]{0,200}") {
        if let Err(e) = parse(&text) {
            prop_assert!(e.line >= 1 && e.line <= text.len() + 1);
        }
    }

    /// Single-byte mutations of a real fixture never panic either.
    #[test]
    fn mutated_fixture_never_panics(pos in 0usize..4000, byte in any::<u8>()) {
        let mut b = include_bytes!("fixtures/surface/radiance/r3-table.dat").to_vec();
        let p = pos % b.len();
        b[p] = byte;
        let text = String::from_utf8_lossy(&b);
        let _ = parse(&text);
        let mut c = include_bytes!("fixtures/surface/r3.rtb").to_vec();
        let p = pos % c.len();
        c[p] = byte;
        let _ = parse(&String::from_utf8_lossy(&c));
    }
}
