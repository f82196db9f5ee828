//! The durable store behind the service: uploaded photometry and r-tables (their source bytes,
//! content-addressed) and background jobs (kind, request, idempotency key, state, result,
//! expiry). Part of the service shell: the engine never sees it.
//!
//! Two backends behind one trait, [`Durable`]:
//! - `memory` (`ROADLUX_STORE=memory`): nothing is written; the in-process stores
//!   (`api::store::LruStore`, `jobs::JobStore`) are all there is, and a restart forgets;
//! - `sqlite` (the default): one SQLite file in `ROADLUX_DATA_DIR`, written through by those
//!   in-process stores, read back at start-up and on a cache miss;
//! - `postgres` (`ROADLUX_DATABASE_URL=postgres://…`): the same tables in PostgreSQL.
//!
//! Every method is synchronous (SQLite is); callers on tokio use `spawn_blocking`.

pub mod postgres;
pub mod sqlite;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use uuid::Uuid;

use crate::jobs::JobStatus;

/// What a blob is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BlobKind {
    /// A photometry upload: JSON `{text, tilt_data, tilt_angle}`.
    Photometry,
    /// An r-table upload: the file bytes.
    Surface,
}

impl BlobKind {
    pub fn as_str(self) -> &'static str {
        match self {
            BlobKind::Photometry => "photometry",
            BlobKind::Surface => "surface",
        }
    }
}

/// Which request a job runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JobKind {
    Evaluate,
    Optimise,
    Batch,
    /// An r-table fit from pictures (POST /v1/surfaces/fit).
    Fit,
}

impl JobKind {
    pub fn as_str(self) -> &'static str {
        match self {
            JobKind::Evaluate => "evaluate",
            JobKind::Optimise => "optimise",
            JobKind::Batch => "batch",
            JobKind::Fit => "fit",
        }
    }

    pub fn parse(s: &str) -> Option<JobKind> {
        match s {
            "evaluate" => Some(JobKind::Evaluate),
            "optimise" => Some(JobKind::Optimise),
            "batch" => Some(JobKind::Batch),
            "fit" => Some(JobKind::Fit),
            _ => None,
        }
    }
}

/// A job as accepted: everything needed to run it again after a restart.
#[derive(Clone, Debug, PartialEq)]
pub struct NewJob {
    pub id: Uuid,
    pub kind: JobKind,
    /// The request body as JSON (re-validated when the job is resumed).
    pub request: Vec<u8>,
    /// `Idempotency-Key` header and the SHA-256 of the request it came with.
    pub idempotency: Option<(String, String)>,
    pub created_at: SystemTime,
    /// Uploads the request names (kept while the job is queued or running).
    pub refs: Vec<(BlobKind, String)>,
    /// Who submitted it: a digest of the API token (never the token); None without
    /// authentication.
    pub owner: Option<String>,
}

/// A stored job.
#[derive(Clone, Debug, PartialEq)]
pub struct JobRecord {
    pub job: NewJob,
    pub status: JobStatus,
    pub finished_at: Option<SystemTime>,
    /// The result as serialised JSON.
    pub result: Option<Vec<u8>>,
    /// The problem document as serialised JSON.
    pub error: Option<Vec<u8>>,
}

/// The store could not be read or written.
#[derive(Debug, Clone, PartialEq)]
pub struct StoreError(pub String);

impl std::fmt::Display for StoreError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Bounds of the blob tables (the same numbers as the in-process LRU stores).
#[derive(Clone, Copy, Debug)]
pub struct BlobBounds {
    pub max_entries: usize,
    pub max_bytes: usize,
}

/// The durable store. Writes are synchronous and durable when they return.
pub trait Durable: Send + Sync {
    /// Stores a blob (idempotent: the id is the content's hash), then evicts the least
    /// recently used blobs of that kind above `bounds`, never one a queued or running job
    /// names.
    fn put_blob(
        &self,
        kind: BlobKind,
        id: &str,
        data: &[u8],
        bounds: BlobBounds,
    ) -> Result<(), StoreError>;
    fn get_blob(&self, kind: BlobKind, id: &str) -> Result<Option<Vec<u8>>, StoreError>;
    /// Records an accepted job (state `queued`) with its idempotency key and references.
    fn insert_job(&self, job: &NewJob) -> Result<(), StoreError>;
    fn set_running(&self, id: Uuid) -> Result<(), StoreError>;
    /// Records a job's end (or a later partial result of a cancelled one).
    fn finish_job(
        &self,
        id: Uuid,
        status: JobStatus,
        finished_at: SystemTime,
        result: Option<&[u8]>,
        error: Option<&[u8]>,
    ) -> Result<(), StoreError>;
    /// Forgets jobs (expired or evicted from the bounded job store).
    fn delete_jobs(&self, ids: &[Uuid]) -> Result<(), StoreError>;
    /// Every stored job, oldest first (start-up).
    fn load_jobs(&self) -> Result<Vec<JobRecord>, StoreError>;
    /// Cheap check that the store answers (`/readyz`).
    fn ping(&self) -> Result<(), StoreError>;
    /// Backend name for logs.
    fn name(&self) -> &'static str;
}

