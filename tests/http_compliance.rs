//! Compliance and energy over real HTTP (issue 6): the class tables read back through
//! GET /v1/classes against TESTCASES.md T5 / STANDARDS §6, a user's own criteria set in the
//! scheme, EN 13201-5 indicators in the evaluate result, and the 422s for bad compliance input.

mod http_support;

use http_support::{Server, error_paths, example, problem};
use serde_json::{Value, json};

async fn get_json(s: &Server, path: &str) -> Value {
    let r = s.get(path).send().await.unwrap();
    assert_eq!(r.status(), 200, "{path}");
    r.json().await.unwrap()
}

fn class<'a>(std: &'a Value, name: &str) -> &'a Value {
    std["classes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("class {name} missing"))
}

/// (op, value) of `metric` in a class, None when the class has no such criterion.
fn crit(c: &Value, metric: &str) -> Option<(String, f64)> {
    c["criteria"]
        .as_array()
        .unwrap()
        .iter()
        .find(|k| k["metric"] == metric && k["kind"] == "req")
        .map(|k| {
            (
                k["op"].as_str().unwrap().to_string(),
                k["value"].as_f64().unwrap(),
            )
        })
}

fn ge(v: f64) -> Option<(String, f64)> {
    Some((">=".into(), v))
}
fn le(v: f64) -> Option<(String, f64)> {
    Some(("<=".into(), v))
}

#[tokio::test]
async fn every_t5_value_reads_back_through_get_classes() {
    let s = Server::start();
    let en = get_json(&s, "/v1/classes/en13201-2_2015").await;
    // TESTCASES.md T5, EN 13201-2:2015 Table 1: (L̄, Uo, Ul, TI max, EIR min).
    let m = [
        ("M1", 2.00, 0.40, 0.70, 10.0, 0.35),
        ("M2", 1.50, 0.40, 0.70, 10.0, 0.35),
        ("M3", 1.00, 0.40, 0.60, 15.0, 0.30),
        ("M4", 0.75, 0.40, 0.60, 15.0, 0.30),
        ("M5", 0.50, 0.35, 0.40, 15.0, 0.30),
        ("M6", 0.30, 0.35, 0.40, 20.0, 0.30),
    ];
    for (name, lav, uo, ul, ti, eir) in m {
        let c = class(&en, name);
        assert_eq!(c["family"], "M", "{name}");
        assert_eq!(crit(c, "Lav"), ge(lav), "{name} Lav");
        assert_eq!(crit(c, "Uo"), ge(uo), "{name} Uo");
        assert_eq!(crit(c, "Ul"), ge(ul), "{name} Ul");
        assert_eq!(crit(c, "TI"), le(ti), "{name} TI");
        assert_eq!(crit(c, "EIR"), ge(eir), "{name} EIR");
    }
    // C0…C5: Ē 50/30/20/15/10/7.5 lx and Uo ≥ 0.40 — no Emin criterion (T5 counter-example).
    for (name, eav) in [
        ("C0", 50.0),
        ("C1", 30.0),
        ("C2", 20.0),
        ("C3", 15.0),
        ("C4", 10.0),
        ("C5", 7.5),
    ] {
        let c = class(&en, name);
        assert_eq!(crit(c, "Eav"), ge(eav), "{name} Eav");
        assert_eq!(crit(c, "Uo_E"), ge(0.40), "{name} Uo");
        assert_eq!(crit(c, "Emin"), None, "{name} must not have Emin");
    }
    // P1…P6: Ē 15/10/7.5/5/3/2 lx, Emin 3/2/1.5/1/0.6/0.4 lx; P7 performance not determined.
    for (name, eav, emin) in [
        ("P1", 15.0, 3.0),
        ("P2", 10.0, 2.0),
        ("P3", 7.5, 1.5),
        ("P4", 5.0, 1.0),
        ("P5", 3.0, 0.6),
        ("P6", 2.0, 0.4),
    ] {
        let c = class(&en, name);
        assert_eq!(crit(c, "Eav"), ge(eav), "{name} Eav");
        assert_eq!(crit(c, "Emin"), ge(emin), "{name} Emin");
    }
    let p7 = class(&en, "P7");
    assert_eq!(p7["performance_determined"], false);
    assert!(p7["criteria"].as_array().unwrap().is_empty());

    // EN 13201-2:2003 S classes (T5, historic): Ē/Emin 15/5, 10/3, 7.5/1.5, 5/1, 3/0.6, 2/0.6.
    let old = get_json(&s, "/v1/classes/en13201-2_2003").await;
    for (name, eav, emin) in [
        ("S1", 15.0, 5.0),
        ("S2", 10.0, 3.0),
        ("S3", 7.5, 1.5),
        ("S4", 5.0, 1.0),
        ("S5", 3.0, 0.6),
        ("S6", 2.0, 0.6),
    ] {
        let c = class(&old, name);
        assert_eq!(crit(c, "Eav"), ge(eav), "{name} Eav");
        assert_eq!(crit(c, "Emin"), ge(emin), "{name} Emin");
    }
    // ME1 and ME6 (T5: ME6 Ul is 0.4 in the 2003 table; the RoadRad 0.6 is a transcription slip).
    let me1 = class(&old, "ME1");
    assert_eq!(crit(me1, "Lav"), ge(2.0));
    assert_eq!(crit(me1, "TI"), le(10.0));
    assert_eq!(crit(me1, "SR"), ge(0.5));
    assert_eq!(crit(class(&old, "ME6"), "Ul"), ge(0.4));
}

