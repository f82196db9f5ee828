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
        if let Some(url) = self.database_url.as_deref().filter(|u| !u.is_empty()) {
            let config = postgres::parse_url(url)?;
            let s = postgres::Postgres::open(config)
                .map_err(|e| format!("cannot open the PostgreSQL store: {e}"))?;
            return Ok(Some(Arc::new(s)));
        }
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

/// Milliseconds since the Unix epoch (0 for times before it).
pub fn to_ms(t: SystemTime) -> i64 {
    t.duration_since(UNIX_EPOCH)
        .map(|d| d.as_millis().min(i64::MAX as u128) as i64)
        .unwrap_or(0)
}

pub fn from_ms(ms: i64) -> SystemTime {
    UNIX_EPOCH + Duration::from_millis(ms.max(0) as u64)
}
