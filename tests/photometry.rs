//! Photometry acceptance tests: TESTCASES.md part 2, T1 (parsing, fluxes), T4.18/T4.19, T7
//! (cross-format twins), writers (round trip) and robustness. Fixtures are copies of
//! ../shared/photometry in tests/fixtures/photometry (see SOURCES.md there).

use roadlux::photometry::*;

fn fixture(name: &str) -> String {
    let path = format!(
        "{}/tests/fixtures/photometry/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn ok(name: &str) -> Parsed {
    parse(&fixture(name), &ParseOptions::default())
        .unwrap_or_else(|e| panic!("{name} should parse: {e}"))
}

fn flux(name: &str) -> f64 {
    ok(name).photometry.derived().flux_lm
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn has_warning(p: &Parsed, field: &str, text: &str) -> bool {
    p.report
        .warnings
        .iter()
        .any(|w| w.field == field && w.message.contains(text))
}

const GOOD: &[&str] = &[
    "acme_absolute_negative_lamps.ldt",
    "acme_multiple_lamp_sets_3.ldt",
    "aec_italo1_5p5_s05_3.140-3m.ies",
    "avad_srl_isym4.ldt",
    "bega_50975_isym1.ldt",
    "bega_50975_isym1_absolute.ies",
    "bhc_streetlight_test_isym2.ies",
    "bhc_streetlight_test_isym2.ldt",
    "bhc_streetlight_test_isym3.ies",
    "bhc_streetlight_test_isym3.ldt",
    "hella_ecolight_led_iesna91.ies",
    "interlab_ipt_fotometria1_gamma_gap.ies",
    "ledil_strada_2x2mxs_isym0_sim.ldt",
    "luxpy_test_noversion_header.ies",
    "outdoor_roadway_os8988_60w_4000k.ies",
    "philips_townguide_bdp100_two_lamp_sets.ldt",
    "rab_cled52n_bilateral_nonuniform_h.ies",
    "rab_halvs10l_bilateral_nonuniform_h.ies",
    "rab_prt70_posttop_quadrilateral.ies",
    "son_tpp250_road_isym3_nonequidistant.ldt",
    "synthetic_tilt_include_lm63_2002.ies",
    "trilux_9701sg_hit60_noversion_h90-270.ies",
];

// ---------------------------------------------------------------- T1: parse or reject

#[test]
fn t1_every_good_fixture_parses_with_the_right_format_and_symmetry() {
    let expect = |name: &str| -> (SourceFormat, Symmetry) {
        let f = if name.ends_with(".ldt") {
            SourceFormat::Eulumdat
        } else {
            SourceFormat::Ies
        };
        // symmetry from SOURCES.md / file headers (IES horizontal set, LDT Isym)
        let s = match name {
            n if n.contains("isym1") || n.starts_with("acme") => Symmetry::Rotational,
            n if n.contains("isym2") || n.contains("bilateral") => Symmetry::C0C180,
            n if n.contains("isym3") || n.contains("h90-270") || n.starts_with("philips") => {
                Symmetry::C90C270
            }
            n if n.contains("isym4") || n.contains("quadrilateral") || n.starts_with("luxpy") => {
                Symmetry::Quadrant
            }
            n if n.starts_with("synthetic_tilt") => Symmetry::Rotational,
            _ => Symmetry::None,
        };
        (f, s)
    };
    for name in GOOD {
        let p = ok(name);
        assert!(p.report.errors.is_empty());
        let (f, s) = expect(name);
        assert_eq!(p.photometry.format, f, "{name}");
        assert_eq!(p.photometry.symmetry, s, "{name}");
        let t = &p.photometry.table;
        assert_eq!(t.c_angles()[0], 0.0, "{name}");
        assert_eq!(*t.c_angles().last().unwrap(), 360.0, "{name}");
    }
}

#[test]
fn t1_3_lm63_2019_synthetics_are_rejected_naming_line_and_field() {
    // wrong identifier and the ballast/future/watts line missing (TESTCASES.md T1.3)
    let e = parse(
        &fixture("synthetic_lm63_2019_tilt_include.ies"),
        &ParseOptions::default(),
    )
    .unwrap_err();
    let err = &e.report.errors[0];
    assert_eq!(err.field, "ballast factor");
    assert_eq!(err.line, Some(10));
    assert!(e.report.warnings.iter().any(|w| w.field == "version"));
    // TILT=<file>: refused without the tilt data …
    let e = parse(
        &fixture("synthetic_lm63_2019_tilt_file.ies"),
        &ParseOptions::default(),
    )
    .unwrap_err();
    assert_eq!(e.report.errors[0].field, "TILT");
    assert_eq!(e.report.errors[0].line, Some(4));
    assert!(e.to_string().contains("line 4"));
    // … and with it, still refused for the missing ballast line
    let opts = ParseOptions {
        tilt_data: Some(fixture("tilt_profile.dat")),
        tilt_angle_deg: Some(30.0),
    };
    let e = parse(&fixture("synthetic_lm63_2019_tilt_file.ies"), &opts).unwrap_err();
    assert_eq!(e.report.errors[0].field, "ballast factor");
}

#[test]
fn t1_3_no_tilt_line_throws() {
    let e = parse("IESNA:LM-63-2002\n1 2 3\n", &ParseOptions::default()).unwrap_err();
    assert_eq!(e.report.errors[0].field, "TILT");
    assert!(e.report.errors[0].line.is_some());
}

// ---------------------------------------------------------------- T1.1 / T1.2 fluxes

#[test]
fn t1_1_photometric_toolbox_fluxes_within_0_1_percent() {
    for (name, expected) in [
        ("rab_prt70_posttop_quadrilateral.ies", 9217.18),
        ("rab_cled52n_bilateral_nonuniform_h.ies", 5834.2),
        ("rab_halvs10l_bilateral_nonuniform_h.ies", 828.32),
    ] {
        let f = flux(name);
        assert!(rel(f, expected) < 1e-3, "{name}: {f} vs {expected}");
    }
}

#[test]
fn t1_2_road_file_fluxes_within_0_5_percent() {
    for (name, expected) in [
        ("outdoor_roadway_os8988_60w_4000k.ies", 9155.4),
        ("aec_italo1_5p5_s05_3.140-3m.ies", 10580.0),
        ("interlab_ipt_fotometria1_gamma_gap.ies", 5608.2),
        ("hella_ecolight_led_iesna91.ies", 2074.5),
        ("trilux_9701sg_hit60_noversion_h90-270.ies", 5208.9),
        ("bhc_streetlight_test_isym2.ies", 6151.0),
        ("bhc_streetlight_test_isym3.ies", 6151.0),
        ("bega_50975_isym1_absolute.ies", 321.5),
    ] {
        let f = flux(name);
        assert!(rel(f, expected) < 5e-3, "{name}: {f} vs {expected}");
    }
}

#[test]
fn t1_2_what_a_parser_must_notice() {
    // AEC: absolute photometry, luminaire flux = integral, Imax ≈ 5 613.8 cd
    let aec = ok("aec_italo1_5p5_s05_3.140-3m.ies");
    assert!(aec.photometry.meta.absolute_photometry);
    assert_eq!(aec.photometry.meta.lamp_flux_lm, None);
    let d = aec.photometry.derived();
    assert_eq!(d.lor, None);
    assert!((d.imax_cd - 5613.8).abs() < 0.5, "{}", d.imax_cd);
    // Hella: lumens field wrong (1000 vs ≈ 2 070); 0–359 needs the 359→360 wrap (else ≈ 0.3 % low)
    let hella = ok("hella_ecolight_led_iesna91.ies");
    assert!(has_warning(&hella, "lumens per lamp", "per LED or wrong"));
    assert!(has_warning(&hella, "horizontal angle", "360"));
    assert!(rel(hella.photometry.derived().flux_lm, 2074.5) < 1e-3);
    assert_eq!(
        hella.photometry.meta.ies_version.as_deref(),
        Some("LM-63-1991")
    );
    // Trilux: no version line, 90–270 mirrored, multiplier 6.85, LOR ≈ 0.76
    let tri = ok("trilux_9701sg_hit60_noversion_h90-270.ies");
    assert_eq!(
        tri.photometry.meta.ies_version.as_deref(),
        Some("LM-63-1986")
    );
    let lor = tri.photometry.derived().lor.unwrap();
    assert!((lor - 0.76).abs() < 0.005, "{lor}");
    // BHC: the IES lumens field is per LED (102.52 lm for a 6 151 lm table)
    for n in [
        "bhc_streetlight_test_isym2.ies",
        "bhc_streetlight_test_isym3.ies",
    ] {
        assert!(has_warning(&ok(n), "lumens per lamp", "per LED"), "{n}");
    }
    // BEGA IES: a single horizontal angle ⇒ rotational
    let bega = ok("bega_50975_isym1_absolute.ies");
    assert_eq!(bega.photometry.symmetry, Symmetry::Rotational);
    // Interlab: the γ gap 130.5° → 180° is interpolated linearly, not zeroed
    let lab = ok("interlab_ipt_fotometria1_gamma_gap.ies").photometry;
    let g = lab.table.gamma_angles();
    assert_eq!(g[g.len() - 2], 130.5);
    assert_eq!(g[g.len() - 1], 180.0);
    let (a, b) = (lab.intensity(10.0, 130.5), lab.intensity(10.0, 180.0));
    let mid = lab.intensity(10.0, 155.25);
    assert!((mid - 0.5 * (a + b)).abs() <= 1e-9 * a.max(1.0));
}

#[test]
fn ldt_lamp_sets_and_absolute_lamp_count() {
    // set 1 scales cd/klm: Philips first set 9 408 lm
    let ph = ok("philips_townguide_bdp100_two_lamp_sets.ldt");
    assert_eq!(ph.photometry.meta.lamp_flux_lm, Some(9408.0));
    assert_eq!(ph.photometry.meta.lamp_sets.len(), 2);
    assert!(has_warning(&ph, "lamp sets", "set 1"));
    let acme = ok("acme_multiple_lamp_sets_3.ldt");
    assert_eq!(acme.photometry.meta.lamp_sets.len(), 3);
    assert_eq!(acme.photometry.meta.lamp_flux_lm, Some(500.0));
    // negative lamp count (−2) ⇒ absolute photometry, same cd/klm × |Φ|/1000 scaling
    let abs = ok("acme_absolute_negative_lamps.ldt");
    assert!(abs.photometry.meta.absolute_photometry);
    assert_eq!(abs.photometry.meta.lamp_flux_lm, None);
    assert_eq!(abs.photometry.derived().lor, None);
    assert_eq!(
        abs.photometry.table.values(),
        acme.photometry.table.values()
    );
    // the LDT header: dimensions in m, LORL, DFF, wattage
    let son = ok("son_tpp250_road_isym3_nonequidistant.ldt").photometry;
    assert_eq!(son.meta.dimensions_m, Some([0.617, 0.617, 0.825]));
    assert!((son.meta.declared_lor.unwrap() - 0.8442).abs() < 1e-12);
    assert_eq!(son.meta.input_watts, Some(276.0));
    // LOR from integration agrees with LORL 84.42 % within 2 % (no LORL warning)
    let lor = son.derived().lor.unwrap();
    assert!((lor - 0.8442).abs() < 0.02 * 0.8442, "{lor}");
}

// ---------------------------------------------------------------- T7 twins

fn node_agreement(ldt: &Photometry, ies: &Photometry, map_c: impl Fn(f64) -> f64, tol: f64) {
    let t = &ies.table;
    let mut n = 0;
    for (ic, &c) in t.c_angles().iter().enumerate() {
        for (ig, &g) in t.gamma_angles().iter().enumerate() {
            let a = t.at(ic, ig);
            let b = ldt.intensity(map_c(c), g);
            assert!(
                (a - b).abs() <= tol + 1e-4 * a,
                "C {c} γ {g}: IES {a} vs LDT {b}"
            );
            n += 1;
        }
    }
    assert!(n > 100);
}

#[test]
fn t7_twins_agree_at_common_nodes_and_in_flux() {
    // IES values carry 2 decimals (±0.005 cd), LDT cd/klm 3 decimals × 6.151 klm (±0.003 cd)
    let l2 = ok("bhc_streetlight_test_isym2.ldt").photometry;
    let i2 = ok("bhc_streetlight_test_isym2.ies").photometry;
    node_agreement(&l2, &i2, |c| c, 0.01);
    // The isym3 IES twin was written with H = 360° − C (luxpy's converter; invisible for the
    // C0–C180-symmetric isym2 pair): its H = 90° plane is the LDT's C = 270° plane.
    let l3 = ok("bhc_streetlight_test_isym3.ldt").photometry;
    let i3 = ok("bhc_streetlight_test_isym3.ies").photometry;
    node_agreement(&l3, &i3, |c| (360.0 - c) % 360.0, 0.01);
    // BEGA: IES 1 decimal (±0.05 cd)
    let lb = ok("bega_50975_isym1.ldt").photometry;
    let ib = ok("bega_50975_isym1_absolute.ies").photometry;
    node_agreement(&lb, &ib, |c| c, 0.06);
    for (l, i) in [(&l2, &i2), (&l3, &i3), (&lb, &ib)] {
        let (fl, fi) = (l.derived().flux_lm, i.derived().flux_lm);
        assert!(rel(fi, fl) < 5e-3, "{fl} vs {fi}");
    }
}

// ---------------------------------------------------------------- T4.18 / T4.19

#[test]
fn t4_18_lm63_bilateral_expands_to_0_360() {
    let text = "IESNA:LM-63-2002\n[TEST] T4.18\n[MANUFAC] inline\nTILT=NONE\n\
                1 -1 1 3 3 1 2 0 0 0\n1 1 10\n0 45 90\n0 90 180\n\
                100 80 10\n200 150 20\n300 250 30\n";
    let p = parse_ies(text, &ParseOptions::default())
        .unwrap()
        .photometry;
    assert_eq!(p.symmetry, Symmetry::C0C180);
    assert_eq!(p.table.c_angles(), &[0.0, 90.0, 180.0, 270.0, 360.0]);
    for g in [0.0, 20.0, 45.0, 60.0, 90.0] {
        assert_eq!(p.intensity(270.0, g), p.intensity(90.0, g));
        assert_eq!(p.intensity(225.0, g), p.intensity(135.0, g));
    }
    assert_eq!(p.intensity(270.0, 45.0), 150.0);
    assert_eq!(p.intensity(180.0, 90.0), 30.0);
    assert_eq!(p.intensity(0.0, 90.5), 0.0);
    assert!(p.meta.absolute_photometry);
}

#[test]
fn t4_19_ldt_isym1_cd_per_klm_times_flux() {
    let mut s = String::from("inline\n1\n1\n24\n15\n19\n5\nT4.19\nlum\n\n\n\n");
    for v in [
        "100", "0", "50", "100", "0", "0", "0", "0", "0", "100", "80", "1", "0",
    ] {
        s.push_str(v);
        s.push('\n');
    }
    s.push_str("1\n1\nLED\n2000\n3000\n80\n20\n");
    for _ in 0..10 {
        s.push_str("0.5\n");
    }
    for i in 0..24 {
        s.push_str(&format!("{}\n", i * 15));
    }
    for i in 0..19 {
        s.push_str(&format!("{}\n", i * 5));
    }
    for _ in 0..19 {
        s.push_str("100\n");
    }
    let p = parse(&s, &ParseOptions::default()).unwrap().photometry;
    assert_eq!(p.format, SourceFormat::Eulumdat);
    assert_eq!(p.symmetry, Symmetry::Rotational);
    for &v in p.table.values() {
        assert_eq!(v, 200.0);
    }
    for (c, g) in [
        (0.0, 0.0),
        (33.3, 12.5),
        (181.0, 44.4),
        (359.9, 89.9),
        (275.0, 90.0),
    ] {
        assert!((p.intensity(c, g) - 200.0).abs() < 200.0 * 1e-9, "{c} {g}");
    }
    assert_eq!(p.intensity(10.0, 95.0), 0.0);
}

// ---------------------------------------------------------------- TILT

#[test]
fn tilt_include_is_applied_at_the_given_angle() {
    let text = fixture("synthetic_tilt_include_lm63_2002.ies");
    let base = parse(&text, &ParseOptions::default()).unwrap();
    assert!(has_warning(&base, "TILT", "no tilt angle"));
    let base = base.photometry;
    // factors 1.0/0.9/0.8/1.0 at 0/45/90/180°; 67.5° is halfway between 0.9 and 0.8
    for (angle, factor) in [(0.0, 1.0), (45.0, 0.9), (67.5, 0.85), (135.0, 0.9)] {
        let opts = ParseOptions {
            tilt_data: None,
            tilt_angle_deg: Some(angle),
        };
        let p = parse(&text, &opts).unwrap().photometry;
        for (a, b) in p.table.values().iter().zip(base.table.values()) {
            assert!(
                (a - b * factor).abs() < 1e-9 * b.max(1.0),
                "{angle}: {a} vs {b}"
            );
        }
        assert_eq!(p.meta.tilt.as_ref().unwrap().applied.unwrap().0, angle);
    }
}

#[test]
fn tilt_file_is_used_only_when_supplied() {
    let text = "IESNA:LM-63-2002\n[TEST] t\n[MANUFAC] m\nTILT=profile.dat\n\
                1 1000 1 4 1 1 2 0.5 0.5 0.2\n1 1 10\n0 20 45 75\n0\n1200 900 500 220\n";
    let e = parse(text, &ParseOptions::default()).unwrap_err();
    assert_eq!(e.report.errors[0].line, Some(4));
    assert!(e.report.errors[0].message.contains("never opened"));
    let opts = ParseOptions {
        tilt_data: Some(fixture("tilt_profile.dat")),
        tilt_angle_deg: Some(30.0),
    };
    let p = parse(text, &opts).unwrap().photometry;
    // tilt_profile.dat: factors 1.0/0.5/0.2 at 0/30/60° ⇒ 0.5 at 30°
    assert_eq!(p.intensity(0.0, 0.0), 600.0);
    assert_eq!(p.intensity(0.0, 75.0), 110.0);
}

// ---------------------------------------------------------------- versions, detection

#[test]
fn lm63_2019_file_made_from_a_known_file_reads_the_same() {
    let src = fixture("bega_50975_isym1_absolute.ies");
    let body = src.split_once('\n').unwrap().1;
    let v2019 = format!("IES:LM-63-2019\n[TESTLAB] x\n[ISSUEDATE] 2024-01-01\n{body}");
    let a = parse(&src, &ParseOptions::default()).unwrap().photometry;
    let b = parse(&v2019, &ParseOptions::default()).unwrap();
    assert_eq!(b.photometry.meta.ies_version.as_deref(), Some("LM-63-2019"));
    assert_eq!(a.table, b.photometry.table);
    assert!(b.report.warnings.iter().all(|w| w.field != "keywords"));
}

#[test]
fn format_is_detected_from_content() {
    assert_eq!(
        detect(&fixture("trilux_9701sg_hit60_noversion_h90-270.ies")),
        Some(SourceFormat::Ies)
    );
    assert_eq!(
        detect(&fixture("luxpy_test_noversion_header.ies")),
        Some(SourceFormat::Ies)
    );
    assert_eq!(
        detect(&fixture("avad_srl_isym4.ldt")),
        Some(SourceFormat::Eulumdat)
    );
    let e = parse("hello\nworld\n", &ParseOptions::default()).unwrap_err();
    assert_eq!(e.report.errors[0].field, "format");
}

#[test]
fn crlf_tabs_and_wrapped_values_read_the_same() {
    let base = "IESNA:LM-63-2002\n[TEST] x\nTILT=NONE\n1 -1 2 3 2 1 2 0 0 0\n1 1 10\n0 45 90\n0 360\n100 80 10\n100 80 10\n";
    let messy = "IESNA:LM-63-2002\r\n[TEST] x\r\nTILT=NONE\r\n1\t-1 2\r\n3 2 1\t2 0 0 0 1 1\r\n10 0\r\n45 90 0 360 100\r\n 80 10 100 80\t10\r\n";
    let a = parse(base, &ParseOptions::default()).unwrap().photometry;
    let b = parse(messy, &ParseOptions::default()).unwrap().photometry;
    assert_eq!(a.table, b.table);
    assert_eq!(a.intensity(10.0, 45.0), 160.0); // multiplier 2
}

#[test]
fn unsorted_angles_are_sorted_with_a_warning_and_duplicates_rejected() {
    let t = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 90 45\n0\n100 10 80\n";
    let p = parse(t, &ParseOptions::default()).unwrap();
    assert!(has_warning(&p, "vertical angle", "sorted"));
    assert_eq!(p.photometry.table.gamma_angles(), &[0.0, 45.0, 90.0]);
    assert_eq!(p.photometry.intensity(0.0, 45.0), 80.0);
    let d = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 45 45\n0\n100 10 80\n";
    let e = parse(d, &ParseOptions::default()).unwrap_err();
    assert_eq!(e.report.errors[0].line, Some(5));
}

#[test]
fn type_a_and_b_are_refused_clearly() {
    for (ty, word) in [("2", "type B"), ("3", "type A")] {
        let t = format!(
            "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 {ty} 2 0 0 0\n1 1 10\n0 45 90\n0\n100 10 80\n"
        );
        let e = parse(&t, &ParseOptions::default()).unwrap_err();
        assert_eq!(e.report.errors[0].field, "photometric type");
        assert_eq!(e.report.errors[0].line, Some(3));
        assert!(e.report.errors[0].message.contains(word));
    }
}

#[test]
fn suspicious_values_give_warnings() {
    // negative and non-finite intensities → 0 with a warning; γ not reaching 90°
    let t = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 30 60\n0\n100 -5 nan\n";
    let p = parse(t, &ParseOptions::default()).unwrap();
    assert!(has_warning(
        &p,
        "candela values",
        "1 negative and 1 non-finite"
    ));
    assert!(has_warning(&p, "vertical angle", "do not reach 90"));
    assert_eq!(p.photometry.table.values()[1], 0.0);
}

// ---------------------------------------------------------------- writers / round trip

fn same_nodes(a: &Photometry, b: &Photometry, tol: f64, what: &str) {
    let (ta, tb) = (&a.table, &b.table);
    assert_eq!(ta.c_angles().len(), tb.c_angles().len(), "{what}");
    assert_eq!(ta.gamma_angles().len(), tb.gamma_angles().len(), "{what}");
    for (x, y) in ta.c_angles().iter().zip(tb.c_angles()) {
        assert!((x - y).abs() <= 5e-5, "{what}: C {x} vs {y}");
    }
    for (x, y) in ta.gamma_angles().iter().zip(tb.gamma_angles()) {
        assert!((x - y).abs() <= 5e-5, "{what}: γ {x} vs {y}");
    }
    for (x, y) in ta.values().iter().zip(tb.values()) {
        assert!((x - y).abs() <= tol, "{what}: {x} vs {y}");
    }
}

#[test]
fn round_trip_read_write_read_keeps_intensities_to_printed_precision() {
    for name in GOOD {
        let p = ok(name).photometry;
        // IES: 4 decimals in cd
        let ies = write_ies(&p);
        let back = parse_ies(&ies, &ParseOptions::default())
            .unwrap_or_else(|e| panic!("{name} → IES: {e}"))
            .photometry;
        same_nodes(&p, &back, 5.0001e-5, &format!("{name} → IES"));
        assert_eq!(
            back.meta.absolute_photometry, p.meta.absolute_photometry,
            "{name}"
        );
        assert!(
            ies.lines().all(|l| l.len() <= 256),
            "{name}: LM-63 line length"
        );
        // EULUMDAT: 4 decimals in cd/klm, × Φ/1000 on reading
        let ldt = write_ldt(&p);
        let back = parse_ldt(&ldt, &ParseOptions::default())
            .unwrap_or_else(|e| panic!("{name} → LDT: {e}"))
            .photometry;
        let phi = back.meta.lamp_sets[0].flux_lm.abs();
        same_nodes(
            &p,
            &back,
            5.0001e-5 * phi / 1000.0 + 1e-9,
            &format!("{name} → LDT"),
        );
        assert!(
            rel(back.derived().flux_lm, p.derived().flux_lm) < 1e-6,
            "{name}"
        );
    }
}

// ---------------------------------------------------------------- robustness

#[test]
fn truncated_files_fail_with_line_numbers_never_panic() {
    for name in [
        "synthetic_tilt_include_lm63_2002.ies",
        "bega_50975_isym1_absolute.ies",
        "bega_50975_isym1.ldt",
        "trilux_9701sg_hit60_noversion_h90-270.ies",
    ] {
        let text = fixture(name);
        let full = parse(&text, &ParseOptions::default()).unwrap();
        for cut in (0..text.len()).filter(|&i| text.is_char_boundary(i)) {
            let part = &text[..cut];
            match parse(part, &ParseOptions::default()) {
                Ok(p) => {
                    // only possible when nothing but trailing whitespace / the last digits of
                    // the final number are missing
                    assert_eq!(
                        p.photometry.table.c_angles(),
                        full.photometry.table.c_angles()
                    );
                }
                Err(e) => {
                    assert!(!e.report.errors.is_empty());
                    if !part.trim().is_empty() {
                        assert!(
                            e.report.errors.iter().all(|i| i.line.is_some()),
                            "{name} cut at {cut}: {e}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn garbage_in_the_numbers_names_the_line() {
    let mut text = fixture("aec_italo1_5p5_s05_3.140-3m.ies");
    text = text.replacen("11.00 12.00", "11.00 twelve", 1);
    let e = parse(&text, &ParseOptions::default()).unwrap_err();
    assert_eq!(e.report.errors[0].line, Some(17));
    assert!(e.report.errors[0].message.contains("twelve"));
    let ldt = fixture("bega_50975_isym1.ldt").replacen("\n1\n1\n24\n", "\n1\n7\n24\n", 1);
    let e = parse(&ldt, &ParseOptions::default()).unwrap_err();
    assert_eq!(e.report.errors[0].field, "Isym");
    assert_eq!(e.report.errors[0].line, Some(3));
}

// ---------------------------------------------------------------- derived values

#[test]
fn isotropic_and_cosine_emitters_give_closed_form_flux() {
    // Φ = 4π I for an isotropic source; the zonal rule is exact for a constant
    let iso = Photometry::analytic("iso", |_, _| 1000.0);
    let d = iso.derived();
    assert!(rel(d.flux_lm, 4.0 * std::f64::consts::PI * 1000.0) < 1e-12);
    assert!(rel(d.downward_flux_lm, 2.0 * std::f64::consts::PI * 1000.0) < 1e-12);
    assert_eq!(d.throw_c_deg, None);
    // Lambertian downlight I = I0 cos γ: Φ = π I0
    let lam = Photometry::analytic("cos", |_, g: f64| {
        if g <= 90.0 {
            1000.0 * g.to_radians().cos()
        } else {
            0.0
        }
    });
    let d = lam.derived();
    assert!(
        rel(d.flux_lm, std::f64::consts::PI * 1000.0) < 1e-4,
        "{}",
        d.flux_lm
    );
    assert!((d.i70_cd - 1000.0 * 70f64.to_radians().cos()).abs() < 1e-9);
    assert_eq!(d.imax_cd, 1000.0);
    assert_eq!(d.imax_gamma_deg, 0.0);
}

#[test]
fn throw_direction_and_street_side() {
    // light only towards 0° < C < 180°: throw along C = 90°, symmetric about it
    let half = |c: f64, g: f64| {
        if c > 0.0 && c < 180.0 && g <= 80.0 {
            500.0
        } else {
            0.0
        }
    };
    let p = Photometry::analytic("half", half);
    let d = p.derived();
    assert!((d.throw_c_deg.unwrap() - 90.0).abs() < 1e-6);
    assert!(d.throw_strength > 0.5);
    // as an IES file (street side unknown) with the same light turned towards C = 0°
    let mut q = Photometry::analytic("front", move |c, g| half((c + 90.0) % 360.0, g));
    q.format = SourceFormat::Ies;
    let (c, amb) = q.default_street_side_c();
    assert_eq!((c, amb), (0.0, false));
    // LDT: C90 by definition
    assert_eq!(
        ok("son_tpp250_road_isym3_nonequidistant.ldt")
            .photometry
            .default_street_side_c(),
        (90.0, false)
    );
    // IES rotational: no throw, ambiguous
    let bega = ok("bega_50975_isym1_absolute.ies").photometry;
    assert!(bega.default_street_side_c().1);
    // Hella IES converted from LDT keeps H = C: street side 90°
    assert_eq!(
        ok("hella_ecolight_led_iesna91.ies")
            .photometry
            .default_street_side_c(),
        (90.0, false)
    );
    // BHC isym3 IES twin is the LDT with H = 360° − C (T7 above): street side 270°
    assert_eq!(
        ok("bhc_streetlight_test_isym3.ldt")
            .photometry
            .default_street_side_c(),
        (90.0, false)
    );
    assert_eq!(
        ok("bhc_streetlight_test_isym3.ies")
            .photometry
            .default_street_side_c(),
        (270.0, false)
    );
}

#[test]
fn ldt_unsorted_gamma_is_sorted_with_a_warning() {
    let text = fixture("bega_50975_isym1.ldt");
    let lines: Vec<&str> = text.lines().collect();
    // γ list starts after 26 + 6 + 10 header lines and Mc = 24 C angles; swap γ 0° and 2.5°
    // together with the first two intensities
    let (g0, i0) = (42 + 24, 42 + 24 + 73);
    let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    l.swap(g0, g0 + 1);
    l.swap(i0, i0 + 1);
    let p = parse(&l.join("\n"), &ParseOptions::default()).unwrap();
    assert!(has_warning(&p, "γ angle", "sorted"));
    assert_eq!(
        p.photometry.table,
        ok("bega_50975_isym1.ldt").photometry.table
    );
}

#[test]
fn a_360_plane_different_from_0_is_reported_and_closed_with_0() {
    let p = ok("outdoor_roadway_os8988_60w_4000k.ies");
    assert!(has_warning(&p, "horizontal angle", "360° plane differs"));
    let t = &p.photometry.table;
    let last = t.c_angles().len() - 1;
    for ig in 0..t.gamma_angles().len() {
        assert_eq!(t.at(last, ig), t.at(0, ig));
    }
}
