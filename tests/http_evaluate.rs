//! POST /v1/evaluate over real HTTP: the examples, the result shape, every error path, the
//! time limit and load shedding.

mod http_support;

use std::time::Duration;

use http_support::{Server, error_paths, example, heavy_scheme, problem, wait_pool_idle};
use serde_json::json;

const EXAMPLES: [&str; 3] = [
    "two-lane-m-class",
    "dual-carriageway-twin-central",
    "residential-p-class",
];

fn check_grid(g: &serde_json::Value) {
    let nx = g["x"].as_array().unwrap().len();
    let ny = g["y"].as_array().unwrap().len();
    let v = g["values"].as_array().unwrap();
    assert!(nx > 0 && ny > 0);
    assert_eq!(v.len(), nx, "values[i] per x[i]");
    for row in v {
        assert_eq!(row.as_array().unwrap().len(), ny, "values[i][j] per y[j]");
    }
}

/// The README's scheme snippet, with the example lantern uploaded and its id filled in, meets
/// every class it names (the README says so), and at flux factor 1 it fails M4 (as it says).
#[tokio::test]
async fn the_readme_scheme_snippet_meets_its_classes() {
    let s = Server::start();
    let readme = std::fs::read_to_string(http_support::repo_file("README.md")).unwrap();
    let section = &readme[readme.find("### The scheme").unwrap()..];
    let start = section.find("```json\n").unwrap() + "```json\n".len();
    let snippet = &section[start..start + section[start..].find("```").unwrap()];
    let mut sc: serde_json::Value = serde_json::from_str(snippet).unwrap();
    let ldt = std::fs::read(http_support::repo_file(
        "examples/photometry/street-lantern.ldt",
    ));
    let up: serde_json::Value = s
        .post("/v1/photometry")
        .body(ldt.unwrap())
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    sc["rows"][0]["photometry"] = json!({"id": up["id"]});
    sc["include_grids"] = json!(false);
    let pass_of = |v: &serde_json::Value| -> Vec<bool> {
        v["areas"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a["compliance"]["pass"].as_bool().unwrap())
            .collect()
    };
    let v: serde_json::Value = s
        .post_json("/v1/evaluate", &sc)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(pass_of(&v), [true, true, true], "{v}");
    sc["rows"][0]["flux_factor"] = json!(1.0);
    let v: serde_json::Value = s
        .post_json("/v1/evaluate", &sc)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert!(!pass_of(&v)[1], "M4 fails at flux factor 1");
}

#[tokio::test]
async fn examples_evaluate_and_meet_their_classes() {
    let s = Server::start();
    let mut ti_checked = 0;
    for name in EXAMPLES {
        let r = s
            .post_json("/v1/evaluate", &example(name))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200, "{name}");
        assert_eq!(r.headers()["content-type"], "application/json");
        let v: serde_json::Value = r.json().await.unwrap();
        let areas = v["areas"].as_array().unwrap();
        assert_eq!(
            areas.len(),
            example(name)["profile"].as_array().unwrap().len()
        );
        for a in areas {
            assert!(a["id"].is_string() && a["kind"].is_string());
            let il = &a["illuminance"];
            assert!(il["eav"].as_f64().unwrap() > 0.0, "{name} {}", a["id"]);
            assert!(il["emin"].as_f64().unwrap() <= il["eav"].as_f64().unwrap());
            assert!(il["eav"].as_f64().unwrap() <= il["emax"].as_f64().unwrap());
            check_grid(&il["grid"]);
            if a["kind"] == "carriageway" {
                let l = &a["luminance"];
                for k in ["lav", "uo", "eir"] {
                    assert!(l[k].as_f64().is_some(), "{name}: luminance.{k}");
                }
                for o in l["observers"].as_array().unwrap() {
                    assert_eq!(o["position"].as_array().unwrap().len(), 3);
                    // Observers stand 60 m before the field, eyes 1.5 m high (EN 13201-3).
                    assert_eq!(o["position"][2], 1.5);
                    check_grid(&o["grid"]);
                    // The moving TI observer: one entry per position (N of the grid by
                    // default), eyes at 1.5 m in the observer's lane, the worst of them is
                    // the observer's fTI, and luminaires close ahead are screened.
                    let n = l["observers"][0]["grid"]["x"].as_array().unwrap().len();
                    if o["ti"].is_null() {
                        assert!(o["ti_positions"].is_null(), "{name}: positions without TI");
                        continue;
                    }
                    ti_checked += 1;
                    let ps = o["ti_positions"].as_array().expect("ti_positions");
                    assert_eq!(ps.len(), n, "{name}: TI positions");
                    let worst = ps
                        .iter()
                        .filter_map(|p| p["ti"].as_f64())
                        .fold(0.0, f64::max);
                    assert_eq!(
                        Some(worst),
                        o["ti"].as_f64(),
                        "{name}: fTI = worst position"
                    );
                    for p in ps {
                        assert_eq!(
                            (&p["eye"][1], &p["eye"][2]),
                            (&o["position"][1], &o["position"][2])
                        );
                        assert!(p["counted"].as_u64().unwrap() > 0);
                    }
                    assert!(
                        ps.iter()
                            .any(|p| !p["screened"].as_array().unwrap().is_empty())
                    );
                }
            }
            if a["class"].is_string() {
                assert_eq!(
                    a["compliance"]["pass"], true,
                    "{name} {} {}",
                    a["id"], a["compliance"]
                );
            }
        }
        assert!(
            v["conventions"]["frame"]
                .as_str()
                .unwrap()
                .contains("x along the road")
        );
        assert!(v["conventions"]["rules"]["window_beyond"].is_number());
        assert!(v["conventions"]["field"]["n"].as_u64().unwrap() >= 10);
    }
    assert!(ti_checked >= 4, "the M-class examples report TI positions");
}

