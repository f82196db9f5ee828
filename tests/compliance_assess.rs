//! `compliance::assess`: classes of a scheme's strips mapped to checks on an evaluation.

use std::sync::Arc;

use roadlux::calc::{self, Control};
use roadlux::compliance::{self, AssessOptions, Metric, StripClass};
use roadlux::photometry::Photometry;
use roadlux::scheme::{RowSpec, Rules, Scheme, SchemeSpec, StripKind, StripSpec};
use roadlux::surface::Surface;

fn scheme(left_class: &str) -> Scheme {
    let row = RowSpec::new(
        Arc::new(Photometry::analytic("isotropic 1000 cd", |_, _| 1000.0)),
        2.0,
        30.0,
        10.0,
    );
    let mut fw_left = StripSpec::other("fw-left", StripKind::Footway, 2.0);
    fw_left.class = Some(left_class.into());
    let mut cw =
        StripSpec::carriageway_with("c", 7.0, 2, "lambert", Surface::Lambertian { q: 0.07 });
    cw.class = Some("M5".into());
    Scheme::new(SchemeSpec {
        profile: vec![
            fw_left,
            cw,
            StripSpec::other("fw-right", StripKind::Footway, 2.0),
        ],
        rows: vec![row],
        arrangements: vec![],
        rules: Rules::default(),
    })
    .unwrap()
}

#[test]
fn maps_each_classed_strip_to_its_checks() {
    let s = scheme("P3");
    let ev = calc::evaluate(&s, &Control::none()).unwrap();
    let areas = compliance::assess(&s, &ev, &AssessOptions::default()).unwrap();
    assert_eq!(areas.len(), 2, "only classed strips");

    let fw = &areas[0];
    assert_eq!((fw.strip_id.as_str(), fw.class.as_str()), ("fw-left", "P3"));
    let fwm = &ev.strips[0].metrics;
    assert_eq!(fw.values.get(Metric::Eav), Some(fwm.eav));
    assert_eq!(fw.values.get(Metric::Emin), Some(fwm.emin));
    let eav = fw
        .check
        .criteria
        .iter()
        .find(|c| c.criterion == "Eav")
        .unwrap();
    assert_eq!(eav.pass, fwm.eav >= 7.5);

    let cw = &areas[1];
    assert_eq!((cw.strip_id.as_str(), cw.class.as_str()), ("c", "M5"));
    let res = &ev.carriageways[0];
    assert_eq!(cw.values.get(Metric::Lav), Some(res.worst.lav));
    assert_eq!(
        cw.values.entry(Metric::Lav).unwrap().worst_observer,
        Some(res.worst.lav_observer)
    );
    // The low-y edge adjoins the classed footway, so only the high-y edge counts for EIR.
    assert_eq!(cw.values.get(Metric::Eir), Some(res.eir.high_y.eir));
    assert!(
        cw.check
            .notes
            .iter()
            .any(|n| n.contains("low-y") && n.contains("fw-left"))
    );
    let eir = cw
        .check
        .criteria
        .iter()
        .find(|c| c.metric == Metric::Eir)
        .unwrap();
    assert_eq!(eir.pass, res.eir.high_y.eir >= 0.30);
    assert_eq!(
        cw.check.pass,
        cw.check.criteria.iter().all(|c| !c.counts || c.pass)
    );
}

#[test]
fn wrong_strip_kind_and_unknown_override_are_reported_with_paths() {
    let s = scheme("M3");
    let e = compliance::resolve_classes(&s, &AssessOptions::default()).unwrap_err();
    assert_eq!(e.len(), 1);
    assert_eq!(e[0].path, "profile[0].class");
    assert!(e[0].message.contains("footway"), "{}", e[0].message);

    let opts = AssessOptions {
        classes: vec![
            StripClass {
                strip_id: "nope".into(),
                standard: None,
                class: "P1".into(),
            },
            StripClass {
                strip_id: "fw-left".into(),
                standard: None,
                class: "P9".into(),
            },
        ],
        ..Default::default()
    };
    let e = compliance::resolve_classes(&s, &opts).unwrap_err();
    let paths: Vec<&str> = e.iter().map(|p| p.path.as_str()).collect();
    assert_eq!(paths, vec!["classes[0].strip_id", "classes[1].class"]);
}

#[test]
fn overrides_rp8_and_user_sets() {
    let s = scheme("P3");
    let ev = calc::evaluate(&s, &Control::none()).unwrap();
    let user = compliance::parse_criteria_set(
        "@id\ttender\n@title\tTender\nT-FW\tP\tEav\tlx\t>=\t0.1\tM\treq\tspec\n",
    )
    .unwrap();
    let opts = AssessOptions {
        criteria_set: Some(&user),
        classes: vec![
            StripClass {
                strip_id: "c".into(),
                standard: Some("ies_rp8_2025".into()),
                class: "Local-Low".into(),
            },
            StripClass {
                strip_id: "fw-left".into(),
                standard: None,
                class: "T-FW".into(),
            },
        ],
        ..Default::default()
    };
    let areas = compliance::assess(&s, &ev, &opts).unwrap();
    assert_eq!(areas[0].standard_id, "tender");
    assert!(areas[0].check.pass, "{:#?}", areas[0].check);
    let cw = &areas[1];
    assert_eq!(cw.standard_id, "ies_rp8_2025");
    let r = cw.rp8.as_ref().unwrap();
    assert_eq!(cw.values.get(Metric::Rp8Lavg), Some(r.lavg));
    assert_eq!(cw.check.criteria.len(), 4);
    assert!(cw.check.notes.iter().any(|n| n.contains("STV")));
}

#[test]
fn energy_of_the_evaluated_installation() {
    // A7 geometry on top of an evaluation: 50 W per 30 m; the classed strips are the areas.
    let mut s = scheme("P3");
    s.rows[0].spec.power_w = 50.0;
    let ev = calc::evaluate(&s, &Control::none()).unwrap();
    let inst = compliance::energy::installation_from_scheme(&s, &ev, compliance::PowerModel::Fixed);
    assert_eq!(inst.spacing_m, 30.0);
    assert_eq!(inst.luminaires_per_spacing, 1.0);
    assert_eq!(inst.luminaire_power_w, 50.0);
    // power_w is the power at flux factor 1: dimmed to 0.6, the default model draws 30 W and
    // the fixed model still 50 W (the flux factor does not change Ē here: the same evaluation).
    s.rows[0].spec.flux_factor = 0.6;
    let dimmed = |m| compliance::energy::installation_from_scheme(&s, &ev, m).luminaire_power_w;
    assert!((dimmed(compliance::PowerModel::default()) - 30.0).abs() < 1e-12);
    assert_eq!(dimmed(compliance::PowerModel::Fixed), 50.0);
    let names: Vec<&str> = inst.areas.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, vec!["fw-left", "c"]);
    let r = compliance::energy(&compliance::EnergyInput {
        arrangements: vec![inst],
        profile: compliance::OperatingProfile::full_power(4000.0),
    })
    .unwrap();
    // D_P = P / Σ Ē_i·A_i with A = width × 30 m (STANDARDS §7).
    let sum_ea = ev.strips[0].metrics.eav * 60.0 + ev.strips[1].metrics.eav * 210.0;
    assert!(((r.total.dp - 50.0 / sum_ea) / r.total.dp).abs() < 1e-12);
    assert!(((r.total.de - 50.0 * 4000.0 / 270.0) / r.total.de).abs() < 1e-12);
    assert!((r.total.poles_per_km - 1000.0 / 30.0).abs() < 1e-9);
}
