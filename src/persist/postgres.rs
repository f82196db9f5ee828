//! The PostgreSQL store (`ROADLUX_DATABASE_URL=postgres://…`): the same tables as the SQLite
//! one, so that several processes can share uploads and job records. The synchronous
//! `postgres` client (tokio-postgres driven by its own small runtime) behind a mutex, called
//! from blocking threads; a lost connection is opened again on the next call. No TLS: the
//! database is expected on a private network or the loopback (`sslmode` other than `disable`
//! or `prefer` is refused at start-up).

use std::sync::Mutex;
use std::time::{Duration, SystemTime};

use postgres::{Client, Config, NoTls};
use uuid::Uuid;

use super::{
    BlobBounds, BlobKind, Claim, Durable, JobKind, JobRecord, NewJob, SharedJob, SharedJobs,
    StoreError, UnitRange, UnitStats, from_ms, to_ms,
};
use crate::jobs::JobStatus;

/// Versioned migrations; `roadlux_schema.version` = how many have run. Append only.
const MIGRATIONS: &[&str] = &[
    // 1: uploads, jobs, the uploads each job names
    "CREATE SEQUENCE blob_tick;
    CREATE TABLE blobs (
        kind TEXT NOT NULL,
        id TEXT NOT NULL,
        data BYTEA NOT NULL,
        bytes BIGINT NOT NULL,
        last_used BIGINT NOT NULL,
        PRIMARY KEY (kind, id)
    );
    CREATE TABLE jobs (
        id TEXT PRIMARY KEY,
        kind TEXT NOT NULL,
        request BYTEA NOT NULL,
        idempotency_key TEXT UNIQUE,
        request_hash TEXT,
        status TEXT NOT NULL,
        created_at_ms BIGINT NOT NULL,
        finished_at_ms BIGINT,
        result BYTEA,
        error BYTEA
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
    // 3: work units of jobs, claimed by workers under a lease (ms of the database's clock)
    "CREATE TABLE units (
        job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
        seq INTEGER NOT NULL,
        lo BIGINT NOT NULL,
        hi BIGINT NOT NULL,
        merge BOOLEAN NOT NULL,
        status TEXT NOT NULL DEFAULT 'queued',
        worker TEXT,
        lease_until_ms BIGINT,
        attempts INTEGER NOT NULL DEFAULT 0,
        expiries INTEGER NOT NULL DEFAULT 0,
        result BYTEA,
        error TEXT,
        PRIMARY KEY (job_id, seq)
    );
    CREATE INDEX units_open ON units (status) WHERE status <> 'done';
    ALTER TABLE jobs ADD COLUMN units_total INTEGER NOT NULL DEFAULT 0;
    ALTER TABLE jobs ADD COLUMN units_done INTEGER NOT NULL DEFAULT 0;",
];

/// The database's clock in ms since the Unix epoch (leases are compared on one clock).
const NOW_MS: &str = "(extract(epoch from clock_timestamp()) * 1000)::BIGINT";

/// Arbitrary key of the advisory lock that serialises migrations of concurrent starts.
const MIGRATION_LOCK: i64 = 0x0072_6f61_646c_7578;

pub struct Postgres {
    config: Config,
    client: Mutex<Option<Client>>,
}

fn err(e: postgres::Error) -> StoreError {
    StoreError(format!("postgres: {e}"))
}

/// Parses and checks `ROADLUX_DATABASE_URL`, naming what is wrong.
pub fn parse_url(url: &str) -> Result<Config, String> {
    if !(url.starts_with("postgres://") || url.starts_with("postgresql://")) {
        return Err(
            "ROADLUX_DATABASE_URL must start with postgres:// or postgresql:// \
             (e.g. postgres://roadlux:secret@db:5432/roadlux)"
                .into(),
        );
    }
    let mut c: Config = url
        .parse()
        .map_err(|e| format!("ROADLUX_DATABASE_URL is not a valid PostgreSQL URL: {e}"))?;
    if c.get_hosts().is_empty() {
        return Err("ROADLUX_DATABASE_URL names no host".into());
    }
    if c.get_ssl_mode() == postgres::config::SslMode::Require {
        return Err(
            "ROADLUX_DATABASE_URL asks for TLS (sslmode=require); roadlux connects without \
             TLS: use sslmode=disable on a private network"
                .into(),
        );
    }
    if c.get_connect_timeout().is_none() {
        c.connect_timeout(Duration::from_secs(3));
    }
    if c.get_application_name().is_none() {
        c.application_name("roadlux");
    }
    Ok(c)
}

