//! Road surfaces (issue 3): TESTCASES.md A2, A8, T2; Q0 with the CIE weights; the talk's C2;
//! round trips between the formats; the Radiance fixtures; α planes; malformed files.
//! Expected values come from TESTCASES.md, STANDARDS.md §8 and tables/SOURCES.md, never from
//! our own output. Fixtures: tests/fixtures/surface/ (tests never read ../shared).

use std::path::PathBuf;

use roadlux::surface::{
    self, Condition, LookupOptions, RInterpolation, RTable, Surface, SurfaceFormat, UndefinedCells,
    descriptors, descriptors_at_alpha, parse, parse_with, read_csv, read_radiance, read_rtb,
    write_csv, write_radiance,
};

fn fixture(rel: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn table(name: &str) -> std::sync::Arc<RTable> {
    surface::builtin(name).unwrap_or_else(|| panic!("built-in {name}"))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

// ---------------------------------------------------------------- A2

/// TESTCASES A2: one isotropic 1000 cd luminaire at H = 10 m, L = I·r/H² at table nodes.
#[test]
#[allow(clippy::approx_constant)] // C2's 0.3180 cd/m² is a luminance, not 1/π
fn a2_luminance_on_table_nodes_r3_c2_r1() {
    // (β, tan ε) of the five A2 points; "any" β at tan ε = 0 is checked at several β.
    let points = [(0.0, 1.0), (180.0, 1.0), (90.0, 1.0), (0.0, 2.0)];
    let expected = [
        ("R3", 0.2940, [0.3620, 0.1000, 0.1000, 0.3260]),
        ("C2", 0.3290, [0.3720, 0.1280, 0.1300, 0.3180]),
        ("R1", 0.6550, [0.3410, 0.2780, 0.2690, 0.1620]),
    ];
    let (i_cd, h) = (1000.0, 10.0);
    for (name, l0, ls) in expected {
        let s = Surface::builtin(name).unwrap();
        for beta in [0.0, 37.0, 90.0, 180.0, 333.0] {
            let l = i_cd * s.r(beta, 0.0) / (h * h);
            assert!(close(l, l0, 1e-12), "{name} tan 0 β {beta}: L = {l}");
        }
        for ((beta, tan), l_exp) in points.iter().zip(ls) {
            for opts in [
                LookupOptions::default(),
                LookupOptions {
                    interpolation: RInterpolation::Quadratic,
                    undefined: UndefinedCells::ClampToLastDefined,
                },
            ] {
                let l = i_cd * s.r_with(*beta, *tan, &opts) / (h * h);
                assert!(
                    close(l, l_exp, 1e-12),
                    "{name} β {beta} tan {tan} {opts:?}: L = {l}, expected {l_exp}"
                );
            }
        }
    }
}

// ---------------------------------------------------------------- A8 / T2 / Q0

#[test]
fn a8_s1_of_every_table_and_its_own_class() {
    // TESTCASES A8 (4 significant decimals for the dry tables, 3 for W3/W4).
    let s1 = [
        ("R1", 0.2473, 5e-5),
        ("R2", 0.5821, 5e-5),
        ("R3", 1.1088, 5e-5),
        ("R4", 1.5492, 5e-5),
        ("C1", 0.2442, 5e-5),
        ("C2", 0.9666, 5e-5),
        ("W3", 8.651, 5e-4),
        ("W4", 10.838, 5e-4),
    ];
    for (name, exp, tol) in s1 {
        let d = descriptors(&table(name));
        assert!(close(d.s1, exp, tol), "{name}: S1 = {}", d.s1);
        assert_eq!(d.class, Some(name), "{name} classified by S1 = {}", d.s1);
        assert!(d.q0_on_table_nodes);
    }
    assert_eq!(
        surface::builtin_names(),
        ["R1", "R2", "R3", "R4", "C1", "C2", "W3", "W4"]
    );
}

#[test]
fn a8_q0_close_to_the_numerical_solid_angle_mean() {
    // TESTCASES A8: numerical Q0 with a ±6 % tolerance (the CIE weights differ from a plain integral).
    for (name, q0) in [
        ("R1", 0.105),
        ("R2", 0.071),
        ("R3", 0.070),
        ("R4", 0.080),
        ("C1", 0.103),
        ("C2", 0.072),
    ] {
        let d = descriptors(&table(name));
        assert!((d.q0 / q0 - 1.0).abs() <= 0.06, "{name}: Q0 = {}", d.q0);
    }
}

#[test]
fn q0_of_every_builtin_within_0_002_of_its_class_value() {
    // Issue 3: CIE weights (tables/q0_weights.csv) against the class Q0 of STANDARDS.md §8.2.
    for name in surface::builtin_names() {
        let t = table(name);
        let class_q0 = surface::standard_q0(name).unwrap();
        assert_eq!(t.q0_nominal, Some(class_q0), "{name} nominal Q0");
        let d = descriptors(&t);
        assert!(
            (d.q0 - class_q0).abs() <= 0.002,
            "{name}: Q0 = {:.4}, class {class_q0}",
            d.q0
        );
    }
    // tables/SOURCES.md quotes the weighted Q0 of the dry tables to 4 decimals.
    for (name, q0) in [
        ("R1", 0.1012),
        ("R2", 0.0701),
        ("R3", 0.0700),
        ("R4", 0.0803),
        ("C1", 0.1001),
        ("C2", 0.0701),
    ] {
        let d = descriptors(&table(name));
        assert!(close(d.q0, q0, 5e-5), "{name}: Q0 = {:.5}", d.q0);
    }
}

#[test]
fn t2_r00_s1_shape_and_r3_beta0_column() {
    for (name, r00, s1_pub) in [
        ("R1", 655.0, 0.25),
        ("R2", 390.0, 0.58),
        ("R3", 294.0, 1.11),
        ("R4", 264.0, 1.55),
        ("C1", 770.0, 0.24),
        ("C2", 329.0, 0.97),
    ] {
        let t = table(name);
        let d = descriptors(&t);
        assert!(close(d.r00 * 1e4, r00, 1e-9), "{name} r(0,0)");
        assert!(close(d.s1, s1_pub, 0.006), "{name} S1 {}", d.s1);
        assert!(close(d.s2, d.q0 / d.r00, 1e-15));
        assert_eq!(t.tan_eps().len(), 29);
        assert_eq!(t.beta().len(), 20);
        assert!(t.is_standard_grid());
        assert_eq!(t.condition, Condition::Dry);
    }
    for w in ["W3", "W4"] {
        assert_eq!(table(w).condition, Condition::Wet);
    }
    let r3 = table("R3");
    let col = [
        294, 326, 344, 357, 362, 357, 353, 339, 326, 289, 253, 217, 190, 163, 145, 127, 113, 104,
        95, 87, 83, 78, 73, 69, 65, 62, 59, 56, 53,
    ];
    for (i, (&te, v)) in r3.tan_eps().iter().zip(col).enumerate() {
        assert!(close(r3.r(0.0, te) * 1e4, v as f64, 1e-9), "R3 β 0 row {i}");
    }
}

#[test]
fn t2_lookup_on_nodes_beyond_table_and_blank_cells() {
    let r3 = table("R3");
    assert!(close(r3.r(15.0, 1.0), 276e-4, 1e-15));
    assert!(close(r3.r(180.0, 2.0), 38e-4, 1e-15));
    // tan ε > 12 → 0
    assert_eq!(r3.r(0.0, 12.01), 0.0);
    assert_eq!(r3.r(0.0, 1e9), 0.0);
    assert_eq!(r3.r(0.0, f64::NAN), 0.0);
    assert_eq!(r3.r(0.0, -0.5), 0.0);
    // blank cell (tan 12, β 20°) → 0 by default, the row's last defined value (1.8 at β 15°) when clamped
    assert_eq!(r3.r(20.0, 12.0), 0.0);
    assert_eq!(r3.r(180.0, 12.0), 0.0);
    let clamp = LookupOptions {
        undefined: UndefinedCells::ClampToLastDefined,
        ..Default::default()
    };
    assert!(close(r3.r_with(180.0, 12.0, &clamp), 1.8e-4, 1e-15));
    // the known oddity stays: 3.5 at (9.5, 15°) between 3.2 and 2.4 is not smoothed
    assert!(close(r3.r(15.0, 9.5), 3.5e-4, 1e-15));
}

#[test]
fn scaling_to_a_measured_q0() {
    // STANDARDS.md §8.1: r_used = r_table × Q0_actual / Q0_standard.
    let r3 = table("R3");
    let s = r3.scaled_to_q0(0.09).unwrap();
    assert_eq!(s.q0_nominal, Some(0.09));
    assert!(close(s.r(0.0, 0.0), 294e-4 * 0.09 / 0.07, 1e-15));
    assert!(close(
        descriptors(&s).q0,
        descriptors(&r3).q0 * 0.09 / 0.07,
        1e-12
    ));
    assert!(close(descriptors(&s).s1, descriptors(&r3).s1, 1e-12));
    assert!(r3.scaled_to_q0(0.0).is_err());
    assert!(r3.scaled_to_q0(f64::NAN).is_err());
    let mut anon = (*r3).clone();
    anon.q0_nominal = None;
    assert!(anon.scaled_to_q0(0.07).is_err());
}

#[test]
fn builtin_names_are_case_insensitive_with_aliases() {
    assert!(surface::builtin("r3").is_some());
    assert!(surface::builtin("CIE C2").is_some());
    assert_eq!(surface::builtin("c2w4").unwrap().name, "W4");
    assert!(surface::builtin("R5").is_none());
    assert!(surface::builtin("").is_none());
    for n in surface::builtin_names() {
        let t = table(n);
        assert!(t.provenance.contains("df005744"), "{n}: {}", t.provenance);
    }
}

// ---------------------------------------------------------------- the talk's C2

#[test]
fn talk_c2_differs_from_c2_csv_in_exactly_the_three_listed_cells() {
    // tables/SOURCES.md: (tan 0.5, β 2°) 368 vs 365, (tan 3.5, β 2°) 168 vs 165,
    // (tan 11.5, β 0°) 44 vs 53 — talk value first, C2.csv second.
    let talk = parse(&fixture("tests/fixtures/surface/c2_talk.csv")).unwrap();
    let c2 = read_csv(&fixture("tables/C2.csv")).unwrap();
    assert_eq!(talk.tan_eps(), c2.tan_eps());
    assert_eq!(talk.beta(), c2.beta());
    let mut diffs = Vec::new();
    for (i, &te) in c2.tan_eps().iter().enumerate() {
        for (j, &b) in c2.beta().iter().enumerate() {
            let (a, c) = (talk.node(i, j) * 1e4, c2.node(i, j) * 1e4);
            if a != c {
                diffs.push((te, b, a.round(), c.round()));
            }
        }
    }
    assert_eq!(
        diffs,
        vec![
            (0.5, 2.0, 368.0, 365.0),
            (3.5, 2.0, 168.0, 165.0),
            (11.5, 0.0, 44.0, 53.0)
        ]
    );
    // and the built-in C2 is tables/C2.csv
    assert_eq!(c2.planes(), table("C2").planes());
}

// ---------------------------------------------------------------- round trips

#[test]
fn csv_to_radiance_to_csv_is_identical() {
    for name in surface::builtin_names() {
        let a = table(name);
        let rad = write_radiance(&a, false);
        assert_eq!(surface::detect_format(&rad), Some(SurfaceFormat::Radiance));
        let b = read_radiance(&rad).unwrap();
        assert!(b.dropped_padding_alpha.is_empty());
        let csv = write_csv(&b);
        let c = read_csv(&csv).unwrap();
        assert_eq!(c.tan_eps(), a.tan_eps(), "{name} tan ε");
        assert_eq!(c.beta(), a.beta(), "{name} β");
        assert_eq!(c.planes(), a.planes(), "{name} values");
        // with padding for Radiance parity: 0°/1°/90°, dropped again on a default read
        let padded = write_radiance(&a, true);
        let kept = parse_with(
            &padded,
            &surface::ParseOptions {
                keep_padding_planes: true,
            },
        )
        .unwrap();
        assert_eq!(kept.alphas().collect::<Vec<_>>(), [0.0, 1.0, 90.0]);
        let dropped = parse(&padded).unwrap();
        assert_eq!(dropped.dropped_padding_alpha, [0.0, 90.0]);
        assert_eq!(dropped.planes(), a.planes());
    }
}

#[test]
fn csv_metadata_round_trip() {
    let a = table("W3");
    let b = read_csv(&write_csv(&a)).unwrap();
    assert_eq!(b.name, "W3");
    assert_eq!(b.q0_nominal, Some(0.196));
    assert_eq!(b.condition, Condition::Wet);
    assert_eq!(b.class_system, a.class_system);
    assert_eq!(b.provenance, a.provenance);
    assert_eq!(b.planes(), a.planes());
}

#[test]
fn rtb_reads_to_the_same_model_as_r3_csv() {
    // tests/fixtures/surface/r3.rtb: written (by a script, not by us) from tables/R3.csv in the
    // documented RTable.v2 layout, β-major, CRLF line ends.
    let text = fixture("tests/fixtures/surface/r3.rtb");
    assert_eq!(surface::detect_format(&text), Some(SurfaceFormat::Rtb));
    let t = read_rtb(&text).unwrap();
    let r3 = table("R3");
    assert_eq!(t.name, "CIE R3");
    assert_eq!(t.condition, Condition::Dry);
    assert_eq!(t.q0_nominal, Some(0.07));
    assert_eq!(t.tan_eps(), r3.tan_eps());
    assert_eq!(t.beta(), r3.beta());
    assert_eq!(t.planes(), r3.planes());
    assert_eq!(descriptors(&t).class, Some("R3"));
    assert_eq!(parse(&text).unwrap().planes(), r3.planes());
}

// ---------------------------------------------------------------- Radiance fixtures

#[test]
fn radiance_fixtures_are_3d_with_the_csv_as_alpha_1_plane() {
    let pairs = [
        ("r1", "R1"),
        ("r2", "R2"),
        ("r3", "R3"),
        ("r4", "R4"),
        ("c1", "C1"),
        ("c2", "C2"),
        ("c2w3", "W3"),
        ("c2w4", "W4"),
    ];
    for (file, name) in pairs {
        let text = fixture(&format!("tests/fixtures/surface/radiance/{file}-table.dat"));
        assert_eq!(surface::detect_format(&text), Some(SurfaceFormat::Radiance));
        let csv = table(name);
        // as Radiance sees it: three planes α = 0°, 1°, 90°
        let full = parse_with(
            &text,
            &surface::ParseOptions {
                keep_padding_planes: true,
            },
        )
        .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(
            full.alphas().collect::<Vec<_>>(),
            [0.0, 1.0, 90.0],
            "{file}"
        );
        assert_eq!(full.reference_plane().alpha_deg, 1.0);
        assert_eq!(full.tan_eps(), csv.tan_eps(), "{file}: ε → tan ε");
        assert_eq!(full.beta(), csv.beta());
        assert_eq!(
            full.reference_plane().r,
            csv.reference_plane().r,
            "{file} cells"
        );
        // Radiance parity: r scales linearly to 0 towards the padding planes
        assert!(close(
            full.r_alpha(0.0, 0.0, 0.5),
            csv.r(0.0, 0.0) / 2.0,
            1e-15
        ));
        // default read: the padding planes are dropped, and said so
        let t = read_radiance(&text).unwrap();
        assert_eq!(t.dropped_padding_alpha, [0.0, 90.0], "{file}");
        assert!(t.notes.iter().any(|n| n.contains("padding")), "{file}");
        assert_eq!(t.planes(), csv.planes(), "{file}");
        assert_eq!(t.r_alpha(5.0, 1.0, 0.5), csv.r(5.0, 1.0));
    }
}

// ---------------------------------------------------------------- α planes

fn brdf1345() -> RTable {
    let p = |a: &str| read_csv(&fixture(&format!("tables/alpha/brdf1345_alpha{a}.csv"))).unwrap();
    let (a1, a3, a45) = (p("1"), p("3"), p("4p5"));
    RTable::stack("brdf1345", &[(1.0, &a1), (3.0, &a3), (4.5, &a45)]).unwrap()
}

#[test]
fn alpha_planes_linear_between_clamped_outside() {
    let t = brdf1345();
    let p = t.planes();
    assert_eq!(t.reference_plane().alpha_deg, 1.0);
    let (b, te) = (10.0, 0.75);
    let v = |k: usize| p[k].r[3 * 20 + 3]; // tan 0.75 is row 3, β 10° column 3
    assert_eq!(t.r_alpha(b, te, 1.0), v(0));
    assert_eq!(t.r_alpha(b, te, 3.0), v(1));
    assert_eq!(t.r_alpha(b, te, 4.5), v(2));
    assert!(close(t.r_alpha(b, te, 2.0), (v(0) + v(1)) / 2.0, 1e-15));
    assert!(close(
        t.r_alpha(b, te, 4.0),
        v(1) + (v(2) - v(1)) * 2.0 / 3.0,
        1e-15
    ));
    // never extrapolated
    assert_eq!(t.r_alpha(b, te, 0.2), v(0));
    assert_eq!(t.r_alpha(b, te, 10.0), v(2));
    assert_eq!(t.r(b, te), v(0));
}

#[test]
fn alpha_descriptors_follow_tables_sources() {
    // tables/SOURCES.md: S1 2.35 → 2.11 from 1° to 3°, Q0 ≈ 0.054 both; 4.5°: Q0 0.014, S1 0.38.
    let t = brdf1345();
    let d1 = descriptors_at_alpha(&t, 1.0);
    let d3 = descriptors_at_alpha(&t, 3.0);
    let d45 = descriptors_at_alpha(&t, 4.5);
    assert!(close(d1.s1, 2.35, 0.005), "S1(1°) {}", d1.s1);
    assert!(close(d3.s1, 2.11, 0.005), "S1(3°) {}", d3.s1);
    assert!(close(d45.s1, 0.38, 0.005), "S1(4.5°) {}", d45.s1);
    assert!(close(d1.q0, 0.054, 0.0015), "Q0(1°) {}", d1.q0);
    assert!(close(d3.q0, 0.054, 0.0015), "Q0(3°) {}", d3.q0);
    assert!(close(d45.q0, 0.014, 0.0015), "Q0(4.5°) {}", d45.q0);
    assert_eq!(descriptors(&t), d1);
}

#[test]
fn a_multi_plane_csv_round_trips() {
    let t = brdf1345();
    let text = write_csv(&t);
    let back = read_csv(&text).unwrap();
    assert_eq!(back.planes(), t.planes());
    let rad = read_radiance(&write_radiance(&t, true)).unwrap();
    assert_eq!(rad.planes(), t.planes());
    assert_eq!(rad.dropped_padding_alpha, [0.0, 90.0]);
}

#[test]
fn stacking_needs_equal_axes() {
    let r3 = table("R3");
    let small = read_csv("tan_gamma\\beta,0,90\n0,1,1\n1,1,1\n").unwrap();
    assert!(RTable::stack("x", &[(1.0, &r3), (3.0, &small)]).is_err());
    assert!(RTable::stack("x", &[(1.0, &r3), (1.0, &r3)]).is_err());
    assert!(RTable::stack("x", &[]).is_err());
}

// ---------------------------------------------------------------- malformed files

fn err_line(text: &str) -> (usize, String) {
    let e = parse(text).expect_err("must be refused");
    assert!(!e.message.is_empty());
    assert!(e.to_string().starts_with(&format!("line {}:", e.line)));
    (e.line, e.message)
}

#[test]
fn malformed_csv_names_the_line() {
    let good = fixture("tables/R3.csv");
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    // row at file line 6 (tan 1) loses a value
    lines[5] = lines[5].rsplit_once(',').unwrap().0.to_string();
    let (l, m) = err_line(&lines.join("\n"));
    assert_eq!(l, 6, "{m}");
    assert!(m.contains("19") && m.contains("20"), "{m}");

    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    lines[9] = lines[9].replacen(",", ",abc", 2); // "2,abc326,…"
    let (l, m) = err_line(&lines.join("\n"));
    assert_eq!(l, 10, "{m}");
    assert!(m.contains("abc"), "{m}");

    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    lines.swap(3, 4); // tan ε out of order
    assert_eq!(err_line(&lines.join("\n")).0, 5);

    assert_eq!(err_line("# only\n# comments, here\n").0, 1);
    assert_eq!(err_line("tan\\beta,0,90\n0,1,-1\n1,1,1\n").0, 2);
    assert_eq!(err_line("tan\\beta,0,200\n0,1,1\n1,1,1\n").0, 1);
    assert_eq!(err_line("tan\\beta,0,90\n0,1,1\n").0, 1);
    assert_eq!(err_line("tan\\beta,0,90\n0,1,1\n1,inf,1\n").0, 3);
}

#[test]
fn malformed_radiance_names_the_line() {
    let good = fixture("tests/fixtures/surface/radiance/c2-table.dat");
    // truncated: the last line is gone
    let cut: Vec<&str> = good.lines().collect();
    let (l, m) = err_line(&cut[..cut.len() - 1].join("\n"));
    assert!(m.contains("1740"), "{m}");
    assert_eq!(l, 58, "{m}"); // the data start after the β axis
    // a negative value on line 89 (the first row of the α = 1° block)
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    lines[88] = lines[88].replacen("329", "-329", 1);
    let (l, m) = err_line(&lines.join("\n"));
    assert_eq!(l, 89, "{m}");
    // a word among the numbers
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    lines[100] = lines[100].replacen("0", "x", 1);
    assert_eq!(err_line(&lines.join("\n")).0, 101);
    // extra data
    assert_eq!(
        err_line(&format!("{good}\n\n7 7\n")).0,
        good.lines().count() + 2
    );
    // wrong dimension count, bad axes
    assert_eq!(err_line("4\n0 0 1\n1\n").0, 1);
    assert_eq!(err_line("2\n0 0 2\n0\n90\n0 0 1\n0\n1 2\n").0, 2);
    assert_eq!(err_line("2\n0 0 2\n10\n5\n0 0 1\n0\n1 2\n").0, 2);
    assert_eq!(err_line("2\n0 0 2\n0\n45\n0 0 1\n270\n1 2\n").0, 5);
    assert_eq!(err_line("2\n0 0 2\n0\n45\n0 0 1\n0\n0 0\n").0, 7);
    assert_eq!(err_line("2\n0 0 99999999\n").0, 2);
    // a 2-D file is fine and taken as α = 1°
    let t = parse("2\n0 0 2\n0\n45\n0 0 1\n0\n100\n50\n").unwrap();
    assert_eq!(t.tan_eps(), [0.0, 1.0]);
    assert_eq!(t.reference_plane().alpha_deg, 1.0);
    assert!(close(t.r(0.0, 1.0), 0.005, 1e-15));
}

#[test]
fn malformed_rtb_names_the_line() {
    let good = fixture("tests/fixtures/surface/r3.rtb");
    let lines: Vec<&str> = good.lines().collect();
    let mut l = lines.clone();
    l[2] = "damp";
    assert_eq!(err_line(&l.join("\n")).0, 3);
    let mut l = lines.clone();
    l[3] = "x29";
    assert_eq!(err_line(&l.join("\n")).0, 4);
    let l = &lines[..lines.len() - 5];
    let (ln, m) = err_line(&l.join("\n"));
    assert!(m.contains("580"), "{m}");
    assert_eq!(ln, 56, "{m}"); // first value after q0 (line 55)
    let mut l = lines.clone();
    l[54] = "-0.07";
    assert_eq!(err_line(&l.join("\n")).0, 55);
    assert_eq!(read_rtb("RTable.v3\nx\ndry\n").unwrap_err().line, 1);
    assert_eq!(read_rtb("").unwrap_err().line, 1);
}

#[test]
fn unknown_formats_are_refused() {
    assert_eq!(err_line("").0, 1);
    assert_eq!(err_line("\n\nhello world\n").0, 3);
    assert_eq!(err_line("{\"json\": true}").0, 1);
}

#[test]
fn radiance_axes_given_as_begin_end_count() {
    // Radiance data-file axes: `beg end n` = n evenly spaced values (here α 1°, ε 0°/45°, β 0/90/180°).
    let t = parse("3\n1 1 1\n0 45 2\n0 180 3\n300 300 300\n200 100 50\n").unwrap();
    assert_eq!(t.alphas().collect::<Vec<_>>(), [1.0]);
    assert_eq!(t.tan_eps(), [0.0, 1.0]); // tan 45° = 1
    assert_eq!(t.beta(), [0.0, 90.0, 180.0]);
    assert!(close(t.r(90.0, 1.0), 100e-4, 1e-15));
    assert!(close(t.r(135.0, 0.5), (300.0 + 75.0) / 2.0 * 1e-4, 1e-15));
    // `#` comments are skipped
    let c =
        parse("# a comment\n3 # dims\n1 1 1\n0 45 2\n0 180 3\n300 300 300\n200 100 50\n").unwrap();
    assert_eq!(c.planes(), t.planes());
}
