//! Class tables read back through the loaded data. Expected values are typed in from
//! STANDARDS.md §6 and TESTCASES.md T5, not copied from tables/standards.

use roadlux::compliance::{
    self, Class, ClassError, Confidence, CriterionKind, Family, Metric, Op, StripKind,
};

fn class(std: &str, name: &str) -> &'static Class {
    compliance::find_class(Some(std), name)
        .unwrap_or_else(|e| panic!("{std} {name} should exist: {e}"))
}

/// The single criterion of `kind` on `metric`; fails the test if absent or duplicated.
fn crit(c: &Class, metric: Metric, kind: CriterionKind) -> (Op, f64, Confidence) {
    let v: Vec<_> = c
        .criteria
        .iter()
        .filter(|k| k.metric == metric && k.kind == kind)
        .collect();
    assert_eq!(
        v.len(),
        1,
        "{} {}: {metric} {kind:?}",
        c.standard_id,
        c.name
    );
    (v[0].op, v[0].value, v[0].confidence)
}

fn req(c: &Class, metric: Metric) -> (Op, f64) {
    let (op, v, _) = crit(c, metric, CriterionKind::Required);
    (op, v)
}

fn metrics_of(c: &Class) -> Vec<Metric> {
    let mut m: Vec<Metric> = c
        .criteria
        .iter()
        .filter(|k| k.kind == CriterionKind::Required)
        .map(|k| k.metric)
        .collect();
    m.sort();
    m
}

const GE: Op = Op::AtLeast;
const LE: Op = Op::AtMost;

#[test]
fn builtin_files_all_parse() {
    assert!(
        compliance::builtin_load_errors().is_empty(),
        "{:?}",
        compliance::builtin_load_errors()
    );
    let ids: Vec<&str> = compliance::standards()
        .iter()
        .map(|s| s.id.as_str())
        .collect();
    for id in [
        "en13201-2_2015",
        "en13201-2_2003",
        "cie115_2010",
        "ies_rp8_2025",
    ] {
        assert!(ids.contains(&id), "{id} missing from {ids:?}");
    }
    // Every standard cites a source.
    for s in compliance::standards() {
        assert!(!s.sources.is_empty(), "{} has no @source", s.id);
    }
}

#[test]
fn en2015_m_classes_t5() {
    // T5 / STANDARDS §6.1: L̄, Uo, Ul, TI max, REI min.
    let table = [
        ("M1", 2.00, 0.40, 0.70, 10.0, 0.35),
        ("M2", 1.50, 0.40, 0.70, 10.0, 0.35),
        ("M3", 1.00, 0.40, 0.60, 15.0, 0.30),
        ("M4", 0.75, 0.40, 0.60, 15.0, 0.30),
        ("M5", 0.50, 0.35, 0.40, 15.0, 0.30),
        ("M6", 0.30, 0.35, 0.40, 20.0, 0.30),
    ];
    for (name, lav, uo, ul, ti, eir) in table {
        // Default standard is EN 13201-2:2015.
        let c = compliance::find_class(None, name).unwrap();
        assert_eq!(c.standard_id, "en13201-2_2015");
        assert_eq!(c.family, Family::M);
        assert_eq!(req(c, Metric::Lav), (GE, lav), "{name}");
        assert_eq!(req(c, Metric::Uo), (GE, uo), "{name}");
        assert_eq!(req(c, Metric::Ul), (GE, ul), "{name}");
        assert_eq!(req(c, Metric::Ti), (LE, ti), "{name}");
        assert_eq!(req(c, Metric::Eir), (GE, eir), "{name}");
        assert_eq!(
            metrics_of(c),
            vec![Metric::Lav, Metric::Uo, Metric::Ul, Metric::Ti, Metric::Eir]
        );
        assert!(c.criteria.iter().all(|k| k.confidence == Confidence::H));
    }
}

#[test]
fn en2015_c_classes_are_eav_and_uo_not_emin() {
    let eav = [50.0, 30.0, 20.0, 15.0, 10.0, 7.5];
    for (i, e) in eav.iter().enumerate() {
        let c = class("en13201-2_2015", &format!("C{i}"));
        assert_eq!(c.family, Family::C);
        assert_eq!(req(c, Metric::Eav), (GE, *e));
        assert_eq!(req(c, Metric::UoE), (GE, 0.40));
        assert_eq!(
            metrics_of(c),
            vec![Metric::Eav, Metric::UoE],
            "C{i}: no Emin"
        );
    }
}