fn status_str(s: JobStatus) -> &'static str {
    super::sqlite::status_str(s)
}

impl Postgres {
    /// Connects and runs the migrations (refusing a newer schema).
    pub fn open(config: Config) -> Result<Postgres, StoreError> {
        let mut client = config.connect(NoTls).map_err(err)?;
        migrate(&mut client)?;
        Ok(Postgres {
            config,
            client: Mutex::new(Some(client)),
        })
    }

    /// Runs `f` on a live connection (connecting again when the last one was lost).
    fn with<T>(
        &self,
        f: impl FnOnce(&mut Client) -> Result<T, postgres::Error>,
    ) -> Result<T, StoreError> {
        let mut g = self.client.lock().unwrap_or_else(|p| p.into_inner());
        if g.as_ref().is_none_or(|c| c.is_closed()) {
            *g = None;
            *g = Some(self.config.connect(NoTls).map_err(err)?);
        }
        let c = g.as_mut().expect("connected above");
        let r = f(c);
        if c.is_closed() {
            *g = None;
        }
        r.map_err(err)
    }
}

fn migrate(c: &mut Client) -> Result<(), StoreError> {
    let mut tx = c.transaction().map_err(err)?;
    tx.execute("SELECT pg_advisory_xact_lock($1)", &[&MIGRATION_LOCK])
        .map_err(err)?;
    tx.batch_execute("CREATE TABLE IF NOT EXISTS roadlux_schema (version INTEGER NOT NULL)")
        .map_err(err)?;
    let have: i32 = tx
        .query_opt("SELECT version FROM roadlux_schema", &[])
        .map_err(err)?
        .map_or(0, |r| r.get(0));
    let know = MIGRATIONS.len() as i32;
    if have > know {
        return Err(StoreError(format!(
            "the database has schema version {have}, newer than this roadlux knows ({know}); \
             run a newer roadlux on it or use another database"
        )));
    }
    for sql in MIGRATIONS.iter().skip(have as usize) {
        tx.batch_execute(sql).map_err(err)?;
    }
    tx.execute("DELETE FROM roadlux_schema", &[]).map_err(err)?;
    tx.execute("INSERT INTO roadlux_schema (version) VALUES ($1)", &[&know])
        .map_err(err)?;
    tx.commit().map_err(err)
}

fn evict_blobs(
    tx: &mut postgres::Transaction<'_>,
    kind: BlobKind,
    keep: &str,
    bounds: BlobBounds,
) -> Result<(), postgres::Error> {
    loop {
        let r = tx.query_one(
            "SELECT COUNT(*), COALESCE(SUM(bytes), 0)::BIGINT FROM blobs WHERE kind = $1",
            &[&kind.as_str()],
        )?;
        let (n, bytes): (i64, i64) = (r.get(0), r.get(1));
        if n as usize <= bounds.max_entries && bytes as usize <= bounds.max_bytes {
            return Ok(());
        }
        let victim = tx.query_opt(
            "SELECT b.id FROM blobs b WHERE b.kind = $1 AND b.id <> $2
               AND NOT EXISTS (SELECT 1 FROM job_refs r JOIN jobs j ON j.id = r.job_id
                               WHERE r.kind = b.kind AND r.blob_id = b.id
                                 AND j.status IN ('queued', 'running'))
             ORDER BY b.last_used LIMIT 1",
            &[&kind.as_str(), &keep],
        )?;
        let Some(v) = victim else { return Ok(()) };
        let id: String = v.get(0);
        tx.execute(
            "DELETE FROM blobs WHERE kind = $1 AND id = $2",
            &[&kind.as_str(), &id],
        )?;
    }
}

