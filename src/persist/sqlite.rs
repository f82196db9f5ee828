//! The embedded durable store: one SQLite file (WAL journal, `synchronous=FULL`, so a write
//! that returned survives a killed process and a power cut). One connection behind a mutex:
//! the writes are few (an upload, a job accepted, started, finished) and small next to the
//! calculations they record.

use std::path::Path;
use std::sync::Mutex;
use std::time::SystemTime;

use rusqlite::{Connection, OptionalExtension, params};
use uuid::Uuid;

use super::{
    BlobBounds, BlobKind, Durable, JobKind, JobRecord, NewJob, StoreError, from_ms, to_ms,
};
use crate::jobs::JobStatus;

/// Versioned migrations; `PRAGMA user_version` = how many have run. Append only.
const MIGRATIONS: &[&str] = &[
    // 1: uploads, jobs, the uploads each job names
    "CREATE TABLE blobs (
        kind TEXT NOT NULL,
        id TEXT NOT NULL,
        data BLOB NOT NULL,
        bytes INTEGER NOT NULL,
        last_used INTEGER NOT NULL,
        PRIMARY KEY (kind, id)
    );
    CREATE TABLE jobs (
        id TEXT PRIMARY KEY,
        kind TEXT NOT NULL,
        request BLOB NOT NULL,
        idempotency_key TEXT UNIQUE,
        request_hash TEXT,
        status TEXT NOT NULL,
        created_at_ms INTEGER NOT NULL,
        finished_at_ms INTEGER,
        result BLOB,
        error BLOB
    );
    CREATE TABLE job_refs (
        job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
        kind TEXT NOT NULL,
        blob_id TEXT NOT NULL
    );
    CREATE INDEX job_refs_blob ON job_refs (kind, blob_id);
    CREATE INDEX job_refs_job ON job_refs (job_id);",
    // 2: who submitted each job: a digest of the API token (never the token), NULL without
    // authentication
    "ALTER TABLE jobs ADD COLUMN owner TEXT",
];

pub struct Sqlite {
    conn: Mutex<Connection>,
    tick: Mutex<i64>,
}

fn err(e: rusqlite::Error) -> StoreError {
    StoreError(format!("sqlite: {e}"))
}

pub(crate) fn status_str(s: JobStatus) -> &'static str {
    match s {
        JobStatus::Queued => "queued",
        JobStatus::Running => "running",
        JobStatus::Done => "done",
        JobStatus::Failed => "failed",
        JobStatus::Cancelled => "cancelled",
    }
}

pub(crate) fn parse_status(s: &str) -> Option<JobStatus> {
    Some(match s {
        "queued" => JobStatus::Queued,
        "running" => JobStatus::Running,
        "done" => JobStatus::Done,
        "failed" => JobStatus::Failed,
        "cancelled" => JobStatus::Cancelled,
        _ => return None,
    })
}

pub(crate) fn blob_kind(s: &str) -> Option<BlobKind> {
    match s {
        "photometry" => Some(BlobKind::Photometry),
        "surface" => Some(BlobKind::Surface),
        _ => None,
    }
}

/// Runs the migrations this binary knows past the file's version; refuses a newer file.
pub fn migrate(conn: &mut Connection) -> Result<(), StoreError> {
    let have: i64 = conn
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .map_err(err)?;
    let know = MIGRATIONS.len() as i64;
    if have > know {
        return Err(StoreError(format!(
            "the store has schema version {have}, newer than this roadlux knows ({know}); \
             run a newer roadlux on it or point ROADLUX_DATA_DIR elsewhere"
        )));
    }
    for (i, sql) in MIGRATIONS.iter().enumerate().skip(have as usize) {
        let tx = conn.transaction().map_err(err)?;
        tx.execute_batch(sql).map_err(err)?;
        tx.pragma_update(None, "user_version", (i + 1) as i64)
            .map_err(err)?;
        tx.commit().map_err(err)?;
    }
    Ok(())
}

