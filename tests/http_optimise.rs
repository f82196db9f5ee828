//! Optimisation and batch jobs over real HTTP (issue 8): an optimisation runs to `done` with
//! re-verified passing options sorted by the objective, a batch with malformed items returns
//! every other result, the combination cap answers 422 naming the field, DELETE cancels
//! promptly and keeps the partial result.

mod http_support;

use std::time::{Duration, Instant};

use serde_json::{Value, json};

use http_support::{Server, error_paths, example, problem, wait_job, wait_pool_idle};

fn optimise_example() -> Value {
    example("optimise-two-lane")
}

async fn submit(s: &Server, path: &str, body: &Value) -> String {
    let r = s.post_json(path, body).send().await.unwrap();
    assert_eq!(r.status(), 202, "{}", r.text().await.unwrap());
    let loc = r.headers()["location"].to_str().unwrap().to_string();
    let v: Value = r.json().await.unwrap();
    let id = v["id"].as_str().unwrap().to_string();
    assert_eq!(loc, format!("/v1/jobs/{id}"));
    id
}

/// The base scheme of the example with an option's values applied, as a plain evaluation
/// request (explicit row: height, y, flux factor, spacing).
fn scheme_of(req: &Value, option: &Value) -> Value {
    let mut sc = req["base"].clone();
    let c = &option["combination"];
    let row = &mut sc["rows"][0];
    for (k, field) in [
        ("height", "height"),
        ("row_y", "y"),
        ("flux_factor", "flux_factor"),
    ] {
        if let Some(v) = c.get(k) {
            row[field] = v.clone();
        }
    }
    row["spacing"] = option["spacing"].clone();
    sc["include_grids"] = json!(false);
    sc
}

/// (metric, value) of every criterion of a compliance document, in order.
fn criteria(c: &Value) -> Vec<(String, Value, Value)> {
    c["criteria"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| {
            (
                k["metric"].as_str().unwrap().to_string(),
                k["value"].clone(),
                k["pass"].clone(),
            )
        })
        .collect()
}

/// One energy rule (EN 13201-5, STANDARDS §7): `power_w` is the system power at flux factor
/// 1 and the power model maps the dimming to the power drawn, with the same default in an
/// optimisation and in POST /v1/evaluate. Every returned option, evaluated as a plain scheme
/// with the same power model, reports the same D_P, D_E, W/km and poles/km.
#[tokio::test]
async fn an_optimised_option_evaluates_to_the_same_energy_figures() {
    let s = Server::start();
    let mut req = optimise_example();
    req["vary"] = json!({"flux_factor": [1.5, 2.0, 2.5]});
    req["spacing"] = json!({"fixed": 27.0});
    req["top_k"] = json!(3);
    let power_w = req["base"]["rows"][0]["power_w"].as_f64().unwrap();
    for model in [None, Some("proportional_to_flux"), Some("fixed")] {
        let mut r = req.clone();
        let mut scheme_energy = json!({});
        if let Some(m) = model {
            r["energy"] = json!({"power_model": m});
            scheme_energy = json!({"power_model": m});
        }
        let id = submit(&s, "/v1/jobs/optimise", &r).await;
        let done = wait_job(&s, &id, Duration::from_secs(60), |st| {
            st == "done" || st == "failed"
        })
        .await;
        assert_eq!(done["status"], "done", "{done}");
        let res = &done["result"];
        let name = model.unwrap_or("proportional_to_flux");
        assert!(
            res["notes"][0].as_str().unwrap().contains(name),
            "the result states the power rule: {}",
            res["notes"]
        );
        let top = res["top"].as_array().unwrap();
        assert!(top.len() >= 2, "at least two flux factors pass: {res}");
        for o in top {
            let mut sc = scheme_of(&req, o);
            sc["energy"] = scheme_energy.clone();
            let ev: Value = s
                .post_json("/v1/evaluate", &sc)
                .send()
                .await
                .unwrap()
                .json()
                .await
                .unwrap();
            let e = &ev["energy"];
            assert_eq!(e["power_model"], name);
            let ob = &o["objectives"];
            for (opt, evk) in [
                ("dp", "dp_w_per_lx_m2"),
                ("de", "de_wh_per_m2"),
                ("w_per_km", "w_per_km"),
                ("poles_per_km", "poles_per_km"),
            ] {
                let (a, b) = (ob[opt].as_f64().unwrap(), e[evk].as_f64().unwrap());
                assert!(
                    ((a - b) / b).abs() < 1e-12,
                    "{name}: optimiser {opt} {a} vs evaluate {evk} {b}"
                );
            }
            // The rule itself: one luminaire per 27 m drawing power_w × f (or power_w).
            let f = o["combination"]["flux_factor"].as_f64().unwrap();
            let drawn = if name == "fixed" {
                power_w
            } else {
                power_w * f
            };
            let w_km = ob["w_per_km"].as_f64().unwrap();
            assert!(
                (w_km - drawn * 1000.0 / 27.0).abs() < 1e-9 * w_km,
                "{name} f {f}: {w_km}"
            );
        }
    }
}