fn insert_job_tx(
    tx: &mut postgres::Transaction<'_>,
    job: &NewJob,
    units_total: i32,
) -> Result<(), postgres::Error> {
    let id = job.id.to_string();
    let (key, hash) = match &job.idempotency {
        Some((k, h)) => (Some(k.as_str()), Some(h.as_str())),
        None => (None, None),
    };
    tx.execute(
        "INSERT INTO jobs (id, kind, request, idempotency_key, request_hash, status,
                           created_at_ms, units_total, owner)
         VALUES ($1, $2, $3, $4, $5, 'queued', $6, $7, $8)",
        &[
            &id,
            &job.kind.as_str(),
            &job.request,
            &key,
            &hash,
            &to_ms(job.created_at),
            &units_total,
            &job.owner,
        ],
    )?;
    for (kind, blob) in &job.refs {
        tx.execute(
            "INSERT INTO job_refs (job_id, kind, blob_id) VALUES ($1, $2, $3)",
            &[&id, &kind.as_str(), blob],
        )?;
    }
    Ok(())
}

impl Durable for Postgres {
    fn put_blob(
        &self,
        kind: BlobKind,
        id: &str,
        data: &[u8],
        bounds: BlobBounds,
    ) -> Result<(), StoreError> {
        self.with(|c| {
            let mut tx = c.transaction()?;
            tx.execute(
                "INSERT INTO blobs (kind, id, data, bytes, last_used)
                 VALUES ($1, $2, $3, $4, nextval('blob_tick'))
                 ON CONFLICT (kind, id) DO UPDATE SET last_used = EXCLUDED.last_used",
                &[&kind.as_str(), &id, &data, &(data.len() as i64)],
            )?;
            evict_blobs(&mut tx, kind, id, bounds)?;
            tx.commit()
        })
    }

    fn get_blob(&self, kind: BlobKind, id: &str) -> Result<Option<Vec<u8>>, StoreError> {
        self.with(|c| {
            let row = c.query_opt(
                "UPDATE blobs SET last_used = nextval('blob_tick') WHERE kind = $1 AND id = $2
                 RETURNING data",
                &[&kind.as_str(), &id],
            )?;
            Ok(row.map(|r| r.get::<_, Vec<u8>>(0)))
        })
    }

    fn insert_job(&self, job: &NewJob) -> Result<(), StoreError> {
        self.with(|c| {
            let mut tx = c.transaction()?;
            insert_job_tx(&mut tx, job, 0)?;
            tx.commit()
        })
    }

    fn set_running(&self, id: Uuid) -> Result<(), StoreError> {
        self.with(|c| {
            c.execute(
                "UPDATE jobs SET status = 'running' WHERE id = $1 AND status = 'queued'",
                &[&id.to_string()],
            )
            .map(|_| ())
        })
    }

    fn finish_job(
        &self,
        id: Uuid,
        status: JobStatus,
        finished_at: SystemTime,
        result: Option<&[u8]>,
        error: Option<&[u8]>,
    ) -> Result<(), StoreError> {
        self.with(|c| {
            c.execute(
                "UPDATE jobs SET status = $2, finished_at_ms = $3, result = $4, error = $5
                 WHERE id = $1",
                &[
                    &id.to_string(),
                    &status_str(status),
                    &to_ms(finished_at),
                    &result,
                    &error,
                ],
            )
            .map(|_| ())
        })
    }

    fn delete_jobs(&self, ids: &[Uuid]) -> Result<(), StoreError> {
        let ids: Vec<String> = ids.iter().map(Uuid::to_string).collect();
        self.with(|c| {
            c.execute("DELETE FROM jobs WHERE id = ANY($1)", &[&ids])
                .map(|_| ())
        })
    }

