//! Optional bearer-token authentication over real HTTP: 401 with WWW-Authenticate on /v1,
//! open probes, jobs that belong to the token that made them (also after a restart on the
//! durable store, which keeps a digest of the token, never the token; and across replicas of
//! the shared PostgreSQL queue).

mod http_support;
mod pg_support;

use std::time::{Duration, Instant};

use serde_json::Value;
use sha2::Digest;

use http_support::{Server, example, heavy_scheme, problem};

const A: &str = "alice-token-0123456789";
const B: &str = "bob-token-9876543210xx";

fn tokens() -> String {
    format!("{A},{B}")
}

async fn job_as(s: &Server, token: &str, id: &str) -> reqwest::Response {
    s.get(&format!("/v1/jobs/{id}"))
        .bearer_auth(token)
        .send()
        .await
        .unwrap()
}

async fn submit_as(s: &Server, token: &str, body: &Value, key: Option<&str>) -> String {
    let mut r = s.post_json("/v1/jobs", body).bearer_auth(token);
    if let Some(k) = key {
        r = r.header("idempotency-key", k);
    }
    let r = r.send().await.unwrap();
    assert_eq!(r.status(), 202);
    let v: Value = r.json().await.unwrap();
    v["id"].as_str().unwrap().to_string()
}

async fn wait_done_as(s: &Server, token: &str, id: &str) -> Value {
    let t0 = Instant::now();
    loop {
        let v: Value = job_as(s, token, id).await.json().await.unwrap();
        if v["status"] == "done" || t0.elapsed() > Duration::from_secs(30) {
            return v;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

#[tokio::test]
async fn v1_routes_need_a_known_bearer_token_and_probes_stay_open() {
    let s = Server::start_with(&[("ROADLUX_API_TOKENS", &tokens())]);
    let none = s.get("/v1/classes").send().await.unwrap();
    let challenge = none.headers()["www-authenticate"]
        .to_str()
        .unwrap()
        .to_string();
    assert!(challenge.starts_with("Bearer"), "{challenge}");
    problem(none, 401).await;
    let wrong = s
        .get("/v1/classes")
        .bearer_auth("mallory-token-000000000")
        .send()
        .await
        .unwrap();
    let challenge = wrong.headers()["www-authenticate"]
        .to_str()
        .unwrap()
        .to_string();
    assert!(challenge.contains("invalid_token"), "{challenge}");
    problem(wrong, 401).await;
    // a prefix of a real token is not a token
    let prefix = s
        .get("/v1/classes")
        .bearer_auth(&A[..10])
        .send()
        .await
        .unwrap();
    assert_eq!(prefix.status(), 401);
    let post = s.post_json("/v1/evaluate", &example("two-lane-m-class"));
    assert_eq!(post.send().await.unwrap().status(), 401);
    for t in [A, B] {
        let ok = s.get("/v1/classes").bearer_auth(t).send().await.unwrap();
        assert_eq!(ok.status(), 200);
    }
    for p in ["/healthz", "/readyz", "/metrics"] {
        assert_eq!(s.get(p).send().await.unwrap().status(), 200, "{p}");
    }
}

#[tokio::test]
async fn metrics_can_be_protected_too() {
    let s = Server::start_with(&[("ROADLUX_API_TOKENS", A), ("ROADLUX_AUTH_METRICS", "true")]);
    problem(s.get("/metrics").send().await.unwrap(), 401).await;
    let ok = s.get("/metrics").bearer_auth(A).send().await.unwrap();
    assert_eq!(ok.status(), 200);
    assert_eq!(s.get("/healthz").send().await.unwrap().status(), 200);
}

#[tokio::test]
async fn another_token_gets_404_on_get_and_delete_and_cannot_cancel() {
    let s = Server::start_with(&[
        ("ROADLUX_API_TOKENS", &tokens()),
        ("ROADLUX_MAX_POINTS", "100000000"),
    ]);
    let id = submit_as(&s, A, &heavy_scheme(20_000, 40), None).await;
    problem(job_as(&s, B, &id).await, 404).await;
    only_the_owner_cancels(&s, &id).await;
}

/// B's DELETE of A's job `id` is 404 and leaves it running; A's cancels it.
async fn only_the_owner_cancels(s: &Server, id: &str) {
    let del = s
        .delete(&format!("/v1/jobs/{id}"))
        .bearer_auth(B)
        .send()
        .await
        .unwrap();
    problem(del, 404).await;
    let mine: Value = job_as(s, A, id).await.json().await.unwrap();
    assert_ne!(mine["status"], "cancelled", "{mine}");
    let del = s
        .delete(&format!("/v1/jobs/{id}"))
        .bearer_auth(A)
        .send()
        .await
        .unwrap();
    assert_eq!(del.status(), 200);
    let v: Value = del.json().await.unwrap();
    assert_eq!(v["status"], "cancelled", "{v}");
}

#[tokio::test]
async fn an_idempotency_key_belongs_to_its_token() {
    let s = Server::start_with(&[("ROADLUX_API_TOKENS", &tokens())]);
    let body = example("two-lane-m-class");
    let a1 = submit_as(&s, A, &body, Some("same-key")).await;
    let a2 = submit_as(&s, A, &body, Some("same-key")).await;
    let b1 = submit_as(&s, B, &body, Some("same-key")).await;
    assert_eq!(a1, a2);
    assert_ne!(a1, b1);
    problem(job_as(&s, A, &b1).await, 404).await;
}

#[tokio::test]
async fn ownership_survives_a_restart_and_the_store_keeps_no_token() {
    let dir = std::env::temp_dir().join(format!(
        "roadlux-auth-{}-{}",
        std::process::id(),
        uuid::Uuid::now_v7()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let d = dir.to_str().unwrap();
    let env = [("ROADLUX_DATA_DIR", d), ("ROADLUX_API_TOKENS", &tokens())];
    let mut s = Server::start_with(&env);
    let id = submit_as(&s, A, &example("two-lane-m-class"), None).await;
    let done = wait_done_as(&s, A, &id).await;
    assert_eq!(done["status"], "done");
    assert!(s.terminate(Duration::from_secs(20)).is_some());
    let mut bytes = Vec::new();
    for f in std::fs::read_dir(&dir).unwrap() {
        let p = f.unwrap().path();
        if p.is_file() {
            bytes.extend(std::fs::read(p).unwrap());
        }
    }
    let has = |needle: &[u8]| bytes.windows(needle.len()).any(|w| w == needle);
    assert!(has(id.as_bytes()), "the job is in the store");
    assert!(!has(A.as_bytes()), "the token itself is in the store");
    let digest: String = sha2::Sha256::digest(A.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert!(
        has(digest.as_bytes()),
        "the owner's digest is not in the store"
    );
    let s = Server::start_with(&env);
    let again = job_as(&s, A, &id).await;
    assert_eq!(again.status(), 200);
    let v: Value = again.json().await.unwrap();
    assert_eq!(v["status"], "done");
    problem(job_as(&s, B, &id).await, 404).await;
    drop(s);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_non_loopback_address_without_tokens_logs_a_warning() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let mut child = Command::new(http_support::bin())
        .args(["serve", "--addr", "0.0.0.0:0"])
        .env("ROADLUX_STORE", "memory")
        .env_remove("ROADLUX_API_TOKENS")
        .env_remove("ROADLUX_API_TOKENS_FILE")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = BufReader::new(child.stderr.take().unwrap());
    let mut warned = false;
    for line in err.lines().map_while(Result::ok) {
        if line.contains("without API tokens") {
            warned = true;
            break;
        }
        if line.contains("listening") {
            break;
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(warned, "no warning about the open port");
}

#[tokio::test]
async fn an_expired_job_is_410_for_its_owner_and_404_for_others() {
    let s = Server::start_with(&[
        ("ROADLUX_API_TOKENS", &tokens()),
        ("ROADLUX_JOB_TTL_S", "0.5"),
    ]);
    let id = submit_as(&s, A, &example("two-lane-m-class"), None).await;
    assert_eq!(wait_done_as(&s, A, &id).await["status"], "done");
    tokio::time::sleep(Duration::from_millis(800)).await;
    problem(job_as(&s, A, &id).await, 410).await;
    problem(job_as(&s, B, &id).await, 404).await;
}

#[tokio::test]
async fn with_the_shared_queue_a_job_is_its_tokens_on_every_replica() {
    // (the synchronous client of the set-up must not run on the test's runtime thread)
    let Some(pg) = tokio::task::spawn_blocking(|| pg_support::database("auth"))
        .await
        .unwrap()
    else {
        return;
    };
    let env = [
        ("ROADLUX_DATABASE_URL", pg.url.as_str()),
        ("ROADLUX_API_TOKENS", &tokens()),
        ("ROADLUX_MAX_POINTS", "100000000"),
    ];
    let a = Server::start_with(&env);
    let b = Server::start_with(&env);
    let id = submit_as(&a, A, &heavy_scheme(20_000, 40), None).await;
    // the other token: not found on either replica, and its DELETE cancels nothing
    problem(job_as(&b, B, &id).await, 404).await;
    problem(job_as(&a, B, &id).await, 404).await;
    // cancelled through the other replica, by its owner only
    only_the_owner_cancels(&b, &id).await;
}