#[test]
fn en2015_p_classes() {
    // §6.3: Ē, E_min [H]; E_v,min, E_sc,min for facial recognition [M]; over-lighting 1.5 × Ē [M].
    let table = [
        ("P1", 15.0, 3.00, 5.0, 5.0),
        ("P2", 10.0, 2.00, 3.0, 2.0),
        ("P3", 7.50, 1.50, 2.5, 1.5),
        ("P4", 5.00, 1.00, 1.5, 1.0),
        ("P5", 3.00, 0.60, 1.0, 0.6),
        ("P6", 2.00, 0.40, 0.6, 0.2),
    ];
    for (name, eav, emin, ev, esc) in table {
        let c = class("en13201-2_2015", name);
        assert_eq!(c.family, Family::P);
        assert_eq!(req(c, Metric::Eav), (GE, eav), "{name}");
        assert_eq!(req(c, Metric::Emin), (GE, emin), "{name}");
        assert_eq!(metrics_of(c), vec![Metric::Eav, Metric::Emin]);
        let f = CriterionKind::FacialRecognition;
        assert_eq!(crit(c, Metric::EvMin, f), (GE, ev, Confidence::M), "{name}");
        assert_eq!(
            crit(c, Metric::EscMin, f),
            (GE, esc, Confidence::M),
            "{name}"
        );
        let (op, over, conf) = crit(c, Metric::Eav, CriterionKind::Advisory);
        assert_eq!(op, LE);
        assert!((over - 1.5 * eav).abs() < 1e-12, "{name}: {over}");
        assert_eq!(conf, Confidence::M);
    }
    let p7 = class("en13201-2_2015", "P7");
    assert!(!p7.performance_determined);
    assert!(p7.criteria.is_empty());
}

#[test]
fn en2015_hs_sc_ev_classes_marked_m() {
    for (name, ehs) in [("HS1", 5.0), ("HS2", 2.5), ("HS3", 1.0)] {
        let c = class("en13201-2_2015", name);
        assert_eq!(c.family, Family::HS);
        assert_eq!(
            crit(c, Metric::EhsAv, CriterionKind::Required),
            (GE, ehs, Confidence::M)
        );
        assert_eq!(
            crit(c, Metric::UoHs, CriterionKind::Required),
            (GE, 0.15, Confidence::M)
        );
    }
    let hs4 = class("en13201-2_2015", "HS4");
    assert!(!hs4.performance_determined && hs4.criteria.is_empty());

    let sc = [10.0, 7.5, 5.0, 3.0, 2.0, 1.5, 1.0, 0.75, 0.5];
    for (i, v) in sc.iter().enumerate() {
        let c = class("en13201-2_2015", &format!("SC{}", i + 1));
        assert_eq!(c.family, Family::SC);
        assert_eq!(
            crit(c, Metric::EscMin, CriterionKind::Required),
            (GE, *v, Confidence::M)
        );
        assert_eq!(c.criteria.len(), 1);
    }
    let ev = [50.0, 30.0, 10.0, 7.5, 5.0, 0.5];
    for (i, v) in ev.iter().enumerate() {
        let c = class("en13201-2_2015", &format!("EV{}", i + 1));
        assert_eq!(c.family, Family::EV);
        assert_eq!(
            crit(c, Metric::EvMin, CriterionKind::Required),
            (GE, *v, Confidence::M)
        );
        assert_eq!(c.criteria.len(), 1);
    }
}