#[tokio::test]
async fn optimisation_runs_to_done_with_reverified_options_sorted_by_objective() {
    let s = Server::start();
    let req = optimise_example();
    let t0 = Instant::now();
    let id = submit(&s, "/v1/jobs/optimise", &req).await;
    let done = wait_job(&s, &id, Duration::from_secs(60), |st| {
        st == "done" || st == "failed"
    })
    .await;
    assert_eq!(done["status"], "done", "{done}");
    assert!(
        t0.elapsed() < Duration::from_secs(60),
        "the example runs in well under a minute"
    );
    assert_eq!(done["progress"], 1.0);
    let r = &done["result"];
    assert_eq!(r["kind"], "optimise");
    // 3 heights × 3 row positions × 3 flux factors
    assert_eq!(
        (r["total"].as_u64(), r["done"].as_u64()),
        (Some(27), Some(27))
    );
    assert_eq!(r["partial"], false);
    assert_eq!(r["reverify_failures"], 0);
    let top = r["top"].as_array().unwrap();
    assert!(!top.is_empty() && top.len() <= 5, "{}", top.len());
    // sorted by W/km, best first
    let wkm: Vec<f64> = top
        .iter()
        .map(|o| o["objectives"]["w_per_km"].as_f64().unwrap())
        .collect();
    assert!(wkm.windows(2).all(|w| w[0] <= w[1]), "{wkm:?}");
    for o in top {
        assert_eq!(o["pass"], true);
        let areas = o["areas"].as_array().unwrap();
        assert_eq!(areas.len(), 3, "three classed strips (P3, M4, P3)");
        for a in areas {
            assert_eq!(a["compliance"]["pass"], true, "{a}");
            for k in a["compliance"]["criteria"].as_array().unwrap() {
                if k["counts"] == true {
                    assert!(k["margin"].as_f64().unwrap() >= 0.0, "{k}");
                }
            }
        }
        // max spacing: the option's spacing is the largest passing sample
        let ms = &o["max_spacing"];
        assert_eq!(ms["spacing"], o["spacing"]);
        let best = o["spacing"].as_f64().unwrap();
        for smp in ms["samples"].as_array().unwrap() {
            let sp = smp["spacing"].as_f64().unwrap();
            if sp > best {
                assert_eq!(smp["pass"], false, "{smp}");
            }
            if sp == best {
                assert_eq!(smp["pass"], true);
            }
        }
    }
    // Independent re-check of every returned option through POST /v1/evaluate: it passes, and
    // its checked values are those the option reports.
    let front = r["pareto"].as_array().unwrap();
    assert!(!front.is_empty());
    for o in top.iter().chain(front) {
        let ev: Value = s
            .post_json("/v1/evaluate", &scheme_of(&req, o))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        for a in o["areas"].as_array().unwrap() {
            let area = ev["areas"]
                .as_array()
                .unwrap()
                .iter()
                .find(|x| x["id"] == a["id"])
                .unwrap();
            assert_eq!(area["compliance"]["pass"], true, "{}", a["id"]);
            assert_eq!(criteria(&area["compliance"]), criteria(&a["compliance"]));
        }
    }
    // Pareto front over (max spacing, min W/km): no member dominates another
    let pts: Vec<(f64, f64)> = front
        .iter()
        .map(|o| {
            (
                o["objectives"]["spacing"].as_f64().unwrap(),
                o["objectives"]["w_per_km"].as_f64().unwrap(),
            )
        })
        .collect();
    for (i, a) in pts.iter().enumerate() {
        for (j, b) in pts.iter().enumerate() {
            let dominates = b.0 >= a.0 && b.1 <= a.1 && (b.0 > a.0 || b.1 < a.1);
            assert!(i == j || !dominates, "{b:?} dominates {a:?}");
        }
    }
}

