//! One contract for every durable store backend: SQLite always, PostgreSQL when a server is
//! available (see `pg_support`). Jobs come back with their state after reopening, an
//! idempotency key is taken once, blobs are evicted least recently used first but never one
//! a queued job names, a newer schema is refused.

mod pg_support;

use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use roadlux::jobs::JobStatus;
use roadlux::persist::postgres::{Postgres, parse_url};
use roadlux::persist::sqlite::Sqlite;
use roadlux::persist::{BlobBounds, BlobKind, Durable, JobKind, NewJob};
use uuid::Uuid;

fn at(ms: u64) -> SystemTime {
    UNIX_EPOCH + Duration::from_millis(ms)
}

fn job(kind: JobKind, key: Option<&str>, refs: Vec<(BlobKind, String)>) -> NewJob {
    NewJob {
        id: Uuid::now_v7(),
        kind,
        request: br#"{"rows":[1.5]}"#.to_vec(),
        idempotency: key.map(|k| (k.to_string(), "hash".to_string())),
        created_at: at(1_700_000_000_123),
        refs,
        owner: key.map(|k| format!("owner-of-{k}")),
    }
}

/// Runs the contract; `reopen` gives a new handle on the same store.
fn contract(open: &dyn Fn() -> Arc<dyn Durable>) {
    let s = open();
    s.ping().unwrap();
    let a = job(
        JobKind::Optimise,
        Some("k-1"),
        vec![(BlobKind::Photometry, "p1".into())],
    );
    let b = job(JobKind::Batch, None, vec![]);
    s.insert_job(&a).unwrap();
    s.insert_job(&b).unwrap();
    assert!(
        s.insert_job(&job(JobKind::Evaluate, Some("k-1"), vec![]))
            .is_err(),
        "a key is taken once"
    );
    s.set_running(a.id).unwrap();
    s.finish_job(
        b.id,
        JobStatus::Cancelled,
        at(1_700_000_005_000),
        Some(b"{\"partial\":true}"),
        Some(b"{\"title\":\"x\"}"),
    )
    .unwrap();
    drop(s);

    let s = open();
    let all = s.load_jobs().unwrap();
    let ra = all.iter().find(|r| r.job.id == a.id).expect("job a");
    assert_eq!(ra.job, a);
    assert_eq!((ra.status, ra.finished_at), (JobStatus::Running, None));
    let rb = all.iter().find(|r| r.job.id == b.id).expect("job b");
    assert_eq!(rb.status, JobStatus::Cancelled);
    assert_eq!(rb.finished_at, Some(at(1_700_000_005_000)));
    assert_eq!(rb.result.as_deref(), Some(&b"{\"partial\":true}"[..]));
    assert_eq!(rb.error.as_deref(), Some(&b"{\"title\":\"x\"}"[..]));

    // blobs: least recently used first, never one a queued or running job names (a: p1)
    let two = BlobBounds {
        max_entries: 2,
        max_bytes: 1 << 20,
    };
    s.put_blob(BlobKind::Photometry, "p1", b"one", two).unwrap();
    s.put_blob(BlobKind::Photometry, "p2", b"two", two).unwrap();
    s.put_blob(BlobKind::Photometry, "p2", b"two", two).unwrap(); // idempotent
    s.put_blob(BlobKind::Photometry, "p3", b"three", two)
        .unwrap();
    assert_eq!(
        s.get_blob(BlobKind::Photometry, "p1").unwrap().as_deref(),
        Some(&b"one"[..])
    );
    assert_eq!(s.get_blob(BlobKind::Photometry, "p2").unwrap(), None);
    assert!(s.get_blob(BlobKind::Photometry, "p3").unwrap().is_some());
    s.put_blob(BlobKind::Surface, "p1", b"S", two).unwrap();
    assert_eq!(
        s.get_blob(BlobKind::Surface, "p1").unwrap().as_deref(),
        Some(&b"S"[..])
    );
    // once a's job is deleted, p1 may go
    s.delete_jobs(&[a.id, b.id]).unwrap();
    assert!(s.load_jobs().unwrap().is_empty());
    s.get_blob(BlobKind::Photometry, "p3").unwrap(); // p1 is now the least recently used
    s.put_blob(BlobKind::Photometry, "p4", b"four", two)
        .unwrap();
    assert_eq!(s.get_blob(BlobKind::Photometry, "p1").unwrap(), None);
}

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "roadlux-contract-{tag}-{}-{}",
        std::process::id(),
        Uuid::now_v7()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn sqlite_keeps_the_contract() {
    let d = temp_dir("sqlite");
    let path = d.join("roadlux.sqlite3");
    contract(&|| Arc::new(Sqlite::open(&path).unwrap()) as Arc<dyn Durable>);
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn postgres_keeps_the_contract_and_refuses_a_newer_schema() {
    let Some(pg) = pg_support::database("contract") else {
        return;
    };
    let url = pg.url.clone();
    contract(&|| Arc::new(Postgres::open(parse_url(&url).unwrap()).unwrap()) as Arc<dyn Durable>);
    let mut c = postgres::Client::connect(&url, postgres::NoTls).unwrap();
    c.batch_execute("UPDATE roadlux_schema SET version = 999")
        .unwrap();
    let Err(e) = Postgres::open(parse_url(&url).unwrap()) else {
        panic!("a newer schema was accepted")
    };
    assert!(e.0.contains("schema version 999"), "{e}");
    assert!(e.0.contains("newer than this roadlux knows"), "{e}");
}

#[test]
fn malformed_database_urls_are_refused_with_the_reason() {
    for (url, says) in [
        ("mysql://db/roadlux", "must start with postgres://"),
        (
            "postgres://db:notaport/roadlux",
            "not a valid PostgreSQL URL",
        ),
        ("postgres://db/roadlux?sslmode=require", "TLS"),
        (
            "postgres://db/roadlux?bogus=1",
            "not a valid PostgreSQL URL",
        ),
    ] {
        let Err(e) = parse_url(url) else {
            panic!("{url} was accepted")
        };
        assert!(e.contains(says), "{url}: {e}");
    }
    assert!(parse_url("postgres://roadlux:secret@db:5432/roadlux").is_ok());
}
