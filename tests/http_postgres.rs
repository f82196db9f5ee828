//! The service over PostgreSQL (`ROADLUX_DATABASE_URL`), real processes and a real server
//! (see `pg_support`; skipped with the reason printed when there is none): an upload through
//! replica A is evaluated by id through replica B, a job survives `kill -9` of its replica,
//! an Idempotency-Key finds it after the restart, and when the database goes away `/readyz`
//! and submissions answer 503 until it is back.

mod http_support;
mod pg_support;

use std::time::{Duration, Instant};

use serde_json::{Value, json};

use http_support::{Server, example, problem, wait_job};

fn scheme_by_id(photometry: &str) -> Value {
    let mut s = example("two-lane-m-class");
    for row in s["rows"].as_array_mut().unwrap() {
        row["photometry"] = json!({ "id": photometry });
    }
    s
}

async fn ready(s: &Server) -> (u16, Value) {
    let r = s.get("/readyz").send().await.unwrap();
    (r.status().as_u16(), r.json().await.unwrap())
}

#[tokio::test]
async fn replicas_share_uploads_and_jobs_survive_and_an_outage_is_503() {
    // (the synchronous client of the set-up must not run on the test's runtime thread)
    let Some(pg) = tokio::task::spawn_blocking(|| pg_support::database("http"))
        .await
        .unwrap()
    else {
        return;
    };
    let env = [("ROADLUX_DATABASE_URL", pg.url.as_str())];
    let a = Server::start_with(&env);
    let b = Server::start_with(&env);
    let ldt = example("two-lane-m-class")["rows"][0]["photometry"]["ldt"]
        .as_str()
        .unwrap()
        .to_string();
    let r = a.post("/v1/photometry").body(ldt).send().await.unwrap();
    assert_eq!(r.status(), 201);
    let pid = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    // B never saw the upload: it reads it from the database.
    let r = b
        .get(&format!("/v1/photometry/{pid}"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let scheme = scheme_by_id(&pid);
    let on_b = b.post_json("/v1/evaluate", &scheme).send().await.unwrap();
    assert_eq!(on_b.status(), 200);
    let on_b: Value = on_b.json().await.unwrap();

    let r = a
        .post_json("/v1/jobs", &scheme)
        .header("idempotency-key", "pg-1")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let done = wait_job(&a, &id, Duration::from_secs(60), |s| s == "done").await;
    assert_eq!(done["status"], "done", "{done}");
    assert_eq!(done["result"]["areas"], on_b["areas"]);
    drop(a); // SIGKILL

    let a = Server::start_with(&env);
    let again: Value = a
        .get(&format!("/v1/jobs/{id}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(again["status"], "done");
    assert_eq!(again["result"], done["result"]);
    let r = a
        .post_json("/v1/jobs", &scheme)
        .header("idempotency-key", "pg-1")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    assert_eq!(r.json::<Value>().await.unwrap()["id"], id.as_str());
    assert_eq!(ready(&a).await.0, 200);

    // The database goes away.
    if !pg.stop() {
        eprintln!("SKIPPED the outage part: the database is not a throwaway cluster");
        return;
    }
    let (code, body) = ready(&a).await;
    assert_eq!(code, 503, "{body}");
    assert_eq!(
        body["type"], "urn:roadlux:problem:store-unavailable",
        "{body}"
    );
    let r = a.post_json("/v1/jobs", &scheme).send().await.unwrap();
    let p = problem(r, 503).await;
    assert_eq!(p["type"], "urn:roadlux:problem:store-unavailable");
    // It comes back: so does the service, without a restart.
    assert!(pg.start(), "the cluster did not start again");
    let t0 = Instant::now();
    while ready(&a).await.0 != 200 {
        assert!(t0.elapsed() < Duration::from_secs(20), "not ready again");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let r = a.post_json("/v1/jobs", &scheme).send().await.unwrap();
    assert_eq!(r.status(), 202);
    let id2 = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let d2 = wait_job(&a, &id2, Duration::from_secs(60), |s| s == "done").await;
    assert_eq!(d2["result"], done["result"]);
    drop(a);
    drop(b);
    // The job accepted after the outage is recorded: a fresh replica reads it.
    let c = Server::start_with(&env);
    let v: Value = c
        .get(&format!("/v1/jobs/{id2}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(v["status"], "done", "{v}");
}

#[test]
fn a_malformed_database_url_stops_the_start_with_a_clear_message() {
    let out = std::process::Command::new(http_support::bin())
        .args(["serve", "--addr", "127.0.0.1:0"])
        .env("ROADLUX_DATABASE_URL", "postgres://db:notaport/roadlux")
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("ROADLUX_DATABASE_URL is not a valid PostgreSQL URL"),
        "{err}"
    );
}