    fn load_jobs(&self) -> Result<Vec<JobRecord>, StoreError> {
        let (rows, refs) = self.with(|c| {
            let rows = c.query(
                "SELECT id, kind, request, idempotency_key, request_hash, status, created_at_ms,
                        finished_at_ms, result, error, owner
                 FROM jobs ORDER BY created_at_ms, id",
                &[],
            )?;
            let refs = c.query("SELECT job_id, kind, blob_id FROM job_refs", &[])?;
            Ok((rows, refs))
        })?;
        let mut by_job: std::collections::HashMap<String, Vec<(BlobKind, String)>> =
            std::collections::HashMap::new();
        for r in refs {
            let (job, kind, blob): (String, String, String) = (r.get(0), r.get(1), r.get(2));
            if let Some(k) = super::sqlite::blob_kind(&kind) {
                by_job.entry(job).or_default().push((k, blob));
            }
        }
        let mut out = Vec::new();
        for r in rows {
            let id: String = r.get(0);
            let kind: String = r.get(1);
            let status: String = r.get(5);
            let (Ok(uuid), Some(kind), Some(status)) = (
                Uuid::parse_str(&id),
                JobKind::parse(&kind),
                super::sqlite::parse_status(&status),
            ) else {
                tracing::warn!(job = %id, "skipping a stored job this binary cannot read");
                continue;
            };
            let key: Option<String> = r.get(3);
            let hash: Option<String> = r.get(4);
            out.push(JobRecord {
                job: NewJob {
                    id: uuid,
                    kind,
                    request: r.get(2),
                    idempotency: key.zip(hash),
                    created_at: from_ms(r.get(6)),
                    refs: by_job.remove(&id).unwrap_or_default(),
                    owner: r.get(10),
                },
                status,
                finished_at: r.get::<_, Option<i64>>(7).map(from_ms),
                result: r.get(8),
                error: r.get(9),
            });
        }
        Ok(out)
    }

    fn ping(&self) -> Result<(), StoreError> {
        self.with(|c| c.simple_query("SELECT 1").map(|_| ()))
    }

    fn name(&self) -> &'static str {
        "postgres"
    }
}

const ACTIVE: &str = "('queued', 'running')";

fn lease_ms(d: Duration) -> i64 {
    d.as_millis().min(i64::MAX as u128) as i64
}

fn shared_job(r: &postgres::Row) -> Option<SharedJob> {
    Some(SharedJob {
        status: super::sqlite::parse_status(&r.get::<_, String>(0))?,
        created_at: from_ms(r.get(1)),
        finished_at: r.get::<_, Option<i64>>(2).map(from_ms),
        units_done: r.get::<_, i32>(3) as i64,
        units_total: r.get::<_, i32>(4) as i64,
        result: r.get(5),
        error: r.get(6),
        owner: r.get(7),
    })
}

const JOB_STATE: &str =
    "SELECT status, created_at_ms, finished_at_ms, units_done, units_total, result, error, owner
     FROM jobs WHERE id = $1";

impl SharedJobs for Postgres {
    fn insert_job_units(&self, job: &NewJob, units: &[UnitRange]) -> Result<(), StoreError> {
        let id = job.id.to_string();
        self.with(|c| {
            let mut tx = c.transaction()?;
            insert_job_tx(&mut tx, job, units.len() as i32)?;
            insert_units_tx(&mut tx, &id, units)?;
            tx.commit()
        })
    }

    fn job_counts(&self) -> Result<crate::jobs::Counts, StoreError> {
        let rows =
            self.with(|k| k.query("SELECT status, COUNT(*) FROM jobs GROUP BY status", &[]))?;
        let mut c = crate::jobs::Counts::default();
        for r in rows {
            let n = r.get::<_, i64>(1).max(0) as usize;
            match super::sqlite::parse_status(&r.get::<_, String>(0)) {
                Some(JobStatus::Queued) => c.queued = n,
                Some(JobStatus::Running) => c.running = n,
                Some(JobStatus::Done) => c.done = n,
                Some(JobStatus::Failed) => c.failed = n,
                Some(JobStatus::Cancelled) => c.cancelled = n,
                None => {}
            }
        }
        Ok(c)
    }

