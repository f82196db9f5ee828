//! Hostile input over HTTP (real sockets, server on port 0): every count a client can send is
//! refused before any allocation with a 422 naming its JSON path, out-of-range floats never
//! reach a result as `null`, JSON endpoints want application/json, client request ids are
//! sanitised, the HTML pages carry security headers, foreign Host headers are refused. After
//! every class the server is alive and a normal evaluation still answers.

mod http_support;

use std::collections::BTreeSet;
use std::time::Duration;

use http_support::{Server, error_paths, example, problem, repo_file};
use serde_json::{Value, json};

/// Counts sent for every count-like field.
const COUNTS: [u64; 4] = [
    100_000,
    1_000_000_000,
    1_000_000_000_000_000,
    1_000_000_000_000_000_000,
];
/// Floats sent for every float field.
const FLOATS: [f64; 3] = [1e308, 5e-324, -0.0];

/// The answer must come within this liveness bound (not a performance figure).
const ANSWER_WITHIN: Duration = Duration::from_secs(2);

fn scheme() -> Value {
    let mut s = example("two-lane-m-class");
    s["include_grids"] = json!(false);
    s
}

/// Sets `value` at a dotted path with `[i]` indices, creating objects on the way.
fn set(v: &mut Value, path: &str, value: Value) {
    let mut cur = v;
    let parts: Vec<&str> = path.split('.').collect();
    for (n, part) in parts.iter().enumerate() {
        let (key, idx) = match part.find('[') {
            Some(i) => (
                &part[..i],
                Some(part[i + 1..part.len() - 1].parse::<usize>().unwrap()),
            ),
            None => (*part, None),
        };
        let last = n + 1 == parts.len() && idx.is_none();
        if last {
            cur[key] = value;
            return;
        }
        if cur.get(key).is_none() || cur[key].is_null() {
            cur[key] = json!({});
        }
        cur = &mut cur[key];
        if let Some(i) = idx {
            if n + 1 == parts.len() {
                cur[i] = value;
                return;
            }
            cur = &mut cur[i];
        }
    }
}

async fn post_within(s: &Server, path: &str, body: &Value) -> reqwest::Response {
    tokio::time::timeout(ANSWER_WITHIN, s.post_json(path, body).send())
        .await
        .unwrap_or_else(|_| panic!("no answer to POST {path} within {ANSWER_WITHIN:?}"))
        .unwrap()
}

/// The server is alive and a normal evaluation still gives a complete result.
async fn still_serves(s: &Server) {
    let r = post_within(s, "/v1/evaluate", &scheme()).await;
    assert_eq!(
        r.status(),
        200,
        "a normal evaluation after the hostile ones"
    );
    let v: Value = r.json().await.unwrap();
    assert_no_null_numbers(&v, "after hostile input");
}

/// Property names that the OpenAPI document declares as plain numbers (never nullable) in
/// every schema that has them.
fn never_null_numbers() -> BTreeSet<String> {
    let text = std::fs::read_to_string(repo_file("openapi/openapi.json")).unwrap();
    let doc: Value = serde_json::from_str(&text).unwrap();
    let (mut plain, mut nullable) = (BTreeSet::new(), BTreeSet::new());
    fn walk(v: &Value, plain: &mut BTreeSet<String>, nullable: &mut BTreeSet<String>) {
        match v {
            Value::Object(m) => {
                if let Some(Value::Object(props)) = m.get("properties") {
                    for (k, p) in props {
                        let t = &p["type"];
                        let is_num = |t: &Value| t == "number" || t == "integer";
                        if is_num(t) {
                            plain.insert(k.clone());
                        } else {
                            nullable.insert(k.clone());
                        }
                    }
                }
                for x in m.values() {
                    walk(x, plain, nullable);
                }
            }
            Value::Array(a) => a.iter().for_each(|x| walk(x, plain, nullable)),
            _ => {}
        }
    }
    walk(&doc["components"], &mut plain, &mut nullable);
    plain.difference(&nullable).cloned().collect()
}