#[tokio::test]
async fn invalid_optimisation_requests_name_the_field() {
    let s = Server::start();
    let mut req = optimise_example();
    req["vary"]["height"] = json!([10.0, 1.0]);
    req["spacing"]["fixed"] = json!(30.0);
    req["top_k"] = json!(0);
    let p = problem(
        s.post_json("/v1/jobs/optimise", &req).send().await.unwrap(),
        422,
    )
    .await;
    let paths = error_paths(&p);
    assert!(paths.contains(&"spacing".to_string()), "{paths:?}");
    assert!(paths.contains(&"top_k".to_string()), "{paths:?}");
    // with the spacing and top_k fixed, the height is the engine's finding
    req["spacing"] = json!({"fixed": 30.0});
    req["top_k"] = json!(3);
    let p = problem(
        s.post_json("/v1/jobs/optimise", &req).send().await.unwrap(),
        422,
    )
    .await;
    assert_eq!(error_paths(&p), ["vary.height[1]"]);
    // a bad base scheme: path inside base; its class problem comes in the same answer
    let mut req = optimise_example();
    req["base"]["profile"][1]["width"] = json!(-7.0);
    req["base"]["profile"][1]["class"] = json!("M9");
    let p = problem(
        s.post_json("/v1/jobs/optimise", &req).send().await.unwrap(),
        422,
    )
    .await;
    for want in ["base.profile[1].width", "base.profile[1].class"] {
        assert!(error_paths(&p).iter().any(|x| x == want), "{want}: {p}");
    }
    // wrong type
    let mut req = optimise_example();
    req["vary"]["tilt"] = json!("steep");
    let p = problem(
        s.post_json("/v1/jobs/optimise", &req).send().await.unwrap(),
        422,
    )
    .await;
    assert_eq!(error_paths(&p), ["vary.tilt"]);
}

#[tokio::test]
async fn combination_cap_refuses_with_422_naming_the_field() {
    let s = Server::start_with(&[("ROADLUX_MAX_OPTIMISE_COMBINATIONS", "20")]);
    // 27 combinations > 20
    let p = problem(
        s.post_json("/v1/jobs/optimise", &optimise_example())
            .send()
            .await
            .unwrap(),
        422,
    )
    .await;
    assert_eq!(p["type"], "urn:roadlux:problem:too-many-combinations");
    assert_eq!(error_paths(&p), ["vary"]);
    assert!(p["detail"].as_str().unwrap().contains("27"), "{p}");
    // 12 combinations pass the cap on their own, two of them together do not
    let mut small = optimise_example();
    small["vary"]["height"] = json!([8.0, 10.0]);
    small["vary"]["row_y"] = json!([2.0, 2.5]);
    assert_eq!(submit(&s, "/v1/jobs/optimise", &small).await.len(), 36);
    let batch = json!({"items": [
        {"kind": "optimise", "optimise": small},
        {"kind": "optimise", "optimise": small}
    ]});
    let p = problem(
        s.post_json("/v1/jobs/batch", &batch).send().await.unwrap(),
        422,
    )
    .await;
    assert_eq!(p["type"], "urn:roadlux:problem:too-many-combinations");
    assert_eq!(error_paths(&p), ["items"]);
}