    fn jobs_without_units(&self) -> Result<Vec<(Uuid, JobKind, Vec<u8>)>, StoreError> {
        let rows = self.with(|c| {
            c.query(
                &format!(
                    "SELECT id, kind, request FROM jobs j WHERE status IN {ACTIVE}
                       AND NOT EXISTS (SELECT 1 FROM units u WHERE u.job_id = j.id)
                     ORDER BY created_at_ms"
                ),
                &[],
            )
        })?;
        Ok(rows
            .iter()
            .filter_map(|r| {
                let id = Uuid::parse_str(&r.get::<_, String>(0)).ok()?;
                let kind = JobKind::parse(&r.get::<_, String>(1))?;
                Some((id, kind, r.get(2)))
            })
            .collect())
    }

    fn add_units(&self, id: Uuid, units: &[UnitRange]) -> Result<(), StoreError> {
        let id = id.to_string();
        self.with(|c| {
            let mut tx = c.transaction()?;
            // the job's row lock serialises replicas starting at once
            let row = tx.query_opt(
                "SELECT units_total FROM jobs WHERE id = $1 FOR UPDATE",
                &[&id],
            )?;
            let has: i64 = tx
                .query_one("SELECT COUNT(*) FROM units WHERE job_id = $1", &[&id])?
                .get(0);
            if row.is_some() && has == 0 {
                insert_units_tx(&mut tx, &id, units)?;
                tx.execute(
                    "UPDATE jobs SET units_total = $2 WHERE id = $1",
                    &[&id, &(units.len() as i32)],
                )?;
            }
            tx.commit()
        })
    }

    fn find_key(&self, key: &str) -> Result<Option<(Uuid, String)>, StoreError> {
        let row = self.with(|c| {
            c.query_opt(
                "SELECT id, request_hash FROM jobs WHERE idempotency_key = $1",
                &[&key],
            )
        })?;
        Ok(row.and_then(|r| {
            let id: String = r.get(0);
            let hash: Option<String> = r.get(1);
            Some((Uuid::parse_str(&id).ok()?, hash.unwrap_or_default()))
        }))
    }

    fn active_jobs(&self) -> Result<u64, StoreError> {
        let n: i64 = self.with(|c| {
            c.query_one(
                &format!("SELECT COUNT(*) FROM jobs WHERE status IN {ACTIVE}"),
                &[],
            )
            .map(|r| r.get(0))
        })?;
        Ok(n.max(0) as u64)
    }

    fn job_state(&self, id: Uuid) -> Result<Option<SharedJob>, StoreError> {
        let row = self.with(|c| c.query_opt(JOB_STATE, &[&id.to_string()]))?;
        Ok(row.as_ref().and_then(shared_job))
    }

    fn cancel_job(&self, id: Uuid) -> Result<Option<SharedJob>, StoreError> {
        let id_s = id.to_string();
        self.with(|c| {
            c.execute(
                &format!(
                    "UPDATE jobs SET status = 'cancelled', finished_at_ms = {NOW_MS}
                     WHERE id = $1 AND status IN {ACTIVE}"
                ),
                &[&id_s],
            )
        })?;
        self.job_state(id)
    }