#[test]
fn en2003_me_ce_s_classes() {
    // STANDARDS §6.5 / T5 (ME6: Ul 0.4 and no SR — the RoadRad 0.6 / 0.0 is a typo).
    let me = [
        ("ME1", 2.0, 0.4, 0.7, 10.0, Some(0.5)),
        ("ME2", 1.5, 0.4, 0.7, 10.0, Some(0.5)),
        ("ME3a", 1.0, 0.4, 0.7, 15.0, Some(0.5)),
        ("ME3b", 1.0, 0.4, 0.6, 15.0, Some(0.5)),
        ("ME3c", 1.0, 0.4, 0.5, 15.0, Some(0.5)),
        ("ME4a", 0.75, 0.4, 0.6, 15.0, Some(0.5)),
        ("ME4b", 0.75, 0.4, 0.5, 15.0, Some(0.5)),
        ("ME5", 0.5, 0.35, 0.4, 15.0, Some(0.5)),
        ("ME6", 0.3, 0.35, 0.4, 15.0, None),
    ];
    for (name, lav, uo, ul, ti, sr) in me {
        let c = class("en13201-2_2003", name);
        assert_eq!(c.family, Family::ME);
        assert_eq!(req(c, Metric::Lav), (GE, lav), "{name}");
        assert_eq!(req(c, Metric::Uo), (GE, uo), "{name}");
        assert_eq!(req(c, Metric::Ul), (GE, ul), "{name}");
        assert_eq!(req(c, Metric::Ti), (LE, ti), "{name}");
        assert_eq!(c.required(Metric::Sr), sr, "{name}");
        assert_eq!(
            c.required(Metric::Eir),
            None,
            "{name}: 2003 has SR, not EIR"
        );
        assert!(c.criteria.iter().all(|k| k.confidence != Confidence::H));
    }
    // Case-insensitive lookup keeps the standard's spelling.
    assert_eq!(class("en13201-2_2003", "me3A").name, "ME3a");

    let s = [
        ("S1", 15.0, 5.0),
        ("S2", 10.0, 3.0),
        ("S3", 7.5, 1.5),
        ("S4", 5.0, 1.0),
        ("S5", 3.0, 0.6),
        ("S6", 2.0, 0.6),
    ];
    for (name, eav, emin) in s {
        let c = class("en13201-2_2003", name);
        assert_eq!(c.family, Family::S);
        assert_eq!(req(c, Metric::Eav), (GE, eav));
        assert_eq!(req(c, Metric::Emin), (GE, emin));
    }
    for (i, e) in [50.0, 30.0, 20.0, 15.0, 10.0, 7.5].iter().enumerate() {
        let c = class("en13201-2_2003", &format!("CE{i}"));
        assert_eq!(c.family, Family::CE);
        assert_eq!(
            crit(c, Metric::Eav, CriterionKind::Required),
            (GE, *e, Confidence::L)
        );
        assert_eq!(req(c, Metric::UoE), (GE, 0.4));
    }
}

#[test]
fn cie115_uses_sr_instead_of_eir() {
    // §6.6: same L̄, Uo, Ul, TI as EN 13201-2:2015, SR ≥ 0.5 instead of REI.
    let table = [
        ("M1", 2.00, 0.40, 0.70, 10.0),
        ("M2", 1.50, 0.40, 0.70, 10.0),
        ("M3", 1.00, 0.40, 0.60, 15.0),
        ("M4", 0.75, 0.40, 0.60, 15.0),
        ("M5", 0.50, 0.35, 0.40, 15.0),
        ("M6", 0.30, 0.35, 0.40, 20.0),
    ];
    for (name, lav, uo, ul, ti) in table {
        let c = class("cie115_2010", name);
        assert_eq!(req(c, Metric::Lav), (GE, lav));
        assert_eq!(req(c, Metric::Uo), (GE, uo));
        assert_eq!(req(c, Metric::Ul), (GE, ul));
        assert_eq!(req(c, Metric::Ti), (LE, ti));
        assert_eq!(c.required(Metric::Eir), None);
        assert!(c.criteria.iter().all(|k| k.confidence == Confidence::L));
    }
    for name in ["M1", "M2", "M3", "M4"] {
        assert_eq!(req(class("cie115_2010", name), Metric::Sr), (GE, 0.5));
    }
    for (i, e) in [50.0, 30.0, 20.0, 15.0, 10.0, 7.5].iter().enumerate() {
        let c = class("cie115_2010", &format!("C{i}"));
        assert_eq!(req(c, Metric::Eav), (GE, *e));
        assert_eq!(req(c, Metric::UoE), (GE, 0.40));
    }
    let p = [
        (15.0, 3.0),
        (10.0, 2.0),
        (7.5, 1.5),
        (5.0, 1.0),
        (3.0, 0.6),
        (2.0, 0.4),
    ];
    for (i, (eav, emin)) in p.iter().enumerate() {
        let c = class("cie115_2010", &format!("P{}", i + 1));
        assert_eq!(req(c, Metric::Eav), (GE, *eav));
        assert_eq!(req(c, Metric::Emin), (GE, *emin));
    }
}