/// One work unit of a job to record with it: `lo..hi` is a range of geometry groups (an
/// optimisation), one item (a batch) or `0..1` (an evaluation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnitRange {
    pub lo: i64,
    pub hi: i64,
}

/// A unit a worker claimed: its job (kind and request, to prepare it) and its range; `merge`
/// is the job's last unit, which merges the others' results once they are all done.
#[derive(Clone, Debug, PartialEq)]
pub struct Claim {
    pub job: Uuid,
    pub kind: JobKind,
    pub request: Vec<u8>,
    pub seq: i32,
    pub range: UnitRange,
    pub merge: bool,
    /// Claims of this unit so far, this one included.
    pub attempts: i32,
    /// The unit was claimed again after its lease expired (its worker went away).
    pub expired: bool,
}

/// A job's state as the shared store has it (every replica reads the same).
#[derive(Clone, Debug, PartialEq)]
pub struct SharedJob {
    pub status: JobStatus,
    pub created_at: SystemTime,
    pub finished_at: Option<SystemTime>,
    pub units_done: i64,
    pub units_total: i64,
    pub result: Option<Vec<u8>>,
    pub error: Option<Vec<u8>>,
    /// Digest of the submitting API token (None without authentication).
    pub owner: Option<String>,
}

/// Counts of the work units in the shared store (for `/metrics`), over the jobs it holds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UnitStats {
    /// Units of active jobs waiting for a worker (merge units not counted): the queue depth.
    pub queued: i64,
    /// Units held by a worker under a lease that has not expired.
    pub running: i64,
    /// Claims made (one per attempt).
    pub claimed: i64,
    /// Claims of a unit whose previous worker's lease had expired.
    pub lease_expiries: i64,
}

/// The shared job queue of replicas and workers (PostgreSQL): jobs with their work units,
/// claimed under a lease that the worker renews. Times are the database's clock, so workers
/// on machines whose clocks differ agree on when a lease ends.
pub trait SharedJobs: Send + Sync {
    /// Records an accepted job (state `queued`) with its units and the merge unit after them.
    fn insert_job_units(&self, job: &NewJob, units: &[UnitRange]) -> Result<(), StoreError>;
    /// The job an idempotency key made and the request hash it came with.
    fn find_key(&self, key: &str) -> Result<Option<(Uuid, String)>, StoreError>;
    /// Jobs queued or running (the queue bound).
    fn active_jobs(&self) -> Result<u64, StoreError>;
    fn job_state(&self, id: Uuid) -> Result<Option<SharedJob>, StoreError>;
    /// Marks a queued or running job cancelled (workers see it at their next renewal).
    fn cancel_job(&self, id: Uuid) -> Result<Option<SharedJob>, StoreError>;
    /// Claims the oldest claimable unit (`FOR UPDATE SKIP LOCKED`): queued, or running with
    /// an expired lease; a merge unit only once every other unit of its job is done.
    fn claim(&self, worker: &str, lease: Duration) -> Result<Option<Claim>, StoreError>;
    /// Extends the lease; `false` when the job is no longer active or the lease was lost
    /// (the worker then stops the unit).
    fn renew(&self, c: &Claim, worker: &str, lease: Duration) -> Result<bool, StoreError>;
    /// Stores a unit's result (only while this worker holds its lease); `false` if it did not.
    fn complete_unit(&self, c: &Claim, worker: &str, result: &[u8]) -> Result<bool, StoreError>;
    /// Gives a unit back after a failure with its reason; at `max_attempts` claims the job
    /// fails with `job_error` instead. Returns whether the job failed.
    fn fail_unit(
        &self,
        c: &Claim,
        worker: &str,
        reason: &str,
        max_attempts: i32,
        job_error: &[u8],
    ) -> Result<bool, StoreError>;
    /// Fails an active job with `error` (a problem document).
    fn fail_job(&self, id: Uuid, error: &[u8]) -> Result<(), StoreError>;
    /// The results of a job's work units, in unit order.
    fn unit_results(&self, id: Uuid) -> Result<Vec<Vec<u8>>, StoreError>;
    /// Ends a job from its merge unit (only while this worker holds the merge unit's lease).
    fn finish_merged(
        &self,
        c: &Claim,
        worker: &str,
        status: JobStatus,
        result: Option<&[u8]>,
        error: Option<&[u8]>,
    ) -> Result<bool, StoreError>;
    fn unit_stats(&self) -> Result<UnitStats, StoreError>;
    /// Jobs by status (`/metrics` `roadlux_jobs`), over the jobs the store holds.
    fn job_counts(&self) -> Result<crate::jobs::Counts, StoreError>;
    /// Active jobs recorded without units (accepted before the queue existed): id, kind,
    /// request.
    fn jobs_without_units(&self) -> Result<Vec<(Uuid, JobKind, Vec<u8>)>, StoreError>;
    /// Gives such a job its units (nothing if it has some by now).
    fn add_units(&self, id: Uuid, units: &[UnitRange]) -> Result<(), StoreError>;
    /// Deletes jobs that finished before `before`; returns how many.
    fn forget_finished(&self, before: SystemTime) -> Result<u64, StoreError>;
}