impl Sqlite {
    pub fn open(path: &Path) -> Result<Sqlite, StoreError> {
        let mut conn = Connection::open(path).map_err(err)?;
        conn.pragma_update(None, "journal_mode", "WAL")
            .map_err(err)?;
        conn.pragma_update(None, "synchronous", "FULL")
            .map_err(err)?;
        conn.pragma_update(None, "foreign_keys", "ON")
            .map_err(err)?;
        conn.busy_timeout(std::time::Duration::from_secs(5))
            .map_err(err)?;
        migrate(&mut conn)?;
        let tick: i64 = conn
            .query_row("SELECT COALESCE(MAX(last_used), 0) FROM blobs", [], |r| {
                r.get(0)
            })
            .map_err(err)?;
        Ok(Sqlite {
            conn: Mutex::new(conn),
            tick: Mutex::new(tick),
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Connection> {
        self.conn.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn next_tick(&self) -> i64 {
        let mut t = self.tick.lock().unwrap_or_else(|p| p.into_inner());
        *t += 1;
        *t
    }
}

/// Deletes least recently used blobs of `kind` until both bounds hold, never `keep` and never
/// one named by a queued or running job.
fn evict_blobs(
    conn: &Connection,
    kind: BlobKind,
    keep: &str,
    bounds: BlobBounds,
) -> rusqlite::Result<()> {
    loop {
        let (n, bytes): (i64, i64) = conn.query_row(
            "SELECT COUNT(*), COALESCE(SUM(bytes), 0) FROM blobs WHERE kind = ?1",
            params![kind.as_str()],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )?;
        if n as usize <= bounds.max_entries && bytes as usize <= bounds.max_bytes {
            return Ok(());
        }
        let victim: Option<String> = conn
            .query_row(
                "SELECT b.id FROM blobs b WHERE b.kind = ?1 AND b.id <> ?2
                   AND NOT EXISTS (SELECT 1 FROM job_refs r JOIN jobs j ON j.id = r.job_id
                                   WHERE r.kind = b.kind AND r.blob_id = b.id
                                     AND j.status IN ('queued', 'running'))
                 ORDER BY b.last_used LIMIT 1",
                params![kind.as_str(), keep],
                |r| r.get(0),
            )
            .optional()?;
        let Some(v) = victim else { return Ok(()) };
        conn.execute(
            "DELETE FROM blobs WHERE kind = ?1 AND id = ?2",
            params![kind.as_str(), v],
        )?;
    }
}

impl Durable for Sqlite {
    fn put_blob(
        &self,
        kind: BlobKind,
        id: &str,
        data: &[u8],
        bounds: BlobBounds,
    ) -> Result<(), StoreError> {
        let t = self.next_tick();
        let mut c = self.lock();
        let tx = c.transaction().map_err(err)?;
        tx.execute(
            "INSERT INTO blobs (kind, id, data, bytes, last_used) VALUES (?1, ?2, ?3, ?4, ?5)
             ON CONFLICT (kind, id) DO UPDATE SET last_used = excluded.last_used",
            params![kind.as_str(), id, data, data.len() as i64, t],
        )
        .map_err(err)?;
        evict_blobs(&tx, kind, id, bounds).map_err(err)?;
        tx.commit().map_err(err)
    }

    fn get_blob(&self, kind: BlobKind, id: &str) -> Result<Option<Vec<u8>>, StoreError> {
        let t = self.next_tick();
        let c = self.lock();
        let data: Option<Vec<u8>> = c
            .query_row(
                "SELECT data FROM blobs WHERE kind = ?1 AND id = ?2",
                params![kind.as_str(), id],
                |r| r.get(0),
            )
            .optional()
            .map_err(err)?;
        if data.is_some() {
            c.execute(
                "UPDATE blobs SET last_used = ?3 WHERE kind = ?1 AND id = ?2",
                params![kind.as_str(), id, t],
            )
            .map_err(err)?;
        }
        Ok(data)
    }

    fn insert_job(&self, job: &NewJob) -> Result<(), StoreError> {
        let mut c = self.lock();
        let tx = c.transaction().map_err(err)?;
        let (key, hash) = match &job.idempotency {
            Some((k, h)) => (Some(k.as_str()), Some(h.as_str())),
            None => (None, None),
        };
        tx.execute(
            "INSERT INTO jobs (id, kind, request, idempotency_key, request_hash, status, created_at_ms,
                               owner)
             VALUES (?1, ?2, ?3, ?4, ?5, 'queued', ?6, ?7)",
            params![
                job.id.to_string(),
                job.kind.as_str(),
                job.request,
                key,
                hash,
                to_ms(job.created_at),
                job.owner
            ],
        )
        .map_err(err)?;
        for (kind, blob) in &job.refs {
            tx.execute(
                "INSERT INTO job_refs (job_id, kind, blob_id) VALUES (?1, ?2, ?3)",
                params![job.id.to_string(), kind.as_str(), blob],
            )
            .map_err(err)?;
        }
        tx.commit().map_err(err)
    }

    fn set_running(&self, id: Uuid) -> Result<(), StoreError> {
        self.lock()
            .execute(
                "UPDATE jobs SET status = 'running' WHERE id = ?1 AND status = 'queued'",
                params![id.to_string()],
            )
            .map(|_| ())
            .map_err(err)
    }

    fn finish_job(
        &self,
        id: Uuid,
        status: JobStatus,
        finished_at: SystemTime,
        result: Option<&[u8]>,
        error: Option<&[u8]>,
    ) -> Result<(), StoreError> {
        self.lock()
            .execute(
                "UPDATE jobs SET status = ?2, finished_at_ms = ?3, result = ?4, error = ?5
                 WHERE id = ?1",
                params![
                    id.to_string(),
                    status_str(status),
                    to_ms(finished_at),
                    result,
                    error
                ],
            )
            .map(|_| ())
            .map_err(err)
    }

    fn delete_jobs(&self, ids: &[Uuid]) -> Result<(), StoreError> {
        let mut c = self.lock();
        let tx = c.transaction().map_err(err)?;
        for id in ids {
            tx.execute("DELETE FROM jobs WHERE id = ?1", params![id.to_string()])
                .map_err(err)?;
        }
        tx.commit().map_err(err)
    }

    fn load_jobs(&self) -> Result<Vec<JobRecord>, StoreError> {
        let c = self.lock();
        let mut refs_q = c
            .prepare("SELECT kind, blob_id FROM job_refs WHERE job_id = ?1")
            .map_err(err)?;
        let mut q = c
            .prepare(
                "SELECT id, kind, request, idempotency_key, request_hash, status, created_at_ms,
                        finished_at_ms, result, error, owner
                 FROM jobs ORDER BY created_at_ms, id",
            )
            .map_err(err)?;
        let rows = q
            .query_map([], |r| {
                Ok((
                    r.get::<_, String>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, Vec<u8>>(2)?,
                    r.get::<_, Option<String>>(3)?,
                    r.get::<_, Option<String>>(4)?,
                    r.get::<_, String>(5)?,
                    r.get::<_, i64>(6)?,
                    r.get::<_, Option<i64>>(7)?,
                    r.get::<_, Option<Vec<u8>>>(8)?,
                    r.get::<_, Option<Vec<u8>>>(9)?,
                    r.get::<_, Option<String>>(10)?,
                ))
            })
            .map_err(err)?;
        let mut out = Vec::new();
        for row in rows {
            let (id, kind, request, key, hash, status, created, finished, result, error, owner) =
                row.map_err(err)?;
            let (Ok(uuid), Some(kind), Some(status)) = (
                Uuid::parse_str(&id),
                JobKind::parse(&kind),
                parse_status(&status),
            ) else {
                tracing::warn!(job = %id, "skipping a stored job this binary cannot read");
                continue;
            };
            let refs = refs_q
                .query_map(params![id], |r| {
                    Ok((r.get::<_, String>(0)?, r.get::<_, String>(1)?))
                })
                .map_err(err)?
                .filter_map(|r| r.ok())
                .filter_map(|(k, b)| blob_kind(&k).map(|k| (k, b)))
                .collect();
            out.push(JobRecord {
                job: NewJob {
                    id: uuid,
                    kind,
                    request,
                    idempotency: key.zip(hash),
                    created_at: from_ms(created),
                    refs,
                    owner,
                },
                status,
                finished_at: finished.map(from_ms),
                result,
                error,
            });
        }
        Ok(out)
    }

    fn ping(&self) -> Result<(), StoreError> {
        self.lock()
            .query_row("SELECT 1", [], |r| r.get::<_, i64>(0))
            .map(|_| ())
            .map_err(err)
    }

    fn name(&self) -> &'static str {
        "sqlite"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(tag: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!(
            "roadlux-sqlite-{tag}-{}-{}",
            std::process::id(),
            Uuid::now_v7()
        ));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn job(kind: JobKind, refs: Vec<(BlobKind, String)>) -> NewJob {
        NewJob {
            id: Uuid::now_v7(),
            kind,
            request: br#"{"a":1}"#.to_vec(),
            idempotency: Some(("key-1".into(), "abc".into())),
            created_at: from_ms(1_700_000_000_123),
            refs,
            owner: Some("0123abcd".into()),
        }
    }

    const WIDE: BlobBounds = BlobBounds {
        max_entries: 100,
        max_bytes: 1 << 20,
    };

    #[test]
    fn jobs_survive_reopening_with_their_state() {
        let d = temp_dir("reopen");
        let path = d.join("s.sqlite3");
        let a = job(JobKind::Optimise, vec![(BlobKind::Photometry, "p1".into())]);
        let mut b = job(JobKind::Evaluate, vec![]);
        b.idempotency = None;
        {
            let s = Sqlite::open(&path).unwrap();
            s.insert_job(&a).unwrap();
            s.insert_job(&b).unwrap();
            s.set_running(a.id).unwrap();
            s.finish_job(
                b.id,
                JobStatus::Done,
                from_ms(1_700_000_001_000),
                Some(b"[1]"),
                None,
            )
            .unwrap();
        }
        let s = Sqlite::open(&path).unwrap();
        let all = s.load_jobs().unwrap();
        assert_eq!(all.len(), 2);
        let ra = all.iter().find(|r| r.job.id == a.id).unwrap();
        assert_eq!(ra.job, a);
        assert_eq!(ra.status, JobStatus::Running);
        let rb = all.iter().find(|r| r.job.id == b.id).unwrap();
        assert_eq!(rb.status, JobStatus::Done);
        assert_eq!(rb.result.as_deref(), Some(&b"[1]"[..]));
        assert_eq!(rb.finished_at, Some(from_ms(1_700_000_001_000)));
        s.delete_jobs(&[a.id]).unwrap();
        assert_eq!(s.load_jobs().unwrap().len(), 1);
        let _ = std::fs::remove_dir_all(d);
    }

    #[test]
    fn an_idempotency_key_is_taken_once() {
        let d = temp_dir("idem");
        let s = Sqlite::open(&d.join("s.sqlite3")).unwrap();
        s.insert_job(&job(JobKind::Batch, vec![])).unwrap();
        assert!(s.insert_job(&job(JobKind::Batch, vec![])).is_err());
        let _ = std::fs::remove_dir_all(d);
    }

    #[test]
    fn a_newer_schema_is_refused() {
        let d = temp_dir("newer");
        let path = d.join("s.sqlite3");
        drop(Sqlite::open(&path).unwrap());
        {
            let c = Connection::open(&path).unwrap();
            c.pragma_update(None, "user_version", MIGRATIONS.len() as i64 + 1)
                .unwrap();
        }
        let Err(e) = Sqlite::open(&path) else {
            panic!("a newer schema was accepted")
        };
        assert!(e.0.contains("newer than this roadlux knows"), "{e}");
        let _ = std::fs::remove_dir_all(d);
    }

    #[test]
    fn blob_eviction_is_lru_and_spares_what_active_jobs_name() {
        let d = temp_dir("blobs");
        let s = Sqlite::open(&d.join("s.sqlite3")).unwrap();
        let two = BlobBounds {
            max_entries: 2,
            max_bytes: 1 << 20,
        };
        s.put_blob(BlobKind::Photometry, "a", b"A", two).unwrap();
        s.put_blob(BlobKind::Photometry, "b", b"B", two).unwrap();
        // a queued job names "a", the least recently used one
        s.insert_job(&job(
            JobKind::Evaluate,
            vec![(BlobKind::Photometry, "a".into())],
        ))
        .unwrap();
        s.put_blob(BlobKind::Photometry, "c", b"C", two).unwrap();
        assert!(s.get_blob(BlobKind::Photometry, "a").unwrap().is_some());
        assert!(s.get_blob(BlobKind::Photometry, "b").unwrap().is_none());
        assert_eq!(
            s.get_blob(BlobKind::Photometry, "c").unwrap().as_deref(),
            Some(&b"C"[..])
        );
        // other kinds are bounded on their own
        s.put_blob(BlobKind::Surface, "a", b"S", WIDE).unwrap();
        assert_eq!(
            s.get_blob(BlobKind::Surface, "a").unwrap().as_deref(),
            Some(&b"S"[..])
        );
        // byte bound
        let small = BlobBounds {
            max_entries: 100,
            max_bytes: 3,
        };
        s.put_blob(BlobKind::Surface, "big", b"xyz", small).unwrap();
        assert!(s.get_blob(BlobKind::Surface, "a").unwrap().is_none());
        let _ = std::fs::remove_dir_all(d);
    }
}
