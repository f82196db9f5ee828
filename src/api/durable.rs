//! The service's side of the durable store (`crate::persist`): how uploads and jobs are
//! written to it and read back. Jobs are recorded by kind and request JSON, so a job that was
//! queued or running when the process stopped is validated and run again at the next start;
//! finished jobs come back with their result (serialised JSON) until their TTL ends.

use std::sync::{Arc, Mutex};

use serde::Deserialize;

use crate::api::AppState;
use crate::api::dto::photometry::summary;
use crate::api::dto::scheme::Resolver;
use crate::api::error::{ApiError, Problem};
use crate::api::service::{Catalog, StoredPhotometry, StoredSurface};
use crate::jobs::{Accept, Final, Recorder, Weigh};
use crate::persist::{BlobKind, Durable, JobRecord, NewJob, StoreError};
use crate::photometry::{self, ParseOptions, Photometry};
use crate::surface::{self, Surface};

impl Weigh for Problem {
    fn weight(&self) -> usize {
        self.type_uri.len()
            + self.title.len()
            + self.detail.len()
            + self
                .errors
                .iter()
                .map(|e| e.path.len() + e.message.len() + 16)
                .sum::<usize>()
            + 64
    }
}

/// Records job starts and ends in the durable store.
pub struct DurableRecorder(pub Arc<dyn Durable>);

impl Recorder<crate::api::JobResult, Problem> for DurableRecorder {
    fn started(&self, id: uuid::Uuid) {
        if let Err(e) = self.0.set_running(id) {
            tracing::error!(job = %id, error = %e, "could not record the job's start");
        }
    }

    fn finished(
        &self,
        id: uuid::Uuid,
        (status, at, result, error): Final<crate::api::JobResult, Problem>,
    ) {
        let err = error.and_then(|p| serde_json::to_vec(&p).ok());
        let res = result.as_deref().map(str::as_bytes);
        // The store may be away for a while (a database restart): retry with back-off,
        // 0.25 s doubling to 8 s, about two minutes in all; then the job runs again at the
        // next start of a process on this store.
        let mut wait = std::time::Duration::from_millis(250);
        for attempt in 1.. {
            match self.0.finish_job(id, status, at, res, err.as_deref()) {
                Ok(()) => return,
                Err(e) if attempt >= 20 => {
                    tracing::error!(job = %id, error = %e, "could not record the job's end");
                    return;
                }
                Err(e) => {
                    tracing::warn!(job = %id, error = %e, attempt, "recording the job's end; retrying");
                    std::thread::sleep(wait);
                    wait = (wait * 2).min(std::time::Duration::from_secs(8));
                }
            }
        }
    }
}

/// A photometry upload as kept in the durable store.
#[derive(serde::Serialize, Deserialize)]
struct PhotometryBlob {
    text: String,
    tilt_data: Option<String>,
    tilt_angle: Option<f64>,
}

/// The blob of a photometry upload (the text and the options it was read with).
pub fn photometry_blob(text: &str, opts: &ParseOptions) -> Vec<u8> {
    serde_json::to_vec(&PhotometryBlob {
        text: text.to_string(),
        tilt_data: opts.tilt_data.clone(),
        tilt_angle: opts.tilt_angle_deg,
    })
    .unwrap_or_default()
}

fn read_photometry(id: &str, blob: &[u8]) -> Option<StoredPhotometry> {
    let b: PhotometryBlob = serde_json::from_slice(blob).ok()?;
    let opts = ParseOptions {
        tilt_data: b.tilt_data,
        tilt_angle_deg: b.tilt_angle,
    };
    let p = photometry::parse(&b.text, &opts).ok()?;
    let sm = summary(id.to_string(), &p.photometry, &p.report);
    Some(StoredPhotometry {
        photometry: Arc::new(p.photometry),
        summary: sm,
    })
}

impl Catalog {
    /// An uploaded photometry file: from the in-process LRU, else read back from the durable
    /// store (and cached). Blocking: call on a pool or blocking thread.
    pub fn photometry_entry(&self, id: &str) -> Option<Arc<StoredPhotometry>> {
        self.photometry_lookup(id).ok().flatten()
    }

