//! The durable default store over real processes: uploads, finished results and queued jobs
//! survive `kill -9` and a restart on the same data directory; a graceful stop leaves the
//! unfinished jobs to the next start; a newer schema is refused; `Idempotency-Key` gives a
//! retry the same job; the job store counts its results in bytes.

mod http_support;

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use serde_json::{Value, json};

use http_support::{Server, bin, example, heavy_scheme, problem, repo_file, wait_job};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "roadlux-durable-{tag}-{}-{}",
        std::process::id(),
        uuid::Uuid::now_v7()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn on_disk<'a>(dir: &'a str, more: &[(&'a str, &'a str)]) -> Vec<(&'a str, &'a str)> {
    let mut env = vec![("ROADLUX_DATA_DIR", dir)];
    env.extend_from_slice(more);
    env
}

/// The example's lantern text, for uploading.
fn example_ldt() -> String {
    example("two-lane-m-class")["rows"][0]["photometry"]["ldt"]
        .as_str()
        .unwrap()
        .to_string()
}

/// The two-lane example with its photometry and road surface given by upload ids.
fn scheme_by_ids(photometry: &str, surface: &str) -> Value {
    let mut s = example("two-lane-m-class");
    for row in s["rows"].as_array_mut().unwrap() {
        row["photometry"] = json!({ "id": photometry });
    }
    for strip in s["profile"].as_array_mut().unwrap() {
        if strip["kind"] == "carriageway" {
            strip["surface"] = json!(surface);
        }
    }
    s
}

async fn upload(s: &Server, path: &str, body: String) -> String {
    let r = s.post(path).body(body).send().await.unwrap();
    assert_eq!(r.status(), 201, "{}", r.text().await.unwrap());
    let v: Value = r.json().await.unwrap();
    v["id"]
        .as_str()
        .or_else(|| v["summary"]["id"].as_str())
        .unwrap()
        .to_string()
}

async fn submit(s: &Server, body: &Value, key: Option<&str>) -> (u16, Value) {
    let mut r = s.post_json("/v1/jobs", body);
    if let Some(k) = key {
        r = r.header("idempotency-key", k);
    }
    let r = r.send().await.unwrap();
    (r.status().as_u16(), r.json().await.unwrap())
}

async fn job(s: &Server, id: &str) -> (u16, Value) {
    let r = s.get(&format!("/v1/jobs/{id}")).send().await.unwrap();
    (r.status().as_u16(), r.json().await.unwrap())
}

#[tokio::test]
async fn kill_9_keeps_uploads_finished_results_and_queued_jobs() {
    let dir = temp_dir("kill9");
    let d = dir.to_str().unwrap();
    let slow = [
        ("ROADLUX_JOB_CONCURRENCY", "1"),
        ("ROADLUX_MAX_POINTS", "100000000"),
    ];
    let s = Server::start_with(&on_disk(d, &slow));
    let pid = upload(&s, "/v1/photometry", example_ldt()).await;
    let r3 = std::fs::read_to_string(repo_file("tables/R3.csv")).unwrap();
    let sid = upload(&s, "/v1/surfaces", r3).await;
    let scheme = scheme_by_ids(&pid, &sid);

    let (code, a) = submit(&s, &scheme, None).await;
    assert_eq!(code, 202, "{a}");
    let a_id = a["id"].as_str().unwrap().to_string();
    let a_done = wait_job(&s, &a_id, Duration::from_secs(60), |st| st == "done").await;
    assert_eq!(a_done["status"], "done", "{a_done}");

    // One slow job holds the only run slot, so the next one stays queued.
    let (code, b) = submit(&s, &heavy_scheme(20_000, 40), None).await;
    assert_eq!(code, 202, "{b}");
    let b_id = b["id"].as_str().unwrap().to_string();
    wait_job(&s, &b_id, Duration::from_secs(10), |st| st == "running").await;
    let (code, c) = submit(&s, &scheme, Some("street-17-retry")).await;
    assert_eq!(code, 202, "{c}");
    let c_id = c["id"].as_str().unwrap().to_string();
    assert_eq!(job(&s, &c_id).await.1["status"], "queued");
    drop(s); // SIGKILL

    // The same limits, or the slow job would no longer be valid when it is resumed.
    let s = Server::start_with(&on_disk(d, &slow));
    assert_eq!(
        s.get(&format!("/v1/photometry/{pid}"))
            .send()
            .await
            .unwrap()
            .status(),
        200
    );
    assert_eq!(
        s.get(&format!("/v1/surfaces/{sid}"))
            .send()
            .await
            .unwrap()
            .status(),
        200
    );
    let (code, a_again) = job(&s, &a_id).await;
    assert_eq!(code, 200);
    assert_eq!(a_again["status"], "done");
    assert_eq!(a_again["result"], a_done["result"]);
    assert_eq!(a_again["created_at"], a_done["created_at"]);

    // The retry of the queued job's submission finds it, also after the restart.
    let (code, c_retry) = submit(&s, &scheme, Some("street-17-retry")).await;
    assert_eq!(code, 202);
    assert_eq!(c_retry["id"], c_id.as_str());

    // The interrupted slow job is back in the queue; cancel it so the queued one runs now.
    let (code, b_again) = job(&s, &b_id).await;
    assert_eq!(code, 200);
    assert!(
        ["queued", "running"].contains(&b_again["status"].as_str().unwrap()),
        "{b_again}"
    );
    s.delete(&format!("/v1/jobs/{b_id}")).send().await.unwrap();
    let c_done = wait_job(&s, &c_id, Duration::from_secs(60), |st| st == "done").await;
    assert_eq!(c_done["status"], "done", "{c_done}");
    // The same scheme as job A, evaluated after the restart: the same result.
    assert_eq!(c_done["result"], a_done["result"]);
    drop(s);

    // The cancellation was recorded too.
    let s = Server::start_with(&on_disk(d, &[]));
    assert_eq!(job(&s, &b_id).await.1["status"], "cancelled");
    assert_eq!(job(&s, &c_id).await.1["status"], "done");
    drop(s);
    let _ = std::fs::remove_dir_all(dir);
}

