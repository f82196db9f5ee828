//! Replicas and workers over one PostgreSQL database (see `pg_support`; skipped with the
//! reason printed when there is none, a failure with `ROADLUX_REQUIRE_POSTGRES=1`): real
//! processes and sockets. Two `serve --no-workers` replicas and two `worker` processes: an
//! upload on A is evaluated by id on B; an optimisation of 2 448 combinations submitted on A
//! is polled on B; one worker is killed (SIGKILL) while it holds a unit, its unit is claimed
//! again after the (short) lease and the job ends `done` with the result of the
//! single-process `roadlux optimise` run of the same request; a second job cancelled through
//! B is stopped by every worker within a second; a job whose database goes away while its
//! units run ends `done` once it is back; a restarted A reads the finished job.

mod http_support;
mod pg_support;

use std::io::{BufRead, BufReader, Read};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use http_support::{Server, bin, example, wait_job};

/// A `roadlux worker` process; killed when dropped.
struct Worker {
    child: Child,
    stderr: Arc<Mutex<Vec<u8>>>,
}

impl Worker {
    fn start(env: &[(&str, &str)]) -> Worker {
        let mut cmd = Command::new(bin());
        cmd.arg("worker")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        for (k, _) in std::env::vars() {
            if k.starts_with("ROADLUX_") {
                cmd.env_remove(k);
            }
        }
        for (k, v) in env {
            cmd.env(k, v);
        }
        let mut child = cmd.spawn().expect("spawn roadlux worker");
        let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
        let first = lines.next().expect("the worker printed nothing").unwrap();
        assert_eq!(first, "worker ready");
        std::thread::spawn(move || for _ in lines.map_while(Result::ok) {});
        let stderr = Arc::new(Mutex::new(Vec::new()));
        let (sink, mut pipe) = (stderr.clone(), child.stderr.take().unwrap());
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = pipe.read(&mut buf) {
                if n == 0 {
                    break;
                }
                sink.lock().unwrap().extend_from_slice(&buf[..n]);
            }
        });
        Worker { child, stderr }
    }

    fn log(&self) -> String {
        String::from_utf8_lossy(&self.stderr.lock().unwrap()).into_owned()
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// 17 heights × 16 tilts × 9 flux factors = 2 448 combinations, each a max-spacing sweep.
fn optimisation(top_k: u64) -> Value {
    let mut r = example("optimise-two-lane");
    r["vary"] = json!({
        "height": {"min": 8.0, "max": 12.0, "step": 0.25},
        "tilt": {"min": 0.0, "max": 15.0, "step": 1.0},
        "flux_factor": {"min": 1.5, "max": 2.5, "step": 0.125}
    });
    // A release build scores layouts far faster than a debug one: there its units ended
    // before both workers held one, or before a worker was killed. A finer spacing sweep
    // keeps them running; the combinations (`total`, `done`) are the same.
    let step = if cfg!(debug_assertions) { 5.0 } else { 0.25 };
    r["spacing"] = json!({"max": {"min": 20.0, "max": 50.0, "step": step}});
    r["top_k"] = json!(top_k);
    r
}

/// [`optimisation`] with units that run far longer than a worker takes to see a cancel (its
/// lease renewal, every 250 ms): the spacing swept in 0.05 m steps, 601 spacings against
/// [`optimisation`]'s 7 (debug) or 121 (release). Units of the plain one end within ≈ 0.25 s
/// in a debug build, and those of 0.5 m steps ended before the cancel in a release build, so
/// one could end normally between both workers taking a unit and the cancel arriving, and
/// never log that it stopped. The cancel stops them, so no build waits for their full length.
fn long_optimisation() -> Value {
    let mut r = optimisation(6);
    r["spacing"]["max"]["step"] = json!(0.05);
    r
}

async fn held_units(s: &Server) -> f64 {
    s.metric("roadlux_units{status=\"running\"}")
        .await
        .unwrap_or(-1.0)
}

async fn submit(s: &Server, req: &Value) -> String {
    let r = s.post_json("/v1/jobs/optimise", req).send().await.unwrap();
    assert_eq!(r.status(), 202);
    r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string()
}

/// Waits until both workers hold a unit of the running job `id` (seen from `s`).
async fn both_busy(s: &Server, id: &str) {
    let t0 = Instant::now();
    loop {
        let v = wait_job(s, id, Duration::ZERO, |_| true).await;
        if v["status"] == "running" && held_units(s).await == 2.0 {
            return;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "the workers did not both take a unit: {v}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

#[tokio::test]
async fn replicas_and_workers_share_jobs_and_survive_a_killed_worker() {
    let Some(pg) = tokio::task::spawn_blocking(|| pg_support::database("workers"))
        .await
        .unwrap()
    else {
        return;
    };
    let t_start = Instant::now();
    let common = [
        ("ROADLUX_DATABASE_URL", pg.url.as_str()),
        ("ROADLUX_LEASE_MS", "1500"),
        ("ROADLUX_UNIT_COMBINATIONS", "300"),
    ];
    let api: Vec<(&str, &str)> = common
        .iter()
        .copied()
        .chain([("ROADLUX_NO_WORKERS", "true")])
        .collect();
    let a = Server::start_with(&api);
    let b = Server::start_with(&api);
    let w1 = Worker::start(&common);
    let w2 = Worker::start(&common);

    // upload on A, evaluate by id on B (B never saw the upload)
    let ldt = example("two-lane-m-class")["rows"][0]["photometry"]["ldt"]
        .as_str()
        .unwrap()
        .to_string();
    let r = a.post("/v1/photometry").body(ldt).send().await.unwrap();
    assert_eq!(r.status(), 201);
    let pid = r.json::<Value>().await.unwrap()["id"].clone();
    let mut scheme = example("two-lane-m-class");
    for row in scheme["rows"].as_array_mut().unwrap() {
        row["photometry"] = json!({ "id": pid });
    }
    let r = b.post_json("/v1/evaluate", &scheme).send().await.unwrap();
    assert_eq!(r.status(), 200);

    // an optimisation submitted on A, polled on B; a worker killed while it holds a unit
    let req = optimisation(5);
    let id = submit(&a, &req).await;
    both_busy(&b, &id).await;
    let before = b.metric("roadlux_unit_lease_expiries_total").await.unwrap();
    drop(w1); // SIGKILL
    let done = wait_job(&b, &id, Duration::from_secs(60), |s| {
        s == "done" || s == "failed"
    })
    .await;
    assert_eq!(done["status"], "done", "{done}");
    assert_eq!(done["progress"], 1.0);
    let expiries = b.metric("roadlux_unit_lease_expiries_total").await.unwrap();
    assert!(
        expiries > before,
        "the killed worker's unit was not claimed again ({before} → {expiries})"
    );
    // B accepted nothing itself: its job counts are the store's
    assert_eq!(b.metric("roadlux_jobs{status=\"done\"}").await, Some(1.0));
    // the single-process CLI run of the same request
    let file = std::env::temp_dir().join(format!("roadlux-workers-{}.json", std::process::id()));
    std::fs::write(&file, req.to_string()).unwrap();
    let out = Command::new(bin())
        .arg("optimise")
        .arg(&file)
        .env_remove("ROADLUX_DATABASE_URL")
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&file);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let single: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(single["total"], 2448);
    assert!(!single["top"].as_array().unwrap().is_empty());
    assert_eq!(
        done["result"], single,
        "distributed ≠ single-process result"
    );

    // a second job cancelled through B: every worker holding one of its units stops it
    let w3 = Worker::start(&common);
    let id2 = submit(&a, &long_optimisation()).await;
    both_busy(&b, &id2).await;
    let r = b.delete(&format!("/v1/jobs/{id2}")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let t0 = Instant::now();
    while held_units(&b).await != 0.0 {
        assert!(
            t0.elapsed() < Duration::from_secs(1),
            "a worker still holds a unit of the cancelled job"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    for w in [&w2, &w3] {
        let log = w.log();
        assert!(
            log.lines()
                .any(|l| l.contains("stopped the unit") && l.contains(&id2)),
            "a worker did not stop the cancelled job: {log}"
        );
    }
    let v = wait_job(&a, &id2, Duration::ZERO, |_| true).await;
    assert_eq!(v["status"], "cancelled");

    // the database goes away while the workers hold units of a third job, and comes back:
    // the workers retry with back-off and the job is not lost
    let mut smaller = optimisation(4);
    smaller["vary"]["height"]["step"] = json!(1.0);
    let id3 = submit(&a, &smaller).await;
    both_busy(&b, &id3).await;
    if pg.stop() {
        std::thread::sleep(Duration::from_secs(2)); // longer than the lease
        assert!(pg.start(), "the cluster did not start again");
    } else {
        eprintln!("SKIPPED the outage part: the database is not a throwaway cluster");
    }
    let v = wait_job(&b, &id3, Duration::from_secs(60), |s| {
        s == "done" || s == "failed"
    })
    .await;
    assert_eq!(v["status"], "done", "{v}");
    assert_eq!(v["result"]["done"], 720, "{v}");

    // a restarted A reads the finished job from the store
    drop(a);
    let a = Server::start_with(&api);
    let again = wait_job(&a, &id, Duration::ZERO, |_| true).await;
    assert_eq!(again["status"], "done");
    assert_eq!(again["result"], done["result"]);
    eprintln!("multi-process test took {:?}", t_start.elapsed());
}

#[tokio::test]
async fn a_job_recorded_without_units_runs_after_the_upgrade() {
    let Some(pg) = tokio::task::spawn_blocking(|| pg_support::database("unsplit"))
        .await
        .unwrap()
    else {
        return;
    };
    // a job as a roadlux from before the shared queue recorded it: no work units
    let url = pg.url.clone();
    let id = uuid::Uuid::now_v7();
    tokio::task::spawn_blocking(move || {
        use roadlux::persist::{Durable, JobKind, NewJob};
        let s = roadlux::persist::postgres::Postgres::open(
            roadlux::persist::postgres::parse_url(&url).unwrap(),
        )
        .unwrap();
        s.insert_job(&NewJob {
            id,
            kind: JobKind::Evaluate,
            request: example("two-lane-m-class").to_string().into_bytes(),
            idempotency: None,
            created_at: std::time::SystemTime::now(),
            refs: vec![],
            owner: None,
        })
        .unwrap();
    })
    .await
    .unwrap();
    let s = Server::start_with(&[("ROADLUX_DATABASE_URL", pg.url.as_str())]);
    let v = wait_job(&s, &id.to_string(), Duration::from_secs(60), |s| {
        s == "done" || s == "failed"
    })
    .await;
    assert_eq!(v["status"], "done", "{v}");
    let direct: Value = s
        .post_json("/v1/evaluate", &example("two-lane-m-class"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(v["result"]["areas"], direct["areas"]);
}

/// A batch (one unit per item) and an evaluation through the shared queue give the same
/// result as the in-process jobs of a server without PostgreSQL.
#[tokio::test]
async fn queued_batch_and_evaluation_equal_the_in_process_ones() {
    let Some(pg) = tokio::task::spawn_blocking(|| pg_support::database("batch"))
        .await
        .unwrap()
    else {
        return;
    };
    let shared = Server::start_with(&[("ROADLUX_DATABASE_URL", pg.url.as_str())]);
    let local = Server::start();
    let good = example("two-lane-m-class");
    let mut bad_width = good.clone();
    bad_width["profile"][1]["width"] = json!(-3.5);
    let mut small = example("optimise-two-lane");
    small["vary"] = json!({"height": [8.0, 10.0]});
    small["spacing"] = json!({"values": [24.0, 30.0]});
    let batch = json!({"items": [
        {"kind": "evaluate", "scheme": good, "name": "a"},
        {"kind": "evaluate", "scheme": bad_width},
        {"kind": "optimise", "optimise": small, "name": "c"}
    ]});
    for (path, body) in [("/v1/jobs/batch", &batch), ("/v1/jobs", &good)] {
        let mut results = Vec::new();
        for s in [&shared, &local] {
            let r = s.post_json(path, body).send().await.unwrap();
            assert_eq!(r.status(), 202, "{path}");
            let id = r.json::<Value>().await.unwrap()["id"]
                .as_str()
                .unwrap()
                .to_string();
            let v = wait_job(s, &id, Duration::from_secs(60), |s| {
                s == "done" || s == "failed"
            })
            .await;
            assert_eq!(v["status"], "done", "{path}: {v}");
            results.push(v["result"].clone());
        }
        assert_eq!(results[0], results[1], "{path}: queued ≠ in-process");
    }
}
