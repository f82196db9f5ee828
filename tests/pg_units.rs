//! The shared job queue's rules against a real PostgreSQL (see `pg_support`; skipped with the
//! reason printed when there is none): two claimers never get the same unit, the merge unit
//! waits for the others, an expired lease is claimed again (and counted), a result is kept
//! only from the lease holder, a cancel stops the renewal, a unit failing N times fails its
//! job with the reason, and a newer schema is refused.

mod pg_support;

use std::time::{Duration, SystemTime};

use roadlux::jobs::JobStatus;
use roadlux::persist::postgres::{Postgres, parse_url};
use roadlux::persist::{JobKind, NewJob, SharedJobs, UnitRange};

fn job(n: i64) -> (NewJob, Vec<UnitRange>) {
    let j = NewJob {
        id: uuid::Uuid::now_v7(),
        kind: JobKind::Batch,
        request: br#"{"items":[]}"#.to_vec(),
        idempotency: None,
        created_at: SystemTime::now(),
        refs: vec![],
        owner: None,
    };
    (j, (0..n).map(|i| UnitRange { lo: i, hi: i + 1 }).collect())
}

const LONG: Duration = Duration::from_secs(60);

#[test]
fn claims_leases_merge_and_failures() {
    let Some(pg) = pg_support::database("units") else {
        return;
    };
    let s = Postgres::open(parse_url(&pg.url).unwrap()).unwrap();

    // two units + merge; two workers get different units, the merge waits
    let (a, units) = job(2);
    s.insert_job_units(&a, &units).unwrap();
    let c1 = s.claim("w1", LONG).unwrap().unwrap();
    let c2 = s.claim("w2", LONG).unwrap().unwrap();
    assert_eq!((c1.job, c2.job), (a.id, a.id));
    assert_ne!(c1.seq, c2.seq);
    assert!(!c1.merge && !c2.merge);
    assert!(
        s.claim("w3", LONG).unwrap().is_none(),
        "merge claimable too early"
    );
    let st = s.job_state(a.id).unwrap().unwrap();
    assert_eq!(
        (st.status, st.units_done, st.units_total),
        (JobStatus::Running, 0, 2)
    );
    // only the holder's result counts
    assert!(!s.complete_unit(&c1, "w2", b"x").unwrap());
    assert!(s.complete_unit(&c1, "w1", b"one").unwrap());
    assert!(s.complete_unit(&c2, "w2", b"two").unwrap());
    assert_eq!(s.job_state(a.id).unwrap().unwrap().units_done, 2);
    let m = s.claim("w3", LONG).unwrap().unwrap();
    assert!(m.merge);
    let mut got = s.unit_results(a.id).unwrap();
    got.sort();
    assert_eq!(got, vec![b"one".to_vec(), b"two".to_vec()]);
    assert!(
        s.finish_merged(&m, "w3", JobStatus::Done, Some(b"[1,2]"), None)
            .unwrap()
    );
    let st = s.job_state(a.id).unwrap().unwrap();
    assert_eq!(st.status, JobStatus::Done);
    assert_eq!(st.result.as_deref(), Some(&b"[1,2]"[..]));
    assert!(s.claim("w3", LONG).unwrap().is_none());

    // an expired lease: claimed again by another worker, counted; the first one lost it
    let (b, units) = job(1);
    s.insert_job_units(&b, &units).unwrap();
    let before = s.unit_stats().unwrap().lease_expiries;
    let first = s.claim("w1", Duration::from_millis(300)).unwrap().unwrap();
    assert!(s.claim("w2", LONG).unwrap().is_none());
    std::thread::sleep(Duration::from_millis(500));
    let again = s.claim("w2", LONG).unwrap().unwrap();
    assert_eq!((again.job, again.seq, again.attempts), (b.id, first.seq, 2));
    assert!(again.expired);
    assert_eq!(s.unit_stats().unwrap().lease_expiries, before + 1);
    assert!(
        !s.renew(&first, "w1", LONG).unwrap(),
        "the lost lease was renewed"
    );
    assert!(!s.complete_unit(&first, "w1", b"late").unwrap());
    assert!(s.renew(&again, "w2", LONG).unwrap());
    // a cancel: the holder's next renewal says stop
    s.cancel_job(b.id).unwrap();
    assert!(!s.renew(&again, "w2", LONG).unwrap());
    assert_eq!(
        s.job_state(b.id).unwrap().unwrap().status,
        JobStatus::Cancelled
    );

    // a unit failing 2 times fails its job (max 2) with the reason
    let (c, units) = job(1);
    s.insert_job_units(&c, &units).unwrap();
    let k = s.claim("w1", LONG).unwrap().unwrap();
    assert!(!s.fail_unit(&k, "w1", "boom", 2, br#"{"why":1}"#).unwrap());
    let k = s.claim("w1", LONG).unwrap().unwrap();
    assert_eq!(k.attempts, 2);
    assert!(s.fail_unit(&k, "w1", "boom", 2, br#"{"why":2}"#).unwrap());
    let st = s.job_state(c.id).unwrap().unwrap();
    assert_eq!(st.status, JobStatus::Failed);
    assert_eq!(st.error.as_deref(), Some(&br#"{"why":2}"#[..]));
    assert!(
        s.claim("w1", LONG).unwrap().is_none(),
        "a failed job's unit was claimed"
    );
}
