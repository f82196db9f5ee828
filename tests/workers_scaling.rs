//! Figures for docs/WORKERS.md, not a check (ignored; run by hand, a release binary through
//! `ROADLUX_TEST_BIN=target/release/roadlux`):
//!
//! ```text
//! cargo test --release --test workers_scaling -- --ignored --nocapture
//! ```
//!
//! - the same optimisation through one API replica (`--no-workers`) with 1 and with 2
//!   `roadlux worker` processes: wall time from submission to `done`, layouts/s, efficiency;
//! - the store's overhead per work unit: claim + result write of empty units, ms.

mod http_support;
mod pg_support;

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime};

use roadlux::persist::{JobKind, NewJob, SharedJobs, UnitRange};
use serde_json::{Value, json};

use http_support::{Server, bin, example, wait_job};

fn worker(env: &[(&str, &str)]) -> Child {
    let mut cmd = Command::new(bin());
    cmd.arg("worker")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut c = cmd.spawn().unwrap();
    let mut lines = BufReader::new(c.stdout.take().unwrap()).lines();
    assert_eq!(lines.next().unwrap().unwrap(), "worker ready");
    std::thread::spawn(move || for _ in lines.map_while(Result::ok) {});
    c
}

fn request() -> Value {
    let mut r = example("optimise-two-lane");
    r["vary"] = json!({
        "height": {"min": 8.0, "max": 12.0, "step": 0.25},
        "tilt": {"min": 0.0, "max": 15.0, "step": 0.5},
        "flux_factor": {"min": 1.5, "max": 2.5, "step": 0.125}
    });
    r["spacing"] = json!({"max": {"min": 20.0, "max": 50.0, "step": 2.0}});
    r
}

#[tokio::test]
#[ignore = "figures, run by hand"]
async fn scaling_with_worker_processes_and_overhead_per_unit() {
    let Some(pg) = tokio::task::spawn_blocking(|| pg_support::database("scaling"))
        .await
        .unwrap()
    else {
        return;
    };
    let unit = std::env::var("ROADLUX_UNIT_COMBINATIONS").unwrap_or_else(|_| "256".into());
    let common = [
        ("ROADLUX_DATABASE_URL", pg.url.as_str()),
        ("ROADLUX_UNIT_COMBINATIONS", unit.as_str()),
    ];
    let api: Vec<(&str, &str)> = common
        .iter()
        .copied()
        .chain([("ROADLUX_NO_WORKERS", "true")])
        .collect();
    let a = Server::start_with(&api);
    let req = request();
    let mut one = None;
    for n in [1usize, 2] {
        let mut ws: Vec<Child> = (0..n).map(|_| worker(&common)).collect();
        let mut r = req.clone();
        r["top_k"] = json!(5 + n); // another request each time (no idempotent reuse)
        let t0 = Instant::now();
        let res = a.post_json("/v1/jobs/optimise", &r).send().await.unwrap();
        let id = res.json::<Value>().await.unwrap()["id"]
            .as_str()
            .unwrap()
            .to_string();
        let v = wait_job(&a, &id, Duration::from_secs(1800), |s| s == "done").await;
        let wall = t0.elapsed().as_secs_f64();
        let layouts = v["result"]["layouts_evaluated"].as_f64().unwrap();
        let rate = layouts / wall;
        let eff = one.map_or(1.0, |r1: f64| rate / (n as f64 * r1));
        one.get_or_insert(rate);
        println!(
            "workers {n}: combinations {}, layouts {layouts}, wall {wall:.2} s, {rate:.0} layouts/s, efficiency {eff:.2}",
            v["result"]["total"]
        );
        for w in &mut ws {
            let _ = w.kill();
            let _ = w.wait();
        }
    }
    // overhead per unit: claim + result write of empty units
    let url = pg.url.clone();
    tokio::task::spawn_blocking(move || {
        let store = roadlux::persist::postgres::Postgres::open(
            roadlux::persist::postgres::parse_url(&url).unwrap(),
        )
        .unwrap();
        let n = 300;
        let units: Vec<UnitRange> = (0..n).map(|i| UnitRange { lo: i, hi: i + 1 }).collect();
        let job = NewJob {
            id: uuid::Uuid::now_v7(),
            kind: JobKind::Evaluate,
            request: b"{}".to_vec(),
            idempotency: None,
            created_at: SystemTime::now(),
            refs: vec![],
            owner: None,
        };
        store.insert_job_units(&job, &units).unwrap();
        let result = vec![b'x'; 2048];
        let t0 = Instant::now();
        for _ in 0..n {
            let c = store
                .claim("bench", Duration::from_secs(30))
                .unwrap()
                .expect("a unit");
            assert!(store.complete_unit(&c, "bench", &result).unwrap());
        }
        let ms = t0.elapsed().as_secs_f64() * 1000.0 / n as f64;
        println!("overhead per unit (claim + 2 KiB result write, loopback PostgreSQL): {ms:.2} ms");
    })
    .await
    .unwrap();
}
