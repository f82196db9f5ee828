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
    BlobBounds, BlobKind, Durable, JobKind, JobRecord, NewJob, StoreError, from_ms, to_ms,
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
];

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
        let id = job.id.to_string();
        let (key, hash) = match &job.idempotency {
            Some((k, h)) => (Some(k.as_str()), Some(h.as_str())),
            None => (None, None),
        };
        self.with(|c| {
            let mut tx = c.transaction()?;
            tx.execute(
                "INSERT INTO jobs (id, kind, request, idempotency_key, request_hash, status,
                                   created_at_ms, owner)
                 VALUES ($1, $2, $3, $4, $5, 'queued', $6, $7)",
                &[
                    &id,
                    &job.kind.as_str(),
                    &job.request,
                    &key,
                    &hash,
                    &to_ms(job.created_at),
                    &job.owner,
                ],
            )?;
            for (kind, blob) in &job.refs {
                tx.execute(
                    "INSERT INTO job_refs (job_id, kind, blob_id) VALUES ($1, $2, $3)",
                    &[&id, &kind.as_str(), blob],
                )?;
            }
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