/// Fails when a property the schema declares as a plain number is `null` (a non-finite f64
/// serialises as null), or any array of numbers holds a null.
fn assert_no_null_numbers(v: &Value, what: &str) {
    let keys = never_null_numbers();
    fn walk(v: &Value, at: &str, keys: &BTreeSet<String>, what: &str) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    let p = format!("{at}.{k}");
                    assert!(
                        !(x.is_null() && keys.contains(k)),
                        "{what}: {p} is null where the schema says number"
                    );
                    walk(x, &p, keys, what);
                }
            }
            Value::Array(a) => {
                let numbers = a.iter().any(Value::is_number);
                for (i, x) in a.iter().enumerate() {
                    assert!(
                        !(numbers && x.is_null()),
                        "{what}: {at}[{i}] is null in an array of numbers"
                    );
                    walk(x, &format!("{at}[{i}]"), keys, what);
                }
            }
            _ => {}
        }
    }
    walk(v, "$", &keys, what);
}

#[tokio::test]
async fn example_results_have_no_null_numbers() {
    let s = Server::start();
    for name in [
        "two-lane-m-class",
        "dual-carriageway-twin-central",
        "residential-p-class",
    ] {
        let r = s
            .post_json("/v1/evaluate", &example(name))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200, "{name}");
        let v: Value = r.json().await.unwrap();
        assert_no_null_numbers(&v, name);
    }
}

#[tokio::test]
async fn counts_are_refused_with_their_path_before_any_work() {
    let s = Server::start();
    let fields = [
        ("rules.ti.positions", "rules.ti.positions"),
        ("rules.n", "rules.n"),
        ("rules.points_per_lane", "rules.points_per_lane"),
        (
            "rules.illuminance_points_across",
            "rules.illuminance_points_across",
        ),
        ("profile[1].lanes", "profile[1].lanes"),
    ];
    for (field, path) in fields {
        for n in COUNTS {
            let mut body = scheme();
            set(&mut body, field, json!(n));
            let r = post_within(&s, "/v1/evaluate", &body).await;
            let p = problem(r, 422).await;
            assert_eq!(error_paths(&p), [path], "{field} = {n}: {p}");
            let msg = p["errors"][0]["message"].as_str().unwrap();
            assert!(
                msg.contains("limit"),
                "{field} = {n}: the limit is named: {msg}"
            );
        }
    }
    still_serves(&s).await;
}

#[tokio::test]
async fn luminaires_in_reach_name_the_row_spacing() {
    let s = Server::start();
    for spacing in [1e-3, 1e-6, 1e-9, 5e-324] {
        let mut body = scheme();
        body["rows"][0]["spacing"] = json!(spacing);
        let r = post_within(&s, "/v1/evaluate", &body).await;
        let p = problem(r, 422).await;
        assert_eq!(
            error_paths(&p),
            ["rows[0].spacing"],
            "spacing {spacing}: {p}"
        );
    }
    still_serves(&s).await;
}

#[tokio::test]
async fn counts_inside_an_optimisation_are_refused_before_acceptance() {
    let s = Server::start();
    for n in COUNTS {
        let mut body = example("optimise-two-lane");
        set(&mut body, "base.rules.ti.positions", json!(n));
        let r = post_within(&s, "/v1/jobs/optimise", &body).await;
        let p = problem(r, 422).await;
        assert_eq!(error_paths(&p), ["base.rules.ti.positions"], "{n}: {p}");
    }
    for refine in [1e-5, 1e-9, 1e-12, 5e-324] {
        let mut body = example("optimise-two-lane");
        body["spacing"] = json!({"max": {"min": 20.0, "max": 40.0, "step": 1.0, "refine": refine}});
        let r = post_within(&s, "/v1/jobs/optimise", &body).await;
        let p = problem(r, 422).await;
        assert_eq!(
            error_paths(&p),
            ["spacing.max.refine"],
            "refine {refine}: {p}"
        );
    }
    for step in [1e-5, 1e-9, 1e-12] {
        let mut body = example("optimise-two-lane");
        body["spacing"] = json!({"max": {"min": 20.0, "max": 40.0, "step": step}});
        let r = post_within(&s, "/v1/jobs/optimise", &body).await;
        let p = problem(r, 422).await;
        assert!(!error_paths(&p).is_empty(), "step {step}: {p}");
    }
    still_serves(&s).await;
}

