//! Property tests for the photometry model and readers (issue 2, "How it is checked").

use proptest::prelude::*;
use roadlux::photometry::symmetry::{fold, fold_angle, unfold};
use roadlux::photometry::*;

/// Strictly ascending angles from `start` by the given positive increments (0.5° grid, so no
/// two angles are closer than 0.5°).
fn ascending(start: f64, steps: &[u8]) -> Vec<f64> {
    let mut v = vec![start];
    for s in steps {
        let next = v[v.len() - 1] + 0.5 * f64::from(*s);
        v.push(next);
    }
    v
}

fn table_strategy() -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec(1u8..40, 0..10),
        0u8..60,
        prop::collection::vec(1u8..30, 0..12),
    )
        .prop_flat_map(|(cs, g0, gs)| {
            let c: Vec<f64> = ascending(0.0, &cs)
                .into_iter()
                .take_while(|&x| x < 360.0)
                .collect();
            let g: Vec<f64> = ascending(f64::from(g0), &gs)
                .into_iter()
                .take_while(|&x| x <= 180.0)
                .collect();
            let n = c.len() * g.len();
            (Just(c), Just(g), prop::collection::vec(0.0f64..1e5, n))
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// I(C, γ) returns the tabulated value, bit for bit, at every node (non-uniform axes).
    #[test]
    fn interpolation_is_exact_at_nodes((c, g, cd) in table_strategy()) {
        let t = IntensityTable::new(c, g, cd).unwrap();
        for (ic, &ci) in t.c_angles().iter().enumerate() {
            for (ig, &gi) in t.gamma_angles().iter().enumerate() {
                prop_assert_eq!(t.intensity(ci, gi), t.at(ic, ig));
            }
        }
    }

    /// Same on uniform grids (the O(1) fast path), including C given as C ± 360°.
    #[test]
    fn interpolation_is_exact_at_nodes_on_uniform_grids(
        nc in 1usize..73, ng in 2usize..182, seed in 0u64..1000
    ) {
        let c_step = 360.0 / nc as f64;
        let g_step = 180.0 / (ng - 1) as f64;
        let f = move |c: f64, g: f64| ((c * 7.1 + g * 3.3 + seed as f64) % 97.0) * 10.0;
        let t = IntensityTable::from_fn(c_step, g_step, f);
        for (ic, &ci) in t.c_angles().iter().enumerate() {
            for (ig, &gi) in t.gamma_angles().iter().enumerate() {
                prop_assert_eq!(t.intensity(ci, gi), t.at(ic, ig));
            }
        }
        // a whole turn changes nothing (C ± 360° loses the last bits of C, hence 1e-9)
        let (ci, gi) = (t.c_angles()[nc / 2], t.gamma_angles()[ng / 2]);
        let v = t.intensity(ci, gi);
        prop_assert!((t.intensity(ci + 360.0, gi) - v).abs() <= 1e-9 * v.max(1.0));
        prop_assert!((t.intensity(ci - 360.0, gi) - v).abs() <= 1e-9 * v.max(1.0));
    }

    /// Continuous across the 360°/0° seam and bounded by the neighbouring nodes everywhere.
    #[test]
    fn interpolation_is_continuous_and_bounded(
        (c, g, cd) in table_strategy(), x in 0.0f64..360.0, y in 0.0f64..180.0
    ) {
        let t = IntensityTable::new(c, g, cd).unwrap();
        let max = t.values().iter().cloned().fold(0.0, f64::max);
        let v = t.intensity(x, y);
        prop_assert!(v >= 0.0 && v <= max * (1.0 + 1e-12));
        let gy = t.gamma_angles()[0];
        let a = t.intensity(360.0 - 1e-9, gy);
        let b = t.intensity(0.0, gy);
        prop_assert!((a - b).abs() <= 1e-6 * max.max(1.0));
    }

    /// Unfolding a symmetric set of planes and folding it back gives the original planes;
    /// the unfolded table is symmetric under the mirror(s) of the symmetry.
    #[test]
    fn unfold_then_fold_is_identity(
        which in 0usize..3,
        inner in prop::collection::btree_set(1u16..179, 0..8),
        gs in prop::collection::vec(1u8..30, 1..10),
        vals in prop::collection::vec(0.0f64..1e4, 200),
        x in 0.0f64..360.0, y in 0.0f64..90.0,
    ) {
        let (sym, lo, hi) = [
            (Symmetry::C0C180, 0.0, 180.0),
            (Symmetry::C90C270, 90.0, 270.0),
            (Symmetry::Quadrant, 0.0, 90.0),
        ][which];
        let span = hi - lo;
        let mut c = vec![lo];
        for k in &inner {
            let a = lo + span * f64::from(*k) / 180.0;
            if a > c[c.len() - 1] && a < hi {
                c.push(a);
            }
        }
        c.push(hi);
        let g: Vec<f64> = ascending(0.0, &gs).into_iter().take_while(|&v| v <= 180.0).collect();
        let n = c.len() * g.len();
        prop_assume!(n <= vals.len());
        let cd = vals[..n].to_vec();
        let t = unfold(sym, &c, g, &cd).unwrap();
        let (c2, cd2) = fold(&t, sym);
        prop_assert_eq!(&c2, &c);
        prop_assert_eq!(&cd2, &cd);
        // mirror symmetry of the interpolated distribution
        let v = t.intensity(x, y);
        let m = t.intensity(fold_angle(sym, x), y);
        prop_assert!((v - m).abs() <= 1e-9 * v.abs().max(1.0), "{} vs {}", v, m);
    }

    /// Luminous flux is linear in the IES candela multiplier.
    #[test]
    fn flux_is_linear_in_the_multiplier(
        k in 0.01f64..100.0,
        vals in prop::collection::vec(0.0f64..5e3, 15),
    ) {
        let ies = |mult: f64| {
            let mut s = format!(
                "IESNA:LM-63-2002\nTILT=NONE\n1 -1 {mult} 5 3 1 2 0 0 0\n1 1 10\n0 30 60 90 120\n0 90 180\n"
            );
            for v in &vals {
                s.push_str(&format!("{v} "));
            }
            s
        };
        let f1 = parse_ies(&ies(1.0), &ParseOptions::default()).unwrap().photometry.derived().flux_lm;
        let fk = parse_ies(&ies(k), &ParseOptions::default()).unwrap().photometry.derived().flux_lm;
        prop_assert!((fk - k * f1).abs() <= 1e-9 * (k * f1).max(1e-9), "{} vs {}", fk, k * f1);
    }

    /// Arbitrary text never panics; a rejection always carries at least one error.
    #[test]
    fn arbitrary_text_never_panics(s in "\\PC{0,400}") {
        for r in [
            parse(&s, &ParseOptions::default()),
            parse_ies(&s, &ParseOptions::default()),
            parse_ldt(&s, &ParseOptions::default()),
        ] {
            if let Err(e) = r {
                prop_assert!(!e.report.errors.is_empty());
            }
        }
    }

    /// Numeric-looking garbage after a valid header never panics and errors name a line.
    #[test]
    fn numeric_garbage_never_panics(
        nums in prop::collection::vec(prop_oneof![
            Just("-1".to_string()), Just("0".to_string()), Just("1e308".to_string()),
            Just("nan".to_string()), Just("inf".to_string()), Just("360".to_string()),
            (-1000i64..100000).prop_map(|v| v.to_string()),
            (-1e6f64..1e6).prop_map(|v| v.to_string()),
        ], 0..60),
        ldt in any::<bool>(),
    ) {
        let body = nums.join(if ldt { "\n" } else { " " });
        let text = if ldt {
            format!("maker\n{body}")
        } else {
            format!("IESNA:LM-63-2002\n[TEST] x\nTILT=NONE\n{body}")
        };
        match parse(&text, &ParseOptions { tilt_data: None, tilt_angle_deg: Some(10.0) }) {
            Ok(p) => {
                let d = p.photometry.derived();
                prop_assert!(d.flux_lm.is_finite());
            }
            Err(e) => prop_assert!(e.report.errors.iter().all(|i| i.line.is_some())),
        }
    }
}