#[tokio::test]
async fn cli_and_http_give_the_same_result() {
    let s = Server::start();
    for name in EXAMPLES {
        let http: serde_json::Value = s
            .post_json("/v1/evaluate", &example(name))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        let out = std::process::Command::new(http_support::bin())
            .args([
                "evaluate",
                &http_support::repo_file(&format!("examples/{name}.json")).to_string_lossy(),
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let cli: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(cli, http, "{name}");
    }
}

#[tokio::test]
async fn field_grid_follows_en13201_3() {
    // Spacing 27 m ≤ 30 m: N = 10 points, D = 2.7 m; 3 points per lane (STANDARDS §4.2).
    let s = Server::start();
    let v: serde_json::Value = s
        .post_json("/v1/evaluate", &example("two-lane-m-class"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let f = &v["conventions"]["field"];
    assert_eq!(f["n"], 10);
    assert!((f["d"].as_f64().unwrap() - 2.7).abs() < 1e-12);
    let road = &v["areas"][1]["luminance"]["observers"][0]["grid"];
    assert_eq!(road["x"].as_array().unwrap().len(), 10);
    assert_eq!(road["y"].as_array().unwrap().len(), 6);
    // First point at D/2 (x_offset 0).
    assert!((road["x"][0].as_f64().unwrap() - 1.35).abs() < 1e-12);
}

#[tokio::test]
async fn include_grids_false_drops_grids() {
    let s = Server::start();
    let mut sc = example("two-lane-m-class");
    sc["include_grids"] = json!(false);
    let v: serde_json::Value = s
        .post_json("/v1/evaluate", &sc)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert!(v["areas"][0]["illuminance"].get("grid").is_none());
    assert!(
        v["areas"][1]["luminance"]["observers"][0]
            .get("grid")
            .is_none()
    );
    assert!(v["areas"][1]["luminance"]["lav"].as_f64().unwrap() > 0.0);
}

/// `include` (body or query) leaves out exactly the parts it does not name; the figures stay
/// the same numbers; the query parameter replaces the body's; an unknown part is 422
/// `query.include`, an unknown body value 422 naming `include`.
#[tokio::test]
async fn include_leaves_out_grids_and_ti_positions() {
    let s = Server::start();
    let post = |path: &'static str, sc: serde_json::Value| {
        let r = s.post_json(path, &sc).send();
        async move { r.await.unwrap() }
    };
    let json = |r: reqwest::Response| async move {
        assert_eq!(r.status().as_u16(), 200);
        r.json::<serde_json::Value>().await.unwrap()
    };
    let sc = example("two-lane-m-class");
    let obs = |v: &serde_json::Value| v["areas"][1]["luminance"]["observers"][0].clone();
    let full = json(post("/v1/evaluate", sc.clone()).await).await;
    assert!(obs(&full).get("grid").is_some());
    assert!(obs(&full)["ti_positions"].as_array().unwrap().len() > 1);
    check_grid(&obs(&full)["grid"]);
    check_grid(&full["areas"][0]["illuminance"]["grid"]);

    let mut body = sc.clone();
    body["include"] = json!([]);
    let bare = json(post("/v1/evaluate", body.clone()).await).await;
    assert!(obs(&bare).get("grid").is_none());
    assert!(obs(&bare).get("ti_positions").is_none());
    assert!(bare["areas"][0]["illuminance"].get("grid").is_none());
    for key in ["lav", "uo", "ul", "ti", "lv", "lav_initial"] {
        assert_eq!(obs(&bare)[key], obs(&full)[key], "{key}");
    }
    assert_eq!(
        bare["areas"][1]["compliance"],
        full["areas"][1]["compliance"]
    );

    let only_ti = json(post("/v1/evaluate?include=ti_positions", sc.clone()).await).await;
    assert!(obs(&only_ti).get("grid").is_none());
    assert_eq!(obs(&only_ti)["ti_positions"], obs(&full)["ti_positions"]);

    // the query replaces the body: the body asks for nothing, the query for the grids
    let grids = json(post("/v1/evaluate?include=grids", body).await).await;
    assert_eq!(obs(&grids)["grid"], obs(&full)["grid"]);
    assert!(obs(&grids).get("ti_positions").is_none());
    let both = json(post("/v1/evaluate?include=grids,ti_positions", sc.clone()).await).await;
    assert_eq!(both, full);

    let p = problem(
        post("/v1/evaluate?include=grids,heatmap", sc.clone()).await,
        422,
    )
    .await;
    assert_eq!(error_paths(&p), ["query.include"]);
    let mut bad = sc;
    bad["include"] = json!(["grids", "heatmap"]);
    let p = problem(post("/v1/evaluate", bad).await, 422).await;
    assert!(
        error_paths(&p).iter().any(|e| e.starts_with("include")),
        "{p}"
    );
}

#[tokio::test]
async fn malformed_json_is_400() {
    let s = Server::start();
    let r = s
        .post("/v1/evaluate")
        .header("content-type", "application/json")
        .body("{\"profile\": [")
        .send()
        .await
        .unwrap();
    let p = problem(r, 400).await;
    assert_eq!(p["type"], "urn:roadlux:problem:malformed-json");
    assert!(p["detail"].as_str().unwrap().contains("line 1"));
}

#[tokio::test]
async fn wrong_type_missing_and_unknown_fields_are_422_with_paths() {
    let s = Server::start();
    let mut sc = example("two-lane-m-class");
    sc["profile"][1]["width"] = json!("wide");
    let p = problem(s.post_json("/v1/evaluate", &sc).send().await.unwrap(), 422).await;
    assert_eq!(error_paths(&p), ["profile[1].width"]);
    assert!(
        p["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("expected a number")
    );

    let mut sc = example("two-lane-m-class");
    sc["rows"][0].as_object_mut().unwrap().remove("spacing");
    let p = problem(s.post_json("/v1/evaluate", &sc).send().await.unwrap(), 422).await;
    assert!(
        p["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("spacing"),
        "{p}"
    );
    assert_eq!(error_paths(&p), ["rows[0]"]);

    let mut sc = example("two-lane-m-class");
    sc["rows"][0]["spacnig"] = json!(30);
    let p = problem(s.post_json("/v1/evaluate", &sc).send().await.unwrap(), 422).await;
    assert!(
        p["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("spacnig"),
        "{p}"
    );

    let mut sc = example("two-lane-m-class");
    sc["profile"][0]["kind"] = json!("motorway");
    let p = problem(s.post_json("/v1/evaluate", &sc).send().await.unwrap(), 422).await;
    assert_eq!(error_paths(&p), ["profile[0].kind"]);

    let p = problem(
        s.post_json("/v1/evaluate", &json!("a scheme"))
            .send()
            .await
            .unwrap(),
        422,
    )
    .await;
    assert_eq!(error_paths(&p), [""]);
}

#[tokio::test]
async fn invalid_values_are_422_with_every_path() {
    let s = Server::start();
    let mut sc = example("two-lane-m-class");
    sc["profile"][1]["width"] = json!(-3.5);
    sc["rows"][0]["height"] = json!(1.0);
    sc["rows"][0]["maintenance_factor"] = json!(1.5);
    let p = problem(s.post_json("/v1/evaluate", &sc).send().await.unwrap(), 422).await;
    let paths = error_paths(&p);
    for want in [
        "profile[1].width",
        "rows[0].height",
        "rows[0].maintenance_factor",
    ] {
        assert!(
            paths.iter().any(|x| x == want),
            "{want} missing in {paths:?}"
        );
    }
    let mut sc = example("two-lane-m-class");
    sc["profile"][1]["class"] = json!("M9");
    let p = problem(s.post_json("/v1/evaluate", &sc).send().await.unwrap(), 422).await;
    assert_eq!(error_paths(&p), ["profile[1].class"]);
    let mut sc = example("two-lane-m-class");
    sc["profile"][1]["surface"] = json!("R7");
    let p = problem(s.post_json("/v1/evaluate", &sc).send().await.unwrap(), 422).await;
    assert_eq!(error_paths(&p), ["profile[1].surface"]);
}

/// "All problems at once": a class problem is reported together with the scheme's value
/// problems, not after they are fixed (also for a job, which validates the same way).
#[tokio::test]
async fn class_and_value_problems_come_in_one_answer() {
    let s = Server::start();
    let mut sc = example("two-lane-m-class");
    sc["rows"][0]["spacing"] = json!(-27.0);
    sc["profile"][1]["class"] = json!("M9");
    sc["profile"][0]["class"] = json!("M3"); // an M class on a footway
    for path in ["/v1/evaluate", "/v1/jobs"] {
        let p = problem(s.post_json(path, &sc).send().await.unwrap(), 422).await;
        let mut paths = error_paths(&p);
        paths.sort();
        assert_eq!(
            paths,
            ["profile[0].class", "profile[1].class", "rows[0].spacing"],
            "{path}: {p}"
        );
    }
}

#[tokio::test]
async fn photometry_errors_name_the_row() {
    let s = Server::start();
    let mut sc = example("two-lane-m-class");
    sc["rows"][0]["photometry"] = json!({"id": "feedbeef"});
    let p = problem(s.post_json("/v1/evaluate", &sc).send().await.unwrap(), 422).await;
    assert_eq!(error_paths(&p), ["rows[0].photometry.id"]);

    let mut sc = example("two-lane-m-class");
    sc["rows"][0]["photometry"] = json!({"ies": "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 19\n"});
    let p = problem(s.post_json("/v1/evaluate", &sc).send().await.unwrap(), 422).await;
    let paths = error_paths(&p);
    assert!(
        !paths.is_empty() && paths.iter().all(|x| x == "rows[0].photometry.ies"),
        "{p}"
    );
    assert!(p["errors"][0]["line"].as_u64().is_some(), "{p}");

    // An LDT file under "ies" is refused with a hint.
    let ldt = std::fs::read_to_string(http_support::repo_file(
        "examples/photometry/street-lantern.ldt",
    ))
    .unwrap();
    let mut sc = example("two-lane-m-class");
    sc["rows"][0]["photometry"] = json!({"ies": ldt});
    let p = problem(s.post_json("/v1/evaluate", &sc).send().await.unwrap(), 422).await;
    assert_eq!(error_paths(&p), ["rows[0].photometry.ies"]);

    let mut sc = example("two-lane-m-class");
    sc["rows"][0]["photometry"] = json!({});
    let p = problem(s.post_json("/v1/evaluate", &sc).send().await.unwrap(), 422).await;
    assert_eq!(error_paths(&p), ["rows[0].photometry"]);
}

#[tokio::test]
async fn uploaded_photometry_by_id() {
    let s = Server::start();
    let ldt = std::fs::read(http_support::repo_file(
        "examples/photometry/street-lantern.ldt",
    ))
    .unwrap();
    let up: serde_json::Value = s
        .post("/v1/photometry")
        .body(ldt)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let inline: serde_json::Value = s
        .post_json("/v1/evaluate", &example("two-lane-m-class"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let mut sc = example("two-lane-m-class");
    sc["rows"][0]["photometry"] = json!({"id": up["id"]});
    let by_id: serde_json::Value = s
        .post_json("/v1/evaluate", &sc)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    // The same file by id or inline gives the same numbers.
    assert_eq!(by_id["areas"], inline["areas"]);
}

#[tokio::test]
async fn over_limit_points_and_luminaires_are_422() {
    let s = Server::start_with(&[
        ("ROADLUX_MAX_POINTS", "100"),
        ("ROADLUX_MAX_LUMINAIRES", "5"),
    ]);
    let p = problem(
        s.post_json("/v1/evaluate", &example("two-lane-m-class"))
            .send()
            .await
            .unwrap(),
        422,
    )
    .await;
    let text = p.to_string();
    assert!(text.contains("limit of 100"), "{text}");
    assert!(text.contains("limit of 5"), "{text}");
}

#[tokio::test]
async fn oversized_body_is_413_and_wrong_media_type_415() {
    let s = Server::start_with(&[("ROADLUX_MAX_BODY_BYTES", "2048")]);
    let p = problem(
        s.post_json("/v1/evaluate", &example("two-lane-m-class"))
            .send()
            .await
            .unwrap(),
        413,
    )
    .await;
    assert_eq!(p["type"], "urn:roadlux:problem:body-too-large");
    let r = s
        .post("/v1/evaluate")
        .header("content-type", "text/csv")
        .body("a,b")
        .send()
        .await
        .unwrap();
    problem(r, 415).await;
}

#[tokio::test]
async fn time_limit_gives_408_and_stops_the_calculation() {
    let s = Server::start_with(&[
        ("ROADLUX_REQUEST_TIMEOUT_S", "0.3"),
        ("ROADLUX_MAX_POINTS", "100000000"),
    ]);
    let t0 = std::time::Instant::now();
    let r = s
        .post_json("/v1/evaluate", &heavy_scheme(20_000, 40))
        .send()
        .await
        .unwrap();
    let p = problem(r, 408).await;
    assert_eq!(p["type"], "urn:roadlux:problem:timeout");
    assert!(t0.elapsed() < Duration::from_secs(5));
    // The rayon work saw the cancel flag: the pool drains promptly.
    let idle = wait_pool_idle(&s, Duration::from_secs(3)).await;
    assert!(
        idle.is_some(),
        "the calculation kept running after the timeout"
    );
    assert_eq!(
        s.metric(r#"roadlux_evaluations_total{outcome="cancelled"}"#)
            .await,
        Some(1.0)
    );
}

#[tokio::test]
async fn client_gone_stops_the_calculation() {
    let s = Server::start_with(&[("ROADLUX_MAX_POINTS", "100000000")]);
    let c = reqwest::Client::builder()
        .timeout(Duration::from_millis(300))
        .build()
        .unwrap();
    let r = c
        .post(s.url("/v1/evaluate"))
        .json(&heavy_scheme(20_000, 40))
        .send()
        .await;
    assert!(
        r.is_err(),
        "the request should have timed out on the client side"
    );
    let idle = wait_pool_idle(&s, Duration::from_secs(3)).await;
    assert!(
        idle.is_some(),
        "the calculation kept running after the client left"
    );
}

#[tokio::test]
async fn busy_pool_answers_503_with_retry_after() {
    let s = Server::start_with(&[
        ("ROADLUX_MAX_CONCURRENT_EVALUATIONS", "1"),
        ("ROADLUX_MAX_POINTS", "100000000"),
    ]);
    let heavy = heavy_scheme(20_000, 40);
    let c = s.client.clone();
    let url = s.url("/v1/evaluate");
    let slow = tokio::spawn(async move {
        c.post(url)
            .json(&heavy)
            .timeout(Duration::from_secs(2))
            .send()
            .await
    });
    // Wait until the heavy one holds the only slot.
    let t0 = std::time::Instant::now();
    while s.metric(r#"roadlux_pool_busy{pool="sync"}"#).await != Some(1.0) {
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "heavy evaluation never started"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let r = s
        .post_json("/v1/evaluate", &example("two-lane-m-class"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["retry-after"], "1");
    let p = problem(r, 503).await;
    assert_eq!(p["type"], "urn:roadlux:problem:busy");
    let _ = slow.await;
    assert!(wait_pool_idle(&s, Duration::from_secs(3)).await.is_some());
    // A slot is free again.
    let r = s
        .post_json("/v1/evaluate", &example("two-lane-m-class"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
}