#[tokio::test]
async fn out_of_range_floats_are_refused_or_give_finite_numbers() {
    let s = Server::start();
    let fields = [
        "rows[0].flux_factor",
        "rows[0].power_w",
        "rows[0].maintenance_factor",
        "rows[0].x_offset",
        "rows[0].height",
        "profile[1].q0",
        "profile[1].width",
        "rules.ti.max_distance",
    ];
    for field in fields {
        for x in FLOATS {
            let mut body = scheme();
            set(&mut body, field, json!(x));
            let r = post_within(&s, "/v1/evaluate", &body).await;
            let status = r.status().as_u16();
            if status == 200 {
                let v: Value = r.json().await.unwrap();
                assert_no_null_numbers(&v, &format!("{field} = {x:e}"));
            } else {
                let p = problem(r, 422).await;
                assert_eq!(error_paths(&p), [field], "{field} = {x:e}: {p}");
            }
        }
        // the largest value is always refused
        let mut body = scheme();
        set(&mut body, field, json!(1e308));
        let p = problem(post_within(&s, "/v1/evaluate", &body).await, 422).await;
        assert_eq!(error_paths(&p), [field]);
    }
    still_serves(&s).await;
}

/// An IES file whose candela values are `cd` (one plane, two angles).
fn ies_with(cd: f64) -> String {
    format!("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0\n1 1 60\n0 90\n0\n{cd} {cd}\n")
}

#[tokio::test]
async fn absurd_candela_values_are_refused_by_the_reader() {
    let s = Server::start();
    for cd in [1e308, 1e300, 1e20] {
        let r = tokio::time::timeout(
            ANSWER_WITHIN,
            s.post("/v1/photometry")
                .header("content-type", "text/plain")
                .body(ies_with(cd))
                .send(),
        )
        .await
        .unwrap()
        .unwrap();
        let status = r.status().as_u16();
        assert_eq!(status, 422, "candela {cd:e}");
        let mut body = scheme();
        body["rows"][0]["photometry"] = json!({"ies": ies_with(cd)});
        let p = problem(post_within(&s, "/v1/evaluate", &body).await, 422).await;
        assert_eq!(
            error_paths(&p),
            ["rows[0].photometry.ies"],
            "candela {cd:e}"
        );
    }
    still_serves(&s).await;
}

#[tokio::test]
async fn json_endpoints_want_application_json() {
    let s = Server::start();
    let text = serde_json::to_string(&scheme()).unwrap();
    for path in [
        "/v1/evaluate",
        "/v1/jobs",
        "/v1/jobs/optimise",
        "/v1/jobs/batch",
    ] {
        for ct in [
            None,
            Some("text/plain"),
            Some("application/x-www-form-urlencoded"),
        ] {
            let mut req = s.post(path).body(text.clone());
            if let Some(ct) = ct {
                req = req.header("content-type", ct);
            }
            let r = req.send().await.unwrap();
            problem(r, 415).await;
        }
    }
    still_serves(&s).await;
}

#[tokio::test]
async fn client_request_ids_are_kept_only_when_safe() {
    let s = Server::start();
    let r = s
        .get("/healthz")
        .header("x-request-id", "trace-42.a_b:c")
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["x-request-id"], "trace-42.a_b:c");
    let long = "a".repeat(10_000);
    for bad in [long.as_str(), "a b", "x\"}{forged", "ü"] {
        let Ok(v) = reqwest::header::HeaderValue::from_bytes(bad.as_bytes()) else {
            continue;
        };
        let r = s
            .get("/healthz")
            .header("x-request-id", v)
            .send()
            .await
            .unwrap();
        let got = r.headers()["x-request-id"].to_str().unwrap().to_string();
        assert_ne!(got, bad);
        assert!(got.len() <= 128 && !got.contains(' '), "{got}");
    }
    still_serves(&s).await;
}

#[tokio::test]
async fn docs_carry_security_headers() {
    let s = Server::start();
    let r = s.get("/docs/").send().await.unwrap();
    assert_eq!(r.status(), 200);
    let h = r.headers();
    assert!(h["content-type"].to_str().unwrap().starts_with("text/html"));
    assert_eq!(h["x-content-type-options"], "nosniff");
    assert_eq!(h["x-frame-options"], "DENY");
    let csp = h["content-security-policy"].to_str().unwrap();
    assert!(csp.contains("frame-ancestors 'none'"), "{csp}");
    let r = s.get("/healthz").send().await.unwrap();
    assert_eq!(r.headers()["x-content-type-options"], "nosniff");
}