/// The M4 example with a tender's own class M4T = M4 but Ul ≥ 0.70: it fails on Ul alone,
/// with margin (Ul − 0.70)/0.70 computed from the reported Ul.
#[tokio::test]
async fn user_criteria_set_fails_exactly_the_tightened_criterion() {
    let s = Server::start();
    let mut scheme = example("two-lane-m-class");
    scheme["profile"][1]["class"] = json!("M4T");
    scheme["criteria_set"] = json!({
        "id": "tender-17", "title": "Tender 17",
        "classes": [{"name": "M4T", "family": "M", "criteria": [
            {"symbol": "Lav", "op": ">=", "value": 0.75},
            {"symbol": "Uo", "op": ">=", "value": 0.40},
            {"symbol": "Ul", "op": ">=", "value": 0.70},
            {"symbol": "TI", "op": "<=", "value": 15.0}]}]
    });
    let r = s.post_json("/v1/evaluate", &scheme).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let v: Value = r.json().await.unwrap();
    let road = &v["areas"][1];
    let c = &road["compliance"];
    assert_eq!(c["standard"], "tender-17");
    assert_eq!(c["class"], "M4T");
    assert_eq!(c["pass"], false);
    let ul = road["luminance"]["ul"].as_f64().unwrap();
    assert!(
        (0.60..0.70).contains(&ul),
        "the example is designed for Ul in [0.6, 0.7), got {ul}"
    );
    for k in c["criteria"].as_array().unwrap() {
        let failing = k["metric"] == "Ul";
        assert_eq!(k["pass"], !failing, "{}", k["metric"]);
        if failing {
            let want = (ul - 0.70) / 0.70;
            assert!((k["margin"].as_f64().unwrap() - want).abs() < 1e-12);
            assert_eq!(
                k["confidence"], "M",
                "user criteria default to confidence M"
            );
        }
    }
    // The same scheme against the standard's M4 passes (the control).
    let ok: Value = s
        .post_json("/v1/evaluate", &example("two-lane-m-class"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(ok["areas"][1]["compliance"]["pass"], true);
}

/// EN 13201-5 (STANDARDS §7): D_P = P / Σ Ē_i·A_i and D_E = Σ P_j·t_j / A, recomputed here
/// from the reported strip Ē, the strip widths and the rows' power.
#[tokio::test]
async fn energy_indicators_follow_en13201_5() {
    let s = Server::start();
    let mut scheme = example("two-lane-m-class");
    scheme["energy"] = json!({
        "periods": [{"hours": 1500, "power_fraction": 1.0}, {"hours": 2500, "power_fraction": 0.5}],
        "standby_power_w": 0.5
    });
    let v: Value = s
        .post_json("/v1/evaluate", &scheme)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let e = &v["energy"];
    let row = &scheme["rows"][0];
    // power_w is the system power at flux factor 1; the default power model
    // (proportional_to_flux) draws power_w × flux_factor.
    let (p, spacing) = (
        row["power_w"].as_f64().unwrap() * row["flux_factor"].as_f64().unwrap(),
        row["spacing"].as_f64().unwrap(),
    );
    assert_eq!(row["flux_factor"], 2.0, "the test needs a flux factor ≠ 1");
    assert_eq!(e["power_model"], "proportional_to_flux");
    let mut sum_ea = 0.0;
    let mut area = 0.0;
    for (i, strip) in scheme["profile"].as_array().unwrap().iter().enumerate() {
        let a = strip["width"].as_f64().unwrap() * spacing;
        sum_ea += v["areas"][i]["illuminance"]["eav"].as_f64().unwrap() * a;
        area += a;
    }
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    assert!(rel(e["dp_w_per_lx_m2"].as_f64().unwrap(), p / sum_ea) < 1e-12);
    // 1500 h at full power, 2500 h at half, standby 0.5 W for 8760 − 4000 h.
    let wh = p * 1500.0 + p * 0.5 * 2500.0 + 0.5 * (8760.0 - 4000.0);
    assert!(rel(e["de_wh_per_m2"].as_f64().unwrap(), wh / area) < 1e-12);
    assert!(rel(e["w_per_km"].as_f64().unwrap(), p * 1000.0 / spacing) < 1e-12);
    assert!(rel(e["poles_per_km"].as_f64().unwrap(), 1000.0 / spacing) < 1e-12);
    assert_eq!(e["standby_hours"], 4760.0);
    assert_eq!(e["periods"].as_array().unwrap().len(), 2);

    // Twin-central arms share a pole: luminaires_per_pole 2 halves poles/km.
    let mut twin = example("dual-carriageway-twin-central");
    twin["energy"] = json!({"luminaires_per_pole": 2});
    let t: Value = s
        .post_json("/v1/evaluate", &twin)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let te = &t["energy"];
    assert!(
        rel(
            te["poles_per_km"].as_f64().unwrap() * 2.0,
            te["luminaires_per_km"].as_f64().unwrap()
        ) < 1e-12
    );
    // Default profile: 4 000 h at full power, echoed.
    assert_eq!(t["energy"]["lit_hours"], 4000.0);
}

#[tokio::test]
async fn bad_compliance_input_is_422_with_paths() {
    let s = Server::start();
    // Malformed criteria set: unknown op and unknown symbol.
    let mut bad = example("two-lane-m-class");
    bad["criteria_set"] = json!({"id": "t", "title": "T", "classes": [
        {"name": "X1", "family": "M", "criteria": [
            {"symbol": "Lav", "op": "=>", "value": 1.0},
            {"symbol": "Lux", "op": ">=", "value": 1.0}]}]});
    let p = problem(s.post_json("/v1/evaluate", &bad).send().await.unwrap(), 422).await;
    let paths = error_paths(&p);
    assert!(
        paths
            .iter()
            .any(|x| x.starts_with("criteria_set.classes[0].criteria[0]")),
        "{paths:?}"
    );
    assert!(
        paths
            .iter()
            .any(|x| x.starts_with("criteria_set.classes[0].criteria[1]")),
        "{paths:?}"
    );

    // Operating profile out of range.
    let mut bad = example("two-lane-m-class");
    bad["energy"] =
        json!({"periods": [{"hours": -1, "power_fraction": 1.5}], "luminaires_per_pole": 0});
    let p = problem(s.post_json("/v1/evaluate", &bad).send().await.unwrap(), 422).await;
    let paths = error_paths(&p);
    for want in [
        "energy.periods[0].hours",
        "energy.periods[0].power_fraction",
        "energy.luminaires_per_pole",
    ] {
        assert!(paths.iter().any(|x| x == want), "{want} in {paths:?}");
    }

    // Unknown class, and an M class on a footway.
    let mut bad = example("two-lane-m-class");
    bad["profile"][1]["class"] = json!("M9");
    bad["profile"][0]["class"] = json!("M3");
    let p = problem(s.post_json("/v1/evaluate", &bad).send().await.unwrap(), 422).await;
    let paths = error_paths(&p);
    assert!(paths.iter().any(|x| x == "profile[1].class"), "{paths:?}");
    assert!(paths.iter().any(|x| x == "profile[0].class"), "{paths:?}");

    // TI relaxation outside what the standard allows.
    let mut bad = example("two-lane-m-class");
    bad["compliance"] = json!({"ti_relaxation_pp": 40});
    let p = problem(s.post_json("/v1/evaluate", &bad).send().await.unwrap(), 422).await;
    assert_eq!(
        error_paths(&p),
        vec!["compliance.ti_relaxation_pp".to_string()]
    );
}

/// An RP-8 class is checked with RP-8's own moving observer (STANDARDS §6.8) and the result
/// says what of RP-8 stays out.
#[tokio::test]
async fn rp8_class_reports_rp8_figures_and_omissions() {
    let s = Server::start();
    let mut scheme = example("two-lane-m-class");
    scheme["standard"] = json!("ies_rp8_2025");
    scheme["profile"][1]["class"] = json!("Freeway-B");
    for i in [0, 2] {
        scheme["profile"][i]
            .as_object_mut()
            .unwrap()
            .remove("class");
    }
    let r = s.post_json("/v1/evaluate", &scheme).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let v: Value = r.json().await.unwrap();
    let c = &v["areas"][1]["compliance"];
    assert_eq!(c["standard"], "ies_rp8_2025");
    let rp8 = &c["rp8"];
    assert_eq!(rp8["observer_distance_m"], 83.07);
    assert_eq!(rp8["eye_height_m"], 1.45);
    let (lavg, lmin, lmax) = (
        rp8["lavg"].as_f64().unwrap(),
        rp8["lmin"].as_f64().unwrap(),
        rp8["lmax"].as_f64().unwrap(),
    );
    assert!(lmin > 0.0 && lmin <= lavg && lavg <= lmax);
    assert!((rp8["lavg_lmin"].as_f64().unwrap() - lavg / lmin).abs() < 1e-12);
    let lv = rp8["lv_max"].as_f64().unwrap();
    assert!((rp8["lv_lavg"].as_f64().unwrap() - lv / lavg).abs() < 1e-12);
    let omitted = rp8["not_evaluated"].as_array().unwrap();
    assert!(
        omitted.iter().any(|x| x.as_str().unwrap().contains("STV")),
        "{omitted:?}"
    );
    // The criteria checked are RP-8's, with the RP-8 values.
    let metrics: Vec<&str> = c["criteria"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k["metric"].as_str().unwrap())
        .collect();
    assert_eq!(metrics, ["Lavg", "Lavg/Lmin", "Lmax/Lmin", "Lv_max/Lavg"]);
    let lavg_crit = &c["criteria"][0];
    assert_eq!(lavg_crit["value"].as_f64().unwrap(), lavg);
}