    fn claim(&self, worker: &str, lease: Duration) -> Result<Option<Claim>, StoreError> {
        let lease = lease_ms(lease);
        let row = self.with(|c| {
            let mut tx = c.transaction()?;
            let row = tx.query_opt(
                &format!(
                    "WITH c AS (
                        SELECT u.job_id, u.seq, u.status AS was FROM units u
                        JOIN jobs j ON j.id = u.job_id
                        WHERE j.status IN {ACTIVE}
                          AND (u.status = 'queued'
                               OR (u.status = 'running' AND u.lease_until_ms < {NOW_MS}))
                          AND (NOT u.merge OR NOT EXISTS (
                                SELECT 1 FROM units o WHERE o.job_id = u.job_id
                                  AND NOT o.merge AND o.status <> 'done'))
                        ORDER BY j.created_at_ms, u.job_id, u.seq
                        LIMIT 1
                        FOR UPDATE OF u SKIP LOCKED)
                     UPDATE units u SET status = 'running', worker = $1,
                        lease_until_ms = {NOW_MS} + $2, attempts = u.attempts + 1,
                        expiries = u.expiries + CASE WHEN c.was = 'running' THEN 1 ELSE 0 END
                     FROM c WHERE u.job_id = c.job_id AND u.seq = c.seq
                     RETURNING u.job_id, u.seq, u.lo, u.hi, u.merge, u.attempts,
                               c.was = 'running'"
                ),
                &[&worker, &lease],
            )?;
            let Some(row) = row else {
                tx.commit()?;
                return Ok(None);
            };
            let job: String = row.get(0);
            tx.execute(
                "UPDATE jobs SET status = 'running' WHERE id = $1 AND status = 'queued'",
                &[&job],
            )?;
            let j = tx.query_one("SELECT kind, request FROM jobs WHERE id = $1", &[&job])?;
            tx.commit()?;
            Ok(Some((row, j)))
        })?;
        let Some((row, j)) = row else {
            return Ok(None);
        };
        let id: String = row.get(0);
        let kind: String = j.get(0);
        let (Ok(job), Some(kind)) = (Uuid::parse_str(&id), JobKind::parse(&kind)) else {
            return Err(StoreError(format!(
                "job {id} has a kind this roadlux does not know"
            )));
        };
        Ok(Some(Claim {
            job,
            kind,
            request: j.get(1),
            seq: row.get(1),
            range: UnitRange {
                lo: row.get(2),
                hi: row.get(3),
            },
            merge: row.get(4),
            attempts: row.get(5),
            expired: row.get(6),
        }))
    }

    fn renew(&self, c: &Claim, worker: &str, lease: Duration) -> Result<bool, StoreError> {
        let n = self.with(|k| {
            k.execute(
                &format!(
                    "UPDATE units u SET lease_until_ms = {NOW_MS} + $4 FROM jobs j
                     WHERE u.job_id = $1 AND u.seq = $2 AND u.worker = $3
                       AND u.status = 'running' AND j.id = u.job_id AND j.status IN {ACTIVE}"
                ),
                &[&c.job.to_string(), &c.seq, &worker, &lease_ms(lease)],
            )
        })?;
        Ok(n == 1)
    }

    fn complete_unit(&self, c: &Claim, worker: &str, result: &[u8]) -> Result<bool, StoreError> {
        let id = c.job.to_string();
        self.with(|k| {
            let mut tx = k.transaction()?;
            let n = tx.execute(
                "UPDATE units SET status = 'done', result = $4, lease_until_ms = NULL
                 WHERE job_id = $1 AND seq = $2 AND worker = $3 AND status = 'running'",
                &[&id, &c.seq, &worker, &result],
            )?;
            if n == 1 && !c.merge {
                tx.execute(
                    "UPDATE jobs SET units_done = units_done + 1 WHERE id = $1",
                    &[&id],
                )?;
            }
            tx.commit()?;
            Ok(n == 1)
        })
    }

    fn fail_unit(
        &self,
        c: &Claim,
        worker: &str,
        reason: &str,
        max_attempts: i32,
        job_error: &[u8],
    ) -> Result<bool, StoreError> {
        let id = c.job.to_string();
        self.with(|k| {
            let mut tx = k.transaction()?;
            let row = tx.query_opt(
                "UPDATE units SET status = 'queued', worker = NULL, lease_until_ms = NULL,
                        error = $4
                 WHERE job_id = $1 AND seq = $2 AND worker = $3 AND status = 'running'
                 RETURNING attempts",
                &[&id, &c.seq, &worker, &reason],
            )?;
            let attempts: i32 = row.map_or(0, |r| r.get(0));
            let failed = attempts >= max_attempts;
            if failed {
                fail_job_tx(&mut tx, &id, job_error)?;
            }
            tx.commit()?;
            Ok(failed)
        })
    }

    fn fail_job(&self, id: Uuid, error: &[u8]) -> Result<(), StoreError> {
        let id = id.to_string();
        self.with(|k| {
            let mut tx = k.transaction()?;
            fail_job_tx(&mut tx, &id, error)?;
            tx.commit()
        })
    }

    fn unit_results(&self, id: Uuid) -> Result<Vec<Vec<u8>>, StoreError> {
        let rows = self.with(|k| {
            k.query(
                "SELECT result FROM units WHERE job_id = $1 AND NOT merge ORDER BY seq",
                &[&id.to_string()],
            )
        })?;
        Ok(rows
            .iter()
            .map(|r| r.get::<_, Option<Vec<u8>>>(0).unwrap_or_default())
            .collect())
    }

    fn finish_merged(
        &self,
        c: &Claim,
        worker: &str,
        status: JobStatus,
        result: Option<&[u8]>,
        error: Option<&[u8]>,
    ) -> Result<bool, StoreError> {
        let id = c.job.to_string();
        self.with(|k| {
            let mut tx = k.transaction()?;
            let n = tx.execute(
                "UPDATE units SET status = 'done', lease_until_ms = NULL
                 WHERE job_id = $1 AND seq = $2 AND worker = $3 AND status = 'running'",
                &[&id, &c.seq, &worker],
            )?;
            if n == 1 {
                tx.execute(
                    &format!(
                        "UPDATE jobs SET status = $2, finished_at_ms = {NOW_MS}, result = $3,
                                error = $4
                         WHERE id = $1 AND status IN {ACTIVE}"
                    ),
                    &[&id, &status_str(status), &result, &error],
                )?;
            }
            tx.commit()?;
            Ok(n == 1)
        })
    }

    fn unit_stats(&self) -> Result<UnitStats, StoreError> {
        self.with(|k| {
            let r = k.query_one(
                &format!(
                    "SELECT COUNT(*) FILTER (WHERE u.status = 'queued' AND NOT u.merge
                                               AND j.status IN {ACTIVE}),
                            COUNT(*) FILTER (WHERE u.status = 'running'
                                               AND u.lease_until_ms >= {NOW_MS}),
                            COALESCE(SUM(u.attempts), 0)::BIGINT,
                            COALESCE(SUM(u.expiries), 0)::BIGINT
                     FROM units u JOIN jobs j ON j.id = u.job_id"
                ),
                &[],
            )?;
            Ok(UnitStats {
                queued: r.get(0),
                running: r.get(1),
                claimed: r.get(2),
                lease_expiries: r.get(3),
            })
        })
    }

    fn forget_finished(&self, before: SystemTime) -> Result<u64, StoreError> {
        self.with(|k| {
            k.execute(
                &format!("DELETE FROM jobs WHERE status NOT IN {ACTIVE} AND finished_at_ms < $1"),
                &[&to_ms(before)],
            )
        })
    }
}

/// Inserts a job's units and its merge unit after them.
fn insert_units_tx(
    tx: &mut postgres::Transaction<'_>,
    id: &str,
    units: &[UnitRange],
) -> Result<(), postgres::Error> {
    let st =
        tx.prepare("INSERT INTO units (job_id, seq, lo, hi, merge) VALUES ($1, $2, $3, $4, $5)")?;
    for (seq, u) in units.iter().enumerate() {
        tx.execute(&st, &[&id, &(seq as i32), &u.lo, &u.hi, &false])?;
    }
    let n = units.len() as i32;
    tx.execute(&st, &[&id, &n, &0i64, &0i64, &true])?;
    Ok(())
}

fn fail_job_tx(
    tx: &mut postgres::Transaction<'_>,
    id: &str,
    error: &[u8],
) -> Result<u64, postgres::Error> {
    tx.execute(
        &format!(
            "UPDATE jobs SET status = 'failed', finished_at_ms = {NOW_MS}, error = $2
             WHERE id = $1 AND status IN {ACTIVE}"
        ),
        &[&id, &error],
    )
}
