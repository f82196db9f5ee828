//! The job lifecycle over real HTTP: submit, progress, result, cancel, queue full, expiry,
//! run-time limit, shutdown.

mod http_support;

use std::time::Duration;

use http_support::{Server, example, heavy_scheme, problem, wait_job, wait_pool_idle};

#[tokio::test]
async fn submit_poll_and_result_equals_sync() {
    let s = Server::start();
    let r = s
        .post_json("/v1/jobs", &example("two-lane-m-class"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let loc = r.headers()["location"].to_str().unwrap().to_string();
    let v: serde_json::Value = r.json().await.unwrap();
    let id = v["id"].as_str().unwrap().to_string();
    assert_eq!(loc, format!("/v1/jobs/{id}"));
    assert_eq!(v["status"], "queued");
    let done = wait_job(&s, &id, Duration::from_secs(20), |st| st == "done").await;
    assert_eq!(done["status"], "done", "{done}");
    assert_eq!(done["progress"], 1.0);
    assert!(done["created_at"].as_str().unwrap().ends_with('Z'));
    assert!(done["finished_at"].is_string());
    let sync: serde_json::Value = s
        .post_json("/v1/evaluate", &example("two-lane-m-class"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(done["result"], sync);
}

#[tokio::test]
async fn invalid_scheme_is_rejected_at_submission() {
    let s = Server::start();
    let mut sc = example("two-lane-m-class");
    sc["rows"][0]["spacing"] = serde_json::json!(-1.0);
    let p = problem(s.post_json("/v1/jobs", &sc).send().await.unwrap(), 422).await;
    assert_eq!(http_support::error_paths(&p), ["rows[0].spacing"]);
    let r = s
        .post("/v1/jobs")
        .header("content-type", "application/json")
        .body("{")
        .send()
        .await
        .unwrap();
    problem(r, 400).await;
}

#[tokio::test]
async fn unknown_and_malformed_ids_are_404() {
    let s = Server::start();
    problem(
        s.get("/v1/jobs/0193a0b0-0000-7000-8000-000000000000")
            .send()
            .await
            .unwrap(),
        404,
    )
    .await;
    problem(s.get("/v1/jobs/not-a-uuid").send().await.unwrap(), 404).await;
    problem(s.delete("/v1/jobs/not-a-uuid").send().await.unwrap(), 404).await;
}

#[tokio::test]
async fn delete_cancels_and_the_pool_stops() {
    let s = Server::start_with(&[("ROADLUX_MAX_POINTS", "100000000")]);
    let v: serde_json::Value = s
        .post_json("/v1/jobs", &heavy_scheme(20_000, 40))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let id = v["id"].as_str().unwrap().to_string();
    let running = wait_job(&s, &id, Duration::from_secs(10), |st| st == "running").await;
    assert_eq!(running["status"], "running");
    // Progress moves while it runs.
    tokio::time::sleep(Duration::from_millis(300)).await;
    let mid = wait_job(&s, &id, Duration::from_secs(0), |_| true).await;
    let p = mid["progress"].as_f64().unwrap();
    assert!(p > 0.0 && p < 1.0, "progress {p}");
    let r = s.delete(&format!("/v1/jobs/{id}")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let v: serde_json::Value = r.json().await.unwrap();
    assert_eq!(v["status"], "cancelled");
    assert!(v.get("result").is_none());
    let idle = wait_pool_idle(&s, Duration::from_secs(2)).await;
    assert!(idle.is_some(), "rayon work still running after DELETE");
    // It stays cancelled.
    let later = wait_job(&s, &id, Duration::from_secs(0), |_| true).await;
    assert_eq!(later["status"], "cancelled");
}

#[tokio::test]
async fn full_queue_answers_429_with_retry_after() {
    let s = Server::start_with(&[
        ("ROADLUX_JOB_QUEUE_LEN", "1"),
        ("ROADLUX_JOB_CONCURRENCY", "1"),
        ("ROADLUX_MAX_POINTS", "100000000"),
    ]);
    let v: serde_json::Value = s
        .post_json("/v1/jobs", &heavy_scheme(20_000, 40))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let id = v["id"].as_str().unwrap().to_string();
    let r = s
        .post_json("/v1/jobs", &example("two-lane-m-class"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["retry-after"], "2");
    let p = problem(r, 429).await;
    assert_eq!(p["type"], "urn:roadlux:problem:queue-full");
    assert_eq!(s.metric("roadlux_rejected_busy_total").await, Some(1.0));
    // Cancelling frees the slot.
    s.delete(&format!("/v1/jobs/{id}")).send().await.unwrap();
    let r = s
        .post_json("/v1/jobs", &example("two-lane-m-class"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
}

#[tokio::test]
async fn finished_jobs_expire_to_410() {
    let s = Server::start_with(&[("ROADLUX_JOB_TTL_S", "0.3")]);
    let v: serde_json::Value = s
        .post_json("/v1/jobs", &example("residential-p-class"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let id = v["id"].as_str().unwrap().to_string();
    let done = wait_job(&s, &id, Duration::from_secs(20), |st| st == "done").await;
    assert_eq!(done["status"], "done");
    tokio::time::sleep(Duration::from_millis(400)).await;
    let p = problem(s.get(&format!("/v1/jobs/{id}")).send().await.unwrap(), 410).await;
    assert_eq!(p["type"], "urn:roadlux:problem:gone");
    problem(
        s.delete(&format!("/v1/jobs/{id}")).send().await.unwrap(),
        410,
    )
    .await;
}

#[tokio::test]
async fn run_time_limit_fails_the_job() {
    let s = Server::start_with(&[
        ("ROADLUX_JOB_MAX_RUNTIME_S", "0.3"),
        ("ROADLUX_MAX_POINTS", "100000000"),
    ]);
    let v: serde_json::Value = s
        .post_json("/v1/jobs", &heavy_scheme(20_000, 40))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let id = v["id"].as_str().unwrap().to_string();
    let end = wait_job(&s, &id, Duration::from_secs(10), |st| {
        st == "failed" || st == "done"
    })
    .await;
    assert_eq!(end["status"], "failed", "{end}");
    assert_eq!(end["error"]["type"], "urn:roadlux:problem:job-timeout");
    assert!(wait_pool_idle(&s, Duration::from_secs(2)).await.is_some());
}

#[tokio::test]
async fn shutdown_ends_every_accepted_job() {
    let mut s = Server::start_with(&[
        ("ROADLUX_JOB_CONCURRENCY", "1"),
        ("ROADLUX_MAX_POINTS", "100000000"),
    ]);
    for _ in 0..2 {
        let r = s
            .post_json("/v1/jobs", &heavy_scheme(20_000, 40))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 202);
    }
    let status = s
        .terminate(Duration::from_secs(10))
        .expect("exits promptly on SIGTERM");
    assert!(status.success(), "{status:?}");
    // One running and one queued job were both marked ended (cancelled).
    let log = s.stderr();
    assert!(log.contains("cancelled_jobs=2"), "{log}");
    assert!(log.contains("still_running=0"), "{log}");
}