#[tokio::test]
async fn foreign_host_headers_are_refused_on_loopback() {
    let s = Server::start();
    for host in ["evil.example", "127.0.0.1.evil.example:80", "attacker:8080"] {
        let r = s.get("/healthz").header("host", host).send().await.unwrap();
        problem(r, 421).await;
    }
    let port = s.base.rsplit(':').next().unwrap().to_string();
    let r = s
        .get("/healthz")
        .header("host", format!("localhost:{port}"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    still_serves(&s).await;

    let any = Server::start_with(&[("ROADLUX_ALLOWED_HOSTS", "*")]);
    let r = any
        .get("/healthz")
        .header("host", "evil.example")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
}

/// Statuses the committed OpenAPI document lists for `method path`.
fn documented(method: &str, path: &str) -> BTreeSet<String> {
    let text = std::fs::read_to_string(repo_file("openapi/openapi.json")).unwrap();
    let doc: Value = serde_json::from_str(&text).unwrap();
    doc["paths"][path][method]["responses"]
        .as_object()
        .unwrap_or_else(|| panic!("{method} {path} not in the document"))
        .keys()
        .cloned()
        .collect()
}

#[tokio::test]
async fn bad_query_parameters_are_documented_422s_naming_the_parameter() {
    let s = Server::start();
    for q in [
        "tilt_angle=null",
        "tilt_angle=inf",
        "tilt_angle=1e308",
        "colour=red",
    ] {
        let r = s
            .post(&format!("/v1/photometry?{q}"))
            .header("content-type", "text/plain")
            .body("IESNA:LM-63-2002\n")
            .send()
            .await
            .unwrap();
        let p = problem(r, 422).await;
        let name = q.split('=').next().unwrap();
        assert_eq!(error_paths(&p), [name], "{q}: {p}");
    }
    assert!(documented("post", "/v1/photometry").contains("422"));
    let id = "00000000-0000-0000-0000-000000000000";
    for q in ["limit=0", "limit=1001", "offset=-1", "x-unknown=42"] {
        let r = s.get(&format!("/v1/jobs/{id}?{q}")).send().await.unwrap();
        let p = problem(r, 422).await;
        assert_eq!(error_paths(&p), [q.split('=').next().unwrap()], "{q}: {p}");
    }
    assert!(documented("get", "/v1/jobs/{id}").contains("422"));
    still_serves(&s).await;
}

#[test]
fn layer_statuses_and_bounds_are_in_the_document() {
    for (m, p) in [
        ("get", "/healthz"),
        ("get", "/v1/jobs/{id}"),
        ("post", "/v1/evaluate"),
    ] {
        let d = documented(m, p);
        assert!(d.contains("408") && d.contains("421"), "{m} {p}: {d:?}");
    }
    for (m, p) in [("post", "/v1/evaluate"), ("post", "/v1/jobs/batch")] {
        let d = documented(m, p);
        assert!(d.contains("413") && d.contains("415"), "{m} {p}: {d:?}");
    }
    let text = std::fs::read_to_string(repo_file("openapi/openapi.json")).unwrap();
    let doc: Value = serde_json::from_str(&text).unwrap();
    let row = &doc["components"]["schemas"]["RowDto"]["properties"];
    let bound = |f: &str, b: &str| row[f][b].as_f64();
    assert_eq!(bound("flux_factor", "maximum"), Some(100.0));
    assert_eq!(bound("maintenance_factor", "minimum"), Some(0.01));
    assert_eq!(bound("power_w", "maximum"), Some(100_000.0));
    assert_eq!(bound("x_offset", "minimum"), Some(-100_000.0));
    let params = doc["paths"]["/v1/jobs/{id}"]["get"]["parameters"]
        .as_array()
        .unwrap();
    let limit = params.iter().find(|p| p["name"] == "limit").unwrap();
    assert_eq!(
        (
            limit["schema"]["minimum"].as_f64(),
            limit["schema"]["maximum"].as_f64()
        ),
        (Some(1.0), Some(1000.0))
    );
}

#[tokio::test]
async fn uploads_share_the_evaluation_slots() {
    let s = Server::start_with(&[
        ("ROADLUX_MAX_CONCURRENT_EVALUATIONS", "1"),
        ("ROADLUX_MAX_POINTS", "100000000"),
        ("ROADLUX_MAX_CONTRIBUTIONS", "100000000000"),
    ]);
    // One long evaluation holds the only slot ...
    let heavy = http_support::heavy_scheme(20_000, 40);
    let req = s.post_json("/v1/evaluate", &heavy).send();
    let running = tokio::spawn(req);
    let t0 = std::time::Instant::now();
    while s.metric(r#"roadlux_pool_busy{pool="sync"}"#).await != Some(1.0) {
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "the evaluation never started"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    // ... so both uploads are turned away with 503 + Retry-After instead of queueing.
    for path in ["/v1/surfaces", "/v1/photometry"] {
        let r = s
            .post(path)
            .header("content-type", "text/plain")
            .body("not a file")
            .send()
            .await
            .unwrap();
        assert!(r.headers().contains_key("retry-after"), "{path}");
        problem(r, 503).await;
        assert!(documented("post", path).contains("503"), "{path}");
    }
    // Client gone: the evaluation is cancelled, the slot comes back, the upload is parsed.
    running.abort();
    assert!(
        http_support::wait_pool_idle(&s, Duration::from_secs(5))
            .await
            .is_some()
    );
    let r = s
        .post("/v1/surfaces")
        .header("content-type", "text/plain")
        .body("not a file")
        .send()
        .await
        .unwrap();
    problem(r, 422).await;
}

#[tokio::test]
async fn photometry_store_counts_parsed_bytes_and_metrics_show_the_budgets() {
    let s = Server::start_with(&[("ROADLUX_PHOTOMETRY_STORE_BYTES", "50000000")]);
    let text =
        std::fs::read_to_string(repo_file("examples/photometry/street-lantern.ldt")).unwrap();
    let r = s
        .post("/v1/photometry")
        .header("content-type", "text/plain")
        .body(text.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let held = s
        .metric(r#"roadlux_store_bytes{store="photometry"}"#)
        .await
        .unwrap();
    // The parsed table (C planes × γ angles of f64, plus the axes) is what is held: a file of
    // C planes × γ angles holds at least 8 bytes per intensity, whatever its text size.
    let v: Value = r.json().await.unwrap();
    let n = |k: &str| v[k].as_array().unwrap().len() as f64;
    let cells = n("c_planes") * n("gamma_angles");
    assert!(cells > 100.0, "{v}");
    assert!(held >= cells * 8.0, "held {held} < {cells} cells × 8 bytes");
    assert_eq!(
        s.metric(r#"roadlux_store_budget_bytes{store="photometry"}"#)
            .await,
        Some(50_000_000.0)
    );
    assert_eq!(
        s.metric(r#"roadlux_store_budget_bytes{store="surface"}"#)
            .await,
        Some(16.0 * 1024.0 * 1024.0)
    );
}

/// A valid IES file of `planes` C-planes × 181 γ angles (about 1.7 KB per plane).
fn big_ies(planes: usize) -> String {
    let g: Vec<String> = (0..181).map(|i| format!("{:.4}", i as f64)).collect();
    let c: Vec<String> = (0..planes)
        .map(|i| format!("{:.6}", i as f64 * 360.0 / (planes - 1) as f64))
        .collect();
    let row = vec!["1234.5678"; 181].join(" ");
    let mut s = format!(
        "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 181 {planes} 1 2 0 0 0\n1 1 60\n{}\n{}\n",
        g.join(" "),
        c.join(" ")
    );
    for _ in 0..planes {
        s.push_str(&row);
        s.push('\n');
    }
    s
}

#[tokio::test]
async fn an_upload_whose_client_goes_away_stops_parsing() {
    let s = Server::start_with(&[
        ("ROADLUX_REQUEST_TIMEOUT_S", "120"),
        ("ROADLUX_MAX_BODY_BYTES", "67108864"),
        ("ROADLUX_PHOTOMETRY_STORE_BYTES", "1073741824"),
    ]);
    // seconds of parsing in a debug build
    let text = big_ies(20_000);
    let url = s.url("/v1/photometry");
    let upload = tokio::spawn(async move {
        reqwest::Client::new()
            .post(url)
            .header("content-type", "text/plain")
            .body(text)
            .send()
            .await
    });
    let busy = r#"roadlux_pool_busy{pool="sync"}"#;
    let t0 = std::time::Instant::now();
    while s.metric(busy).await != Some(1.0) {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the parse never started"
        );
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    upload.abort(); // the client goes away while the file is being read
    let idle = http_support::wait_pool_idle(&s, Duration::from_secs(1)).await;
    assert!(
        idle.is_some(),
        "the parse kept running after the client left"
    );
    still_serves(&s).await;
}

/// R3 with every value replaced by `v` (r × 10⁴), and an optional `# q0:` line.
fn r3_with(v: &str, q0: Option<&str>) -> String {
    let src = std::fs::read_to_string(repo_file("tables/R3.csv")).unwrap();
    let mut out = String::new();
    if let Some(q) = q0 {
        out.push_str(&format!("# q0: {q}\n"));
    }
    for (i, line) in src.lines().enumerate() {
        if i == 0 || line.starts_with('#') {
            out.push_str(line);
        } else {
            let mut cells = line.split(',');
            out.push_str(cells.next().unwrap());
            for _ in cells {
                out.push(',');
                out.push_str(v);
            }
        }
        out.push('\n');
    }
    out
}

#[tokio::test]
async fn absurd_r_table_values_and_q0_scalings_are_refused() {
    let s = Server::start();
    for v in ["1.7e308", "1e300", "1e20", "100001"] {
        let r = s
            .post("/v1/surfaces")
            .header("content-type", "text/plain")
            .body(r3_with(v, None))
            .send()
            .await
            .unwrap();
        let p = problem(r, 422).await;
        assert_eq!(error_paths(&p), ["body"], "r × 10⁴ = {v}: {p}");
    }
    // the largest accepted value still evaluates to finite numbers
    let r = s
        .post("/v1/surfaces")
        .header("content-type", "text/plain")
        .body(r3_with("100000", None))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let mut body = scheme();
    body["profile"][1]["surface"] = json!(id);
    let r = post_within(&s, "/v1/evaluate", &body).await;
    assert_eq!(r.status(), 200);
    assert_no_null_numbers(&r.json().await.unwrap(), "r × 10⁴ = 100000");
    // a tiny nominal Q0 scaled up to a normal one would multiply r by 1e299
    let r = s
        .post("/v1/surfaces")
        .header("content-type", "text/plain")
        .body(r3_with("300", Some("1e-300")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let mut body = scheme();
    body["profile"][1]["surface"] = json!(id);
    body["profile"][1]["q0"] = json!(0.07);
    let p = problem(post_within(&s, "/v1/evaluate", &body).await, 422).await;
    assert_eq!(error_paths(&p), ["profile[1].q0"], "{p}");
    still_serves(&s).await;
}

#[tokio::test]
async fn every_input_at_its_bound_together_still_gives_finite_numbers() {
    let s = Server::start();
    // r × 10⁴ = 100 000 everywhere (the largest accepted r)
    let r = s
        .post("/v1/surfaces")
        .header("content-type", "text/plain")
        .body(r3_with("100000", None))
        .send()
        .await
        .unwrap();
    let id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    // 1e9 cd in every direction (the largest accepted intensity)
    let gammas: Vec<String> = (0..=36).map(|i| (i * 5).to_string()).collect();
    let cs: Vec<String> = (0..=24).map(|i| (i * 15).to_string()).collect();
    let row = vec!["1e9"; gammas.len()].join(" ");
    let mut ies = format!(
        "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 {} {} 1 2 0 0 0\n1 1 60\n{}\n{}\n",
        gammas.len(),
        cs.len(),
        gammas.join(" "),
        cs.join(" ")
    );
    for _ in &cs {
        ies.push_str(&row);
        ies.push('\n');
    }
    let mut body = scheme();
    body["profile"][1]["surface"] = json!(id);
    for row in body["rows"].as_array_mut().unwrap() {
        row["photometry"] = json!({ "ies": ies });
        row["flux_factor"] = json!(100.0);
        row["maintenance_factor"] = json!(1.0);
        row["power_w"] = json!(100_000.0);
    }
    let r = post_within(&s, "/v1/evaluate", &body).await;
    assert_eq!(r.status(), 200);
    let v: Value = r.json().await.unwrap();
    assert_no_null_numbers(&v, "every input at its bound");
    let lav = v["areas"][1]["luminance"]["lav"].as_f64().unwrap();
    assert!(lav > 1e9 && lav < 1e20, "Lav {lav}");
}