    /// As [`Catalog::photometry_entry`], telling a store that does not answer from an
    /// unknown id.
    pub fn photometry_lookup(&self, id: &str) -> Result<Option<Arc<StoredPhotometry>>, StoreError> {
        if let Some(p) = self.photometry.get(id) {
            return Ok(Some(p));
        }
        let Some(d) = self.durable.as_ref() else {
            return Ok(None);
        };
        let Some(blob) = d.get_blob(BlobKind::Photometry, id)? else {
            return Ok(None);
        };
        Ok(read_photometry(id, &blob).map(|p| {
            let held = p.held_bytes();
            self.photometry.insert(id.to_string(), held, || p).value
        }))
    }

    /// An uploaded r-table, as [`Catalog::photometry_entry`].
    pub fn surface_entry(&self, id: &str) -> Option<Arc<StoredSurface>> {
        self.surface_lookup(id).ok().flatten()
    }

    /// As [`Catalog::photometry_lookup`], for r-tables.
    pub fn surface_lookup(&self, id: &str) -> Result<Option<Arc<StoredSurface>>, StoreError> {
        if let Some(s) = self.surfaces.get(id) {
            return Ok(Some(s));
        }
        let Some(d) = self.durable.as_ref() else {
            return Ok(None);
        };
        let Some(blob) = d.get_blob(BlobKind::Surface, id)? else {
            return Ok(None);
        };
        Ok(surface::parse(&crate::api::extract::decode_text(&blob))
            .ok()
            .map(|t| {
                let entry = StoredSurface { table: Arc::new(t) };
                let held = entry.held_bytes();
                self.surfaces.insert(id.to_string(), held, || entry).value
            }))
    }

    /// Writes an upload to the durable store (nothing without one). Blocking.
    pub fn persist(&self, kind: BlobKind, id: &str, data: &[u8]) -> Result<(), StoreError> {
        let Some(d) = &self.durable else {
            return Ok(());
        };
        d.put_blob(kind, id, data, self.bounds(kind))
    }

    fn bounds(&self, kind: BlobKind) -> crate::persist::BlobBounds {
        let s = match kind {
            BlobKind::Photometry => self.photometry.bounds(),
            BlobKind::Surface => self.surfaces.bounds(),
        };
        crate::persist::BlobBounds {
            max_entries: s.0,
            max_bytes: s.1,
        }
    }
}

/// A resolver that notes which uploads a request names (a queued job keeps them stored).
pub struct Recording<'a> {
    pub catalog: &'a Catalog,
    pub seen: Mutex<Vec<(BlobKind, String)>>,
    /// Set when the store did not answer a look-up (then "unknown id" is not the answer).
    pub store_failed: std::sync::atomic::AtomicBool,
}

impl<'a> Recording<'a> {
    pub fn new(catalog: &'a Catalog) -> Self {
        Recording {
            catalog,
            seen: Mutex::new(Vec::new()),
            store_failed: std::sync::atomic::AtomicBool::new(false),
        }
    }

    fn note(&self, kind: BlobKind, id: &str) {
        let mut g = self.seen.lock().unwrap_or_else(|p| p.into_inner());
        if !g.iter().any(|(k, i)| *k == kind && i == id) {
            g.push((kind, id.to_string()));
        }
    }

    fn failed<T>(&self, r: Result<Option<T>, StoreError>) -> Option<T> {
        r.unwrap_or_else(|e| {
            tracing::warn!(error = %e, "the store did not answer a look-up");
            self.store_failed
                .store(true, std::sync::atomic::Ordering::Relaxed);
            None
        })
    }

    pub fn store_failed(&self) -> bool {
        self.store_failed.load(std::sync::atomic::Ordering::Relaxed)
    }

    pub fn into_refs(self) -> Vec<(BlobKind, String)> {
        self.seen.into_inner().unwrap_or_else(|p| p.into_inner())
    }
}

impl Resolver for Recording<'_> {
    fn photometry(&self, id: &str) -> Option<Arc<Photometry>> {
        let p = self.failed(self.catalog.photometry_lookup(id))?;
        self.note(BlobKind::Photometry, id);
        Some(p.photometry.clone())
    }

    fn surface(&self, name: &str) -> Option<Surface> {
        if let Some(t) = surface::builtin(name) {
            return Some(Surface::Table(t));
        }
        let s = self.failed(self.catalog.surface_lookup(name))?;
        self.note(BlobKind::Surface, name);
        Some(Surface::Table(s.table.clone()))
    }

    fn inline_photometry(
        &self,
        text: &str,
        opts: &ParseOptions,
    ) -> Result<Arc<crate::api::inline_cache::InlineParse>, photometry::ParseFailure> {
        self.catalog.inline_photometry(text, opts)
    }
}

