//! Checks against classes, user criteria sets and their error reporting.

use roadlux::compliance::{
    self, ClassParts, CriteriaSetParts, CriterionKind, CriterionParts, Metric, MetricValues, Op,
};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn t5_counter_example_c3_passes() {
    // T5: a C3 design with Ē 15 lx and E_min 6.5 lx (Uo 0.43) must pass — no Emin = 0.6·Ē.
    let c3 = compliance::find_class(None, "C3").unwrap();
    let mut v = MetricValues::new();
    v.set(Metric::Eav, 15.0)
        .set(Metric::Emin, 6.5)
        .set(Metric::UoE, 6.5 / 15.0);
    let r = compliance::check(c3, &v);
    assert!(r.pass, "{r:#?}");
    assert_eq!(r.criteria.len(), 2);
    let eav = &r.criteria[0];
    assert_eq!(eav.criterion, "Eav");
    assert_eq!(eav.margin, Some(0.0));
    let uo = &r.criteria[1];
    assert_eq!(uo.criterion, "Uo_E");
    assert!(close(uo.margin.unwrap(), (6.5 / 15.0 - 0.4) / 0.4));
}

fn m3_passing() -> MetricValues {
    // M3: L̄ ≥ 1.00, Uo ≥ 0.40, Ul ≥ 0.60, TI ≤ 15, EIR ≥ 0.30 (STANDARDS §6.1).
    let mut v = MetricValues::new();
    v.set_worst(Metric::Lav, 1.20, 0)
        .set_worst(Metric::Uo, 0.45, 1)
        .set_worst(Metric::Ul, 0.70, 1)
        .set_worst(Metric::Ti, 12.0, 0)
        .set(Metric::Eir, 0.50);
    v
}

#[test]
fn m3_fails_exactly_on_ul_with_the_right_margin() {
    let m3 = compliance::find_class(None, "M3").unwrap();
    assert!(compliance::check(m3, &m3_passing()).pass);

    let mut v = m3_passing();
    v.set_worst(Metric::Ul, 0.54, 1);
    let r = compliance::check(m3, &v);
    assert!(!r.pass);
    let failed: Vec<_> = r.failures().collect();
    assert_eq!(failed.len(), 1, "{r:#?}");
    let f = failed[0];
    assert_eq!(f.criterion, "Ul");
    assert_eq!(f.op, Op::AtLeast);
    assert_eq!(f.required, 0.60);
    assert_eq!(f.value, Some(0.54));
    // (0.54 − 0.60)/0.60 = −0.1
    assert!(close(f.margin.unwrap(), -0.1), "{:?}", f.margin);
    assert_eq!(f.worst_observer, Some(1));
    assert_eq!(f.unit, "1");

    // A maximum: TI 18 % against ≤ 15 % → (15 − 18)/15 = −0.2; TI 12 % → +0.2.
    let mut v = m3_passing();
    v.set_worst(Metric::Ti, 18.0, 2);
    let r = compliance::check(m3, &v);
    let failed: Vec<_> = r.failures().collect();
    assert_eq!(failed.len(), 1);
    assert_eq!(failed[0].criterion, "TI");
    assert_eq!(failed[0].unit, "%");
    assert!(close(failed[0].margin.unwrap(), -0.2));
    assert_eq!(failed[0].worst_observer, Some(2));
    let ok = compliance::check(m3, &m3_passing());
    let ti = ok.criteria.iter().find(|c| c.metric == Metric::Ti).unwrap();
    assert!(close(ti.margin.unwrap(), 0.2));
}

#[test]
fn eir_only_where_no_lit_area_adjoins() {
    let m3 = compliance::find_class(None, "M3").unwrap();
    let mut v = m3_passing();
    v.set(Metric::Eir, 0.20);
    assert!(!compliance::check(m3, &v).pass);
    v.eir_applies = false;
    let r = compliance::check(m3, &v);
    assert!(r.pass, "{r:#?}");
    assert!(r.criteria.iter().all(|c| c.metric != Metric::Eir));
    assert!(
        r.notes.iter().any(|n| n.contains("EIR not checked")),
        "{:?}",
        r.notes
    );
}