#[tokio::test]
async fn sigterm_leaves_unfinished_jobs_to_the_next_start() {
    let dir = temp_dir("sigterm");
    let d = dir.to_str().unwrap();
    let slow = [
        ("ROADLUX_JOB_CONCURRENCY", "1"),
        ("ROADLUX_MAX_POINTS", "100000000"),
    ];
    let mut s = Server::start_with(&on_disk(d, &slow));
    let (_, b) = submit(&s, &heavy_scheme(20_000, 40), None).await;
    let b_id = b["id"].as_str().unwrap().to_string();
    let (_, c) = submit(&s, &example("two-lane-m-class"), None).await;
    let c_id = c["id"].as_str().unwrap().to_string();
    let status = s
        .terminate(Duration::from_secs(10))
        .expect("exits on SIGTERM");
    assert!(status.success(), "{status:?}");
    assert!(s.stderr().contains("stopped_jobs=2"), "{}", s.stderr());

    let s = Server::start_with(&on_disk(d, &slow));
    s.delete(&format!("/v1/jobs/{b_id}")).send().await.unwrap();
    let c_done = wait_job(&s, &c_id, Duration::from_secs(60), |st| st == "done").await;
    assert_eq!(c_done["status"], "done", "{c_done}");
    drop(s);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_store_with_a_newer_schema_is_refused_at_start_up() {
    let dir = temp_dir("newer");
    {
        let c = rusqlite::Connection::open(dir.join("roadlux.sqlite3")).unwrap();
        c.pragma_update(None, "user_version", 999).unwrap();
    }
    let out = Command::new(bin())
        .args(["serve", "--addr", "127.0.0.1:0"])
        .env("ROADLUX_DATA_DIR", &dir)
        .env_remove("ROADLUX_STORE")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("schema version 999"), "{err}");
    assert!(err.contains("newer than this roadlux knows"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[tokio::test]
async fn idempotency_key_gives_a_retry_the_same_job() {
    let s = Server::start();
    let scheme = example("two-lane-m-class");
    let (c1, j1) = submit(&s, &scheme, Some("abc-1")).await;
    let (c2, j2) = submit(&s, &scheme, Some("abc-1")).await;
    assert_eq!((c1, c2), (202, 202));
    assert_eq!(j1["id"], j2["id"]);
    // another key, another job
    let (_, j3) = submit(&s, &scheme, Some("abc-2")).await;
    assert_ne!(j1["id"], j3["id"]);
    // no key, another job each time
    let (_, j4) = submit(&s, &scheme, None).await;
    let (_, j5) = submit(&s, &scheme, None).await;
    assert_ne!(j4["id"], j5["id"]);
    // the same key with another request
    let mut other = scheme.clone();
    other["name"] = json!("another street");
    let r = s
        .post_json("/v1/jobs", &other)
        .header("idempotency-key", "abc-1")
        .send()
        .await
        .unwrap();
    let p = problem(r, 422).await;
    assert_eq!(p["type"], "urn:roadlux:problem:idempotency-key-reused");
    // the same key on another kind of job is another request too
    let r = s
        .post_json("/v1/jobs/optimise", &example("optimise-two-lane"))
        .header("idempotency-key", "abc-1")
        .send()
        .await
        .unwrap();
    problem(r, 422).await;
    // malformed keys
    for bad in ["", &"k".repeat(256), "with space"] {
        let r = s
            .post_json("/v1/jobs", &scheme)
            .header("idempotency-key", bad)
            .send()
            .await
            .unwrap();
        let p = problem(r, 422).await;
        assert_eq!(p["type"], "urn:roadlux:problem:bad-idempotency-key");
    }
}

#[tokio::test]
async fn job_store_counts_results_in_bytes_and_drops_the_oldest_over_budget() {
    let s = Server::start_with(&[("ROADLUX_JOB_STORE_BYTES", "1")]);
    let scheme = example("two-lane-m-class");
    let (_, a) = submit(&s, &scheme, None).await;
    let a_id = a["id"].as_str().unwrap().to_string();
    wait_job(&s, &a_id, Duration::from_secs(60), |st| st == "done").await;
    let (_, b) = submit(&s, &scheme, None).await;
    let b_id = b["id"].as_str().unwrap().to_string();
    let b_done = wait_job(&s, &b_id, Duration::from_secs(60), |st| st == "done").await;
    assert_eq!(b_done["status"], "done");
    // The newest result is kept even over the budget; the older one is gone.
    assert_eq!(job(&s, &a_id).await.0, 410);
    let held = s.metric("roadlux_job_store_bytes").await.unwrap();
    // The job answer carries the stored result text as is: `"result":<text>}`.
    let raw = s
        .get(&format!("/v1/jobs/{b_id}"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    let at = raw.find(r#""result":"#).unwrap() + r#""result":"#.len();
    let stored = &raw[at..raw.len() - 1];
    assert_eq!(
        serde_json::from_str::<Value>(stored).unwrap(),
        b_done["result"]
    );
    assert_eq!(held as usize, stored.len());
}
