//! Black-box tests of the system endpoints, error shapes, request ids, logs, shutdown and the
//! committed OpenAPI document.

mod http_support;

use std::time::Duration;

use http_support::{Server, problem, repo_file};

#[tokio::test]
async fn healthz_readyz_metrics() {
    let s = Server::start();
    let h: serde_json::Value = s
        .get("/healthz")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(h["status"], "ok");
    assert_eq!(h["version"], env!("CARGO_PKG_VERSION"));

    let r = s.get("/readyz").send().await.unwrap();
    assert_eq!(r.status(), 200);
    let r: serde_json::Value = r.json().await.unwrap();
    assert_eq!(r["status"], "ready");
    assert_eq!(r["job_queue_len"], 64);

    let m = s.get("/metrics").send().await.unwrap();
    assert_eq!(m.status(), 200);
    assert!(
        m.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/plain")
    );
    let text = m.text().await.unwrap();
    // The two earlier requests are counted by route and status.
    assert!(
        text.contains(
            r#"roadlux_http_requests_total{route="/healthz",method="GET",status="200"} 1"#
        ),
        "{text}"
    );
    assert!(
        text.contains(
            r#"roadlux_http_requests_total{route="/readyz",method="GET",status="200"} 1"#
        )
    );
    assert!(text.contains(r#"roadlux_http_request_duration_seconds_count{route="/healthz"} 1"#));
    for name in [
        "roadlux_jobs{status=\"queued\"}",
        "roadlux_pool_busy{pool=\"jobs\"}",
        "roadlux_evaluations_total{outcome=\"ok\"}",
    ] {
        assert!(text.contains(name), "missing {name}");
    }
}

#[tokio::test]
async fn unknown_route_and_wrong_method_are_problem_json() {
    let s = Server::start();
    let p = problem(s.get("/v1/nothing-here").send().await.unwrap(), 404).await;
    assert_eq!(p["instance"], "/v1/nothing-here");
    let p = problem(s.post("/healthz").send().await.unwrap(), 405).await;
    assert_eq!(p["type"], "urn:roadlux:problem:method-not-allowed");
}

#[tokio::test]
async fn request_id_is_made_or_kept() {
    let s = Server::start();
    let r = s.get("/healthz").send().await.unwrap();
    let made = r.headers()["x-request-id"].to_str().unwrap().to_string();
    assert_eq!(made.len(), 36, "a UUID: {made}");
    let r = s
        .get("/healthz")
        .header("x-request-id", "client-chosen-42")
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["x-request-id"], "client-chosen-42");
    // Problems carry it too.
    let r = s
        .get("/nope")
        .header("x-request-id", "rid-7")
        .send()
        .await
        .unwrap();
    let p = problem(r, 404).await;
    assert_eq!(p["request_id"], "rid-7");
}

#[tokio::test]
async fn json_logs_carry_the_request_id() {
    let s = Server::start_with(&[("ROADLUX_LOG_FORMAT", "json")]);
    s.get("/healthz")
        .header("x-request-id", "log-me-123")
        .send()
        .await
        .unwrap();
    let mut found = false;
    for _ in 0..100 {
        let err = s.stderr();
        for line in err.lines() {
            let v: serde_json::Value = serde_json::from_str(line)
                .unwrap_or_else(|e| panic!("log line is not JSON ({e}): {line}"));
            if line.contains("log-me-123") {
                assert!(v["timestamp"].is_string());
                found = true;
            }
        }
        if found {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert!(found, "no log line with the request id:\n{}", s.stderr());
}

/// In JSON log mode every line the service prints is one JSON object: the "listening on"
/// line on stdout, the request and shutdown logs on stderr, and a start-up failure.
#[tokio::test]
async fn json_log_mode_prints_only_json_lines() {
    let json = [("ROADLUX_LOG_FORMAT", "json")];
    let mut s = Server::start_with(&json);
    assert_eq!(s.get("/healthz").send().await.unwrap().status(), 200);
    assert_eq!(s.get("/no-such-route").send().await.unwrap().status(), 404);
    let addr = s.base.strip_prefix("http://").unwrap().to_string();
    // A second server on the same address cannot listen: its error is a JSON line too.
    let failed = std::process::Command::new(http_support::bin())
        .args(["serve", "--addr", &addr])
        .env("ROADLUX_LOG_FORMAT", "json")
        .output()
        .unwrap();
    assert!(!failed.status.success());
    let failed_err = String::from_utf8_lossy(&failed.stderr).into_owned();
    let failed_out = String::from_utf8_lossy(&failed.stdout).into_owned();
    assert!(failed_err.contains("cannot listen"), "{failed_err}");
    assert!(
        s.terminate(Duration::from_secs(10))
            .is_some_and(|st| st.success())
    );
    let stdout = s.stdout_lines();
    assert!(stdout[0].contains("listening on"), "{stdout:?}");
    let stderr = s.stderr();
    let lines: Vec<&str> = stdout
        .iter()
        .map(String::as_str)
        .chain(stderr.lines())
        .chain(failed_err.lines())
        .chain(failed_out.lines())
        .collect();
    assert!(lines.len() >= 4, "{lines:?}");
    for line in lines {
        let v: serde_json::Value =
            serde_json::from_str(line).unwrap_or_else(|e| panic!("not a JSON line ({e}): {line}"));
        assert!(
            v["timestamp"].is_string() && v["level"].is_string(),
            "{line}"
        );
    }
}

#[tokio::test]
async fn sigterm_shuts_down_cleanly() {
    let mut s = Server::start();
    assert_eq!(s.get("/healthz").send().await.unwrap().status(), 200);
    let status = s
        .terminate(Duration::from_secs(10))
        .expect("exited in time");
    assert!(status.success(), "exit status {status:?}");
}

#[tokio::test]
async fn docs_page_is_served_offline() {
    let s = Server::start();
    let r = s.get("/docs/").send().await.unwrap();
    assert_eq!(r.status(), 200);
    let html = r.text().await.unwrap();
    assert!(html.contains("swagger"), "{html}");
    // The UI's script is served by the binary itself, not a CDN.
    let js = s.get("/docs/swagger-ui-bundle.js").send().await.unwrap();
    assert_eq!(js.status(), 200);
    assert!(js.bytes().await.unwrap().len() > 100_000);
}

/// The committed openapi/openapi.json must equal what the code generates. To refresh it:
/// `cargo run -- openapi > openapi/openapi.json` (or run this test with ROADLUX_UPDATE_OPENAPI=1).
#[tokio::test]
async fn committed_openapi_is_current() {
    let generated = roadlux::api::openapi().to_pretty_json().unwrap();
    let path = repo_file("openapi/openapi.json");
    if std::env::var("ROADLUX_UPDATE_OPENAPI").is_ok() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, format!("{generated}\n")).unwrap();
    }
    let committed = std::fs::read_to_string(&path).expect("openapi/openapi.json exists");
    let a: serde_json::Value = serde_json::from_str(&committed).unwrap();
    let b: serde_json::Value = serde_json::from_str(&generated).unwrap();
    assert!(
        a == b,
        "openapi/openapi.json is stale: run `cargo run -- openapi > openapi/openapi.json`"
    );
    // The server serves the same document.
    let s = Server::start();
    let served: serde_json::Value = s
        .get("/openapi.json")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(served, b);
    assert_eq!(served["openapi"], "3.1.0");
}