#[test]
fn missing_value_fails_its_criterion() {
    let m3 = compliance::find_class(None, "M3").unwrap();
    let mut v = m3_passing();
    v.clear(Metric::Ti);
    let r = compliance::check(m3, &v);
    assert!(!r.pass);
    let ti = r.criteria.iter().find(|c| c.metric == Metric::Ti).unwrap();
    assert_eq!(ti.value, None);
    assert!(!ti.pass);
}

#[test]
fn ti_relaxation_parameter() {
    // [L] footnote: +5 percentage points fTI may be allowed; off by default.
    let m3 = compliance::find_class(None, "M3").unwrap();
    let mut v = m3_passing();
    v.set(Metric::Ti, 18.0);
    assert!(!compliance::check(m3, &v).pass);
    v.ti_relaxation_pp = 5.0;
    let r = compliance::check(m3, &v);
    assert!(r.pass);
    let ti = r.criteria.iter().find(|c| c.metric == Metric::Ti).unwrap();
    assert_eq!(ti.required, 20.0);
}

#[test]
fn p_class_facial_recognition_and_over_lighting() {
    let p2 = compliance::find_class(None, "P2").unwrap();
    // P2: Ē ≥ 10, E_min ≥ 2; facial E_v,min ≥ 3, E_sc,min ≥ 2; advisory Ē ≤ 15.
    let mut v = MetricValues::new();
    v.set(Metric::Eav, 16.0)
        .set(Metric::Emin, 2.5)
        .set(Metric::EvMin, 2.0);
    let r = compliance::check(p2, &v);
    assert!(r.pass, "over-lighting is advisory: {r:#?}");
    let adv = r
        .criteria
        .iter()
        .find(|c| c.kind == CriterionKind::Advisory)
        .unwrap();
    assert!(!adv.pass && !adv.counts);
    assert!(close(adv.margin.unwrap(), (15.0 - 16.0) / 15.0));
    assert!(
        r.notes.iter().any(|n| n.contains("advisory")),
        "{:?}",
        r.notes
    );
    assert!(r.criteria.iter().all(|c| c.metric != Metric::EvMin));

    v.facial_recognition = true;
    let r = compliance::check(p2, &v);
    assert!(!r.pass);
    let failed: Vec<_> = r.failures().map(|c| c.criterion).collect();
    // E_v,min 2.0 < 3.0 fails; E_sc,min was not computed and fails too.
    assert_eq!(failed, vec!["Ev_min", "Esc_min"]);
}

#[test]
fn performance_not_determined_is_reported() {
    for name in ["P7", "HS4"] {
        let c = compliance::find_class(None, name).unwrap();
        let r = compliance::check(c, &MetricValues::new());
        assert!(r.pass && !r.performance_determined && r.criteria.is_empty());
        assert!(
            r.notes
                .iter()
                .any(|n| n.contains("performance not determined")),
            "{:?}",
            r.notes
        );
    }
}

#[test]
fn user_criteria_set_text_round_trip() {
    let text = "# tender spec\n@id\ttender-42\n@title\tTender 42\n\
                X1\tM\tLav\tcd/m2\t>=\t1.2\tH\treq\tspec 3.1\n\
                X1\tM\tUo\t1\t>=\t0.45\tM\treq\t\n";
    let s = compliance::parse_criteria_set(text).unwrap();
    assert_eq!(s.id, "tender-42");
    let x1 = compliance::find_class_in(&s, "x1").unwrap();
    assert_eq!(x1.required(Metric::Lav), Some(1.2));
    assert_eq!(x1.required(Metric::Uo), Some(0.45));
    let mut v = MetricValues::new();
    v.set(Metric::Lav, 1.1).set(Metric::Uo, 0.5);
    let r = compliance::check(x1, &v);
    assert!(!r.pass);
    assert!(close(r.criteria[0].margin.unwrap(), (1.1 - 1.2) / 1.2));
}