/// Which store to use.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum StoreKind {
    /// SQLite in the data directory: survives restarts.
    Sqlite,
    /// Nothing written to disk: a restart forgets uploads and jobs.
    Memory,
}

/// Default data directory of `cargo run` (the container image sets `/data`).
pub const DEFAULT_DATA_DIR: &str = "roadlux-data";

/// Store options of `roadlux serve`.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct StoreConfig {
    /// `sqlite` (durable, in --data-dir) or `memory` (forgets on restart).
    #[arg(long = "store", env = "ROADLUX_STORE", default_value = "sqlite")]
    pub kind: StoreKind,
    /// Directory of the SQLite store (created if missing).
    #[arg(long, env = "ROADLUX_DATA_DIR", default_value = DEFAULT_DATA_DIR)]
    pub data_dir: PathBuf,
    /// PostgreSQL instead of SQLite: `postgres://USER:PASSWORD@HOST:PORT/DB` (no TLS).
    #[arg(long, env = "ROADLUX_DATABASE_URL", hide_env_values = true)]
    pub database_url: Option<String>,
}

impl Default for StoreConfig {
    fn default() -> Self {
        StoreConfig {
            kind: StoreKind::Sqlite,
            data_dir: PathBuf::from(DEFAULT_DATA_DIR),
            database_url: None,
        }
    }
}

impl StoreConfig {
    /// Opens the configured store (running migrations); `None` for `memory`.
    pub fn open(&self) -> Result<Option<Arc<dyn Durable>>, String> {
        self.open_shared().map(|(d, _)| d)
    }

    /// As [`StoreConfig::open`], with the shared job queue of a PostgreSQL store.
    pub fn open_shared(&self) -> Result<Opened, String> {
        if let Some(url) = self.database_url.as_deref().filter(|u| !u.is_empty()) {
            let config = postgres::parse_url(url)?;
            let s = Arc::new(
                postgres::Postgres::open(config)
                    .map_err(|e| format!("cannot open the PostgreSQL store: {e}"))?,
            );
            return Ok((Some(s.clone()), Some(s)));
        }
        self.open_local().map(|d| (d, None))
    }

    fn open_local(&self) -> Result<Option<Arc<dyn Durable>>, String> {
        match self.kind {
            StoreKind::Memory => Ok(None),
            StoreKind::Sqlite => {
                std::fs::create_dir_all(&self.data_dir).map_err(|e| {
                    format!(
                        "cannot create the data directory {} (ROADLUX_DATA_DIR): {e}",
                        self.data_dir.display()
                    )
                })?;
                let path = self.data_dir.join("roadlux.sqlite3");
                let s = sqlite::Sqlite::open(&path)
                    .map_err(|e| format!("cannot open the store {}: {e}", path.display()))?;
                Ok(Some(Arc::new(s)))
            }
        }
    }
}

/// The durable store and, over PostgreSQL, the shared job queue.
pub type Opened = (Option<Arc<dyn Durable>>, Option<Arc<dyn SharedJobs>>);

/// Milliseconds since the Unix epoch (0 for times before it).
pub fn to_ms(t: SystemTime) -> i64 {
    t.duration_since(UNIX_EPOCH)
        .map(|d| d.as_millis().min(i64::MAX as u128) as i64)
        .unwrap_or(0)
}

pub fn from_ms(ms: i64) -> SystemTime {
    UNIX_EPOCH + Duration::from_millis(ms.max(0) as u64)
}