#[tokio::test]
async fn batch_with_malformed_items_returns_every_other_result_in_order() {
    let s = Server::start();
    let good = example("two-lane-m-class");
    let mut bad_width = good.clone();
    bad_width["profile"][1]["width"] = json!(-3.5);
    let mut small = optimise_example();
    small["vary"] = json!({"height": [8.0, 10.0]});
    small["spacing"] = json!({"values": [24.0, 30.0]});
    let items = json!({"items": [
        {"name": "main street", "kind": "evaluate", "scheme": good},
        {"name": "bad width", "kind": "evaluate", "scheme": bad_width},
        {"name": "district optimisation", "kind": "optimise", "optimise": small},
        {"kind": "evaluate"}
    ]});
    // An item that does not match the item schema (a wrong type, an unknown property) makes
    // the body invalid against its schema: the whole batch is refused, naming the item.
    for (bad, path) in [
        (
            json!({"kind": "evaluate", "scheme": {"profile": "road"}}),
            "items[1].scheme.profile",
        ),
        (json!({"kind": "evaluate", "schemes": {}}), "items[1]"),
        (
            json!({"kind": "evaluate", "scheme": {"profile": [], "rows": [],
                   "rules": {"two_way_observers": {}}}}),
            "items[1]",
        ),
    ] {
        let body = json!({"items": [items["items"][0].clone(), bad]});
        let r = s.post_json("/v1/jobs/batch", &body).send().await.unwrap();
        assert_eq!(r.status(), 422);
        let p: Value = r.json().await.unwrap();
        let paths = error_paths(&p);
        assert!(paths.iter().any(|q| q.starts_with(path)), "{path}: {p}");
    }
    let id = submit(&s, "/v1/jobs/batch", &items).await;
    let done = wait_job(&s, &id, Duration::from_secs(60), |st| {
        st == "done" || st == "failed"
    })
    .await;
    assert_eq!(done["status"], "done", "{done}");
    let r = &done["result"];
    assert_eq!(r["kind"], "batch");
    assert_eq!((r["total"].as_u64(), r["ok"].as_u64()), (Some(4), Some(2)));
    let it = r["items"].as_array().unwrap();
    let status: Vec<&str> = it.iter().map(|i| i["status"].as_str().unwrap()).collect();
    assert_eq!(status, ["ok", "invalid", "ok", "invalid"]);
    for (i, x) in it.iter().enumerate() {
        assert_eq!(x["index"], i);
    }
    assert_eq!(it[0]["name"], "main street");
    // the evaluation item equals the synchronous evaluation of the same scheme
    let mut sync_req = example("two-lane-m-class");
    sync_req["include_grids"] = json!(false);
    let sync: Value = s
        .post_json("/v1/evaluate", &sync_req)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(it[0]["result"], sync);
    assert_eq!(
        error_paths(&it[1]["problem"]),
        ["items[1].scheme.profile[1].width"]
    );
    assert_eq!(error_paths(&it[3]["problem"]), ["items[3].scheme"]);
    let o = &it[2]["result"];
    assert_eq!(
        (o["kind"].as_str(), o["total"].as_u64()),
        (Some("optimise"), Some(4))
    );
    assert!(!o["top"].as_array().unwrap().is_empty());

    // paging
    let page: Value = s
        .get(&format!("/v1/jobs/{id}?offset=1&limit=2"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let pi = page["result"]["items"].as_array().unwrap();
    assert_eq!(pi.len(), 2);
    assert_eq!(
        (pi[0]["index"].as_u64(), pi[1]["index"].as_u64()),
        (Some(1), Some(2))
    );
    assert_eq!(page["result"]["page"]["total"], 4);
    let p = problem(
        s.get(&format!("/v1/jobs/{id}?limit=0"))
            .send()
            .await
            .unwrap(),
        422,
    )
    .await;
    assert_eq!(error_paths(&p), ["limit"]);
}

#[tokio::test]
async fn delete_cancels_an_optimisation_promptly_and_keeps_the_partial_front() {
    let s = Server::start();
    let mut req = optimise_example();
    // 41 heights × 11 row positions × 11 flux factors = 4 961 combinations: minutes of work
    req["vary"] = json!({
        "height": {"min": 8.0, "max": 12.0, "step": 0.1},
        "row_y": {"min": 2.0, "max": 3.0, "step": 0.1},
        "flux_factor": {"min": 1.5, "max": 2.5, "step": 0.1}
    });
    let id = submit(&s, "/v1/jobs/optimise", &req).await;
    // wait until some combinations are done
    let t0 = Instant::now();
    let running = loop {
        let v: Value = s
            .get(&format!("/v1/jobs/{id}"))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        if v["status"] == "running" && v["progress"].as_f64().unwrap() > 0.0 {
            break v;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "{v}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    assert!(running["progress"].as_f64().unwrap() < 1.0);
    let del: Value = s
        .delete(&format!("/v1/jobs/{id}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let t_cancel = Instant::now();
    assert_eq!(del["status"], "cancelled");
    // the pool stops (sweep stopped, partial options re-verified) and the partial result appears
    let v = loop {
        let v: Value = s
            .get(&format!("/v1/jobs/{id}"))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        if v.get("result").is_some() {
            break v;
        }
        assert!(
            t_cancel.elapsed() < Duration::from_secs(10),
            "no partial result: {v}"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    };
    let idle = wait_pool_idle(&s, Duration::from_secs(10)).await;
    assert!(idle.is_some(), "pool still busy");
    assert_eq!(v["status"], "cancelled");
    let r = &v["result"];
    assert_eq!(r["partial"], true);
    let (done, total) = (r["done"].as_u64().unwrap(), r["total"].as_u64().unwrap());
    assert_eq!(total, 41 * 11 * 11);
    assert!(done > 0 && done < total, "{done} of {total}");
    // what was found so far is re-verified and passes
    for o in r["top"]
        .as_array()
        .unwrap()
        .iter()
        .chain(r["pareto"].as_array().unwrap())
    {
        assert_eq!(o["pass"], true);
    }
}

/// Over the job run-time limit an optimisation stops and keeps what it found: the job ends
/// with its partial, re-verified result (`partial: true`, done < total).
#[tokio::test]
async fn run_time_limit_keeps_the_partial_front_of_an_optimisation() {
    let s = Server::start_with(&[("ROADLUX_JOB_MAX_RUNTIME_S", "1")]);
    let mut req = optimise_example();
    // 41 × 11 × 11 × 5 = 24 805 combinations: far more than the 1 s limit of work even on a
    // fast, idle host, with early rejection and flux groups (4 961 were once done within 1 s)
    req["vary"] = json!({
        "height": {"min": 8.0, "max": 12.0, "step": 0.1},
        "row_y": {"min": 2.0, "max": 3.0, "step": 0.1},
        "flux_factor": {"min": 1.5, "max": 2.5, "step": 0.1},
        "tilt": {"min": 0.0, "max": 20.0, "step": 5.0}
    });
    let id = submit(&s, "/v1/jobs/optimise", &req).await;
    let t0 = Instant::now();
    let v = loop {
        let v: Value = s
            .get(&format!("/v1/jobs/{id}"))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        if v["status"] != "running" && v["status"] != "queued" {
            break v;
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "{v}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(v["status"], "done", "{v}");
    let r = &v["result"];
    assert_eq!(r["partial"], true, "{r}");
    let (done, total) = (r["done"].as_u64().unwrap(), r["total"].as_u64().unwrap());
    assert!(done < total, "{done} of {total}");
    assert!(wait_pool_idle(&s, Duration::from_secs(10)).await.is_some());
}