#[test]
fn malformed_criteria_set_names_every_line() {
    let text = "@id\tbad\n@title\tBad set\n\
                A1\tM\tLav\tcd/m2\t>=\t1.0\tH\treq\tok\n\
                A1\tM\tUo\t1\t>\t0.4\tH\treq\tbad op\n\
                A2\tM\tLuminance\tcd/m2\t>=\t1.0\tH\treq\tbad symbol\n\
                A3\tM\tLav\tlx\t>=\tabc\tH\treq\tbad value\n\
                A4\tQ\tLav\tcd/m2\t>=\t1.0\tH\treq\tbad family\n\
                A5\tM\tLav\tcd/m2\t>=\n\
                A6\tM\tTI\t%\t<=\t10\tX\treq\tbad confidence\n\
                A7\tM\tLav\tlx\t>=\t1.0\tH\treq\twrong unit\n";
    let e = compliance::parse_criteria_set(text).unwrap_err();
    let lines: Vec<&str> = e.problems.iter().map(|p| p.path.as_str()).collect();
    let has = |prefix: &str, what: &str| {
        e.problems
            .iter()
            .any(|p| p.path.starts_with(prefix) && p.message.contains(what))
    };
    assert!(has("line 4", "'>'"), "{e}");
    assert!(has("line 5", "Luminance"), "{e}");
    assert!(has("line 6", "abc"), "{e}");
    assert!(has("line 7", "family 'Q'"), "{e}");
    assert!(has("line 8", "9 TAB-separated"), "{e}");
    assert!(has("line 9", "'X'"), "{e}");
    assert!(has("line 10", "unit 'lx'"), "{e}");
    assert!(!lines.iter().any(|l| l.starts_with("line 3")), "{lines:?}");
    assert!(e.to_string().contains("line 4"));

    let e = compliance::parse_criteria_set("A1\tM\tLav\tcd/m2\t>=\t1\tH\treq\t\n").unwrap_err();
    assert!(e.problems.iter().any(|p| p.message.contains("@id")), "{e}");
    assert!(
        e.problems.iter().any(|p| p.message.contains("@title")),
        "{e}"
    );

    let e = compliance::parse_criteria_set("@id\tx\n@title\tX\n@colour\tred\n").unwrap_err();
    assert!(e.problems.iter().any(|p| p.path == "line 3"), "{e}");
}

#[test]
fn from_parts_reports_every_problem_with_a_path() {
    let parts = CriteriaSetParts {
        id: "national annex".into(), // space not allowed
        title: "NA".into(),
        sources: vec![],
        notes: vec![],
        classes: vec![
            ClassParts {
                name: "N1".into(),
                family: "M".into(),
                criteria: vec![
                    CriterionParts {
                        symbol: "Lav".into(),
                        op: ">=".into(),
                        value: 1.0,
                        ..Default::default()
                    },
                    CriterionParts {
                        symbol: "TI".into(),
                        op: "<".into(),
                        value: f64::NAN,
                        ..Default::default()
                    },
                ],
                note: None,
            },
            ClassParts {
                name: "n1".into(),
                family: "Z".into(),
                criteria: vec![],
                note: None,
            },
        ],
    };
    let e = compliance::Standard::from_parts(parts).unwrap_err();
    let paths: Vec<&str> = e.problems.iter().map(|p| p.path.as_str()).collect();
    for want in [
        "id",
        "classes[0].criteria[1].op",
        "classes[0].criteria[1].value",
        "classes[1].name",
        "classes[1].family",
    ] {
        assert!(paths.contains(&want), "{want} missing in {paths:?}");
    }
    assert_eq!(paths.len(), 5, "{paths:?}");

    let ok = compliance::Standard::from_parts(CriteriaSetParts {
        id: "na-1".into(),
        title: "NA".into(),
        classes: vec![ClassParts {
            name: "N1".into(),
            family: "P".into(),
            criteria: vec![CriterionParts {
                symbol: "Eav".into(),
                op: ">=".into(),
                value: 4.0,
                ..Default::default()
            }],
            note: None,
        }],
        ..Default::default()
    })
    .unwrap();
    let n1 = compliance::find_class_in(&ok, "N1").unwrap();
    assert_eq!(n1.criteria[0].kind, CriterionKind::Required);
    assert!(n1.check_strip_kind(compliance::StripKind::Footway).is_ok());
    assert!(
        n1.check_strip_kind(compliance::StripKind::Carriageway)
            .is_ok()
    );
}