#[test]
fn rp8_tables_10_1_and_11_1() {
    // §6.8: Lavg min, Lavg/Lmin max, Lmax/Lmin max, Lv,max/Lavg max.
    let table = [
        ("Freeway-A", 0.6, 3.5, 6.0, 0.3),
        ("Freeway-B", 0.4, 3.5, 6.0, 0.3),
        ("Expressway", 1.0, 3.0, 5.0, 0.3),
        ("Major-High", 1.2, 3.0, 5.0, 0.3),
        ("Major-Medium", 0.9, 3.0, 5.0, 0.3),
        ("Major-Low", 0.6, 3.5, 6.0, 0.3),
        ("Collector-High", 0.8, 3.0, 5.0, 0.4),
        ("Collector-Medium", 0.6, 3.5, 6.0, 0.4),
        ("Collector-Low", 0.4, 4.0, 8.0, 0.4),
        ("Local-High", 0.6, 6.0, 10.0, 0.4),
        ("Local-Medium", 0.5, 6.0, 10.0, 0.4),
        ("Local-Low", 0.3, 6.0, 10.0, 0.4),
    ];
    for (name, lavg, avg_min, max_min, lv) in table {
        let c = class("ies_rp8_2025", name);
        assert_eq!(c.family, Family::RP8);
        assert_eq!(req(c, Metric::Rp8Lavg), (GE, lavg), "{name}");
        assert_eq!(req(c, Metric::Rp8LavgLmin), (LE, avg_min), "{name}");
        assert_eq!(req(c, Metric::Rp8LmaxLmin), (LE, max_min), "{name}");
        assert_eq!(req(c, Metric::Rp8LvMaxLavg), (LE, lv), "{name}");
        assert_eq!(c.criteria.len(), 4);
    }
    // Also found by the title.
    assert!(compliance::find_class(Some("ANSI/IES RP-8-25"), "local-low").is_ok());
}

#[test]
fn unknown_class_and_standard_are_clear_errors() {
    let e = compliance::find_class(None, "M7").unwrap_err();
    assert!(matches!(e, ClassError::UnknownClass { .. }));
    let msg = e.to_string();
    assert!(
        msg.contains("'M7'") && msg.contains("en13201-2_2015") && msg.contains("M6"),
        "{msg}"
    );

    let e = compliance::find_class(Some("en13201-2_2099"), "M1").unwrap_err();
    assert!(matches!(e, ClassError::UnknownStandard { .. }));
    assert!(e.to_string().contains("en13201-2_2015"), "{e}");

    // ME classes do not exist in the 2015 edition.
    assert!(compliance::find_class(None, "ME1").is_err());
}

#[test]
fn class_on_the_wrong_kind_of_strip() {
    let e = compliance::find_class_for_strip(None, "M3", "footway").unwrap_err();
    match &e {
        ClassError::WrongStripKind { class, kind, .. } => {
            assert_eq!(class, "M3");
            assert_eq!(*kind, StripKind::Footway);
        }
        other => panic!("expected WrongStripKind, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("M3") && msg.contains("footway") && msg.contains("carriageway"),
        "{msg}"
    );

    assert!(compliance::find_class_for_strip(None, "M3", "carriageway").is_ok());
    assert!(compliance::find_class_for_strip(None, "C2", "conflict_area").is_ok());
    assert!(compliance::find_class_for_strip(None, "C2", "footway").is_err());
    assert!(compliance::find_class_for_strip(None, "P3", "footway").is_ok());
    assert!(compliance::find_class_for_strip(None, "P3", "cycle_track").is_ok());
    assert!(compliance::find_class_for_strip(Some("ies_rp8_2025"), "Local-Low", "verge").is_err());
    let e = compliance::find_class_for_strip(None, "P3", "sidewalk").unwrap_err();
    assert!(matches!(e, ClassError::UnknownStripKind { .. }));
    assert!(e.to_string().contains("footway"), "{e}");
}