/// Records an accepted job durably (nothing in memory mode). Blocking.
pub fn record_job(state: &AppState, job: &NewJob) -> Result<(), StoreError> {
    match &state.catalog.durable {
        Some(d) => d.insert_job(job),
        None => Ok(()),
    }
}

/// Reads the stored jobs back at start-up: finished ones with their results, queued and
/// running ones validated again and started. Returns (finished, resumed) counts.
pub async fn recover(state: &Arc<AppState>) -> Result<(usize, usize), String> {
    let Some(d) = state.catalog.durable.clone() else {
        return Ok((0, 0));
    };
    let mut all = tokio::task::spawn_blocking(move || d.load_jobs())
        .await
        .map_err(|e| e.to_string())?
        .map_err(|e| format!("cannot read the stored jobs: {e}"))?;
    all.sort_by_key(|r| (r.finished_at, r.job.created_at));
    let (mut finished, mut resumed) = (0, 0);
    for r in all {
        if r.status.is_final() {
            restore_finished(state, r);
            finished += 1;
        } else {
            resume(state, r).await;
            resumed += 1;
        }
    }
    forget_evicted(state).await;
    Ok((finished, resumed))
}

fn accept_of(r: &JobRecord) -> Accept {
    Accept {
        id: r.job.id,
        key: r.job.idempotency.clone(),
        created_at: r.job.created_at,
        owner: r.job.owner.clone(),
    }
}

fn restore_finished(state: &AppState, r: JobRecord) {
    let result = r
        .result
        .as_ref()
        .and_then(|b| std::str::from_utf8(b).ok())
        .map(Arc::<str>::from);
    let error = r
        .error
        .as_ref()
        .and_then(|b| serde_json::from_slice::<Problem>(b).ok());
    let at = r.finished_at.unwrap_or(r.job.created_at);
    state
        .jobs
        .store
        .restore_finished(accept_of(&r), r.status, at, result, error);
}

async fn resume(state: &Arc<AppState>, r: JobRecord) {
    let ctl = state.jobs.store.restore_active(accept_of(&r));
    let id = r.job.id;
    let st = state.clone();
    let kind = r.job.kind;
    let request = r.job.request;
    let prepared = state
        .pool
        .run(None, move || {
            let req = crate::api::routes::jobs::parse_request(kind, &request)?;
            crate::api::routes::jobs::prepare_job(&st, req)
        })
        .await;
    match prepared {
        Ok(Ok((work, _refs))) => {
            let failure = crate::api::routes::jobs::failure(state);
            state.jobs.run(id, ctl, work, failure);
        }
        Ok(Err(e)) => {
            tracing::warn!(job = %id, "a stored job is no longer valid: {}", e.problem.detail);
            end_with(state, id, *e.problem).await;
        }
        Err(e) => {
            end_with(state, id, *ApiError::internal(format!("{e:?}")).problem).await;
        }
    }
}

async fn end_with(state: &Arc<AppState>, id: uuid::Uuid, p: Problem) {
    state.jobs.store.finish(id, Err(p));
    if let (Some(d), Some((status, at, _, err))) = (
        state.catalog.durable.clone(),
        state.jobs.store.final_state(id),
    ) {
        let err = err.and_then(|p| serde_json::to_vec(&p).ok());
        let _ =
            tokio::task::spawn_blocking(move || d.finish_job(id, status, at, None, err.as_deref()))
                .await;
    }
}

/// Deletes the jobs the bounded job store dropped from the durable store.
pub async fn forget_evicted(state: &Arc<AppState>) {
    let ids = state.jobs.store.take_evicted();
    let Some(d) = state.catalog.durable.clone() else {
        return;
    };
    if ids.is_empty() {
        return;
    }
    match tokio::task::spawn_blocking(move || d.delete_jobs(&ids)).await {
        Ok(Ok(())) => {}
        Ok(Err(e)) => tracing::warn!(error = %e, "could not delete expired jobs from the store"),
        Err(e) => tracing::warn!(error = %e, "could not delete expired jobs from the store"),
    }
}
