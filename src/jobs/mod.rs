//! Job layer: the rayon pool hand-off, permits, cancellation, the bounded job store.
//! Knows nothing of HTTP; `api` turns its outcomes into answers.

pub mod pool;
pub mod store;

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::Semaphore;
use uuid::Uuid;

pub use pool::{CancelOnDrop, Ctl, Pool, PoolError};
pub use store::{
    Accept, Counts, Final, JobStatus, JobStore, JobView, KeyMatch, Lookup, QueueFull, Refused,
    Weigh,
};

/// Where a job's start and end are recorded beyond this process (a durable store). Called on
/// a blocking thread; a failure is logged by the recorder, the job goes on.
pub trait Recorder<R, E>: Send + Sync {
    fn started(&self, id: Uuid);
    fn finished(&self, id: Uuid, state: Final<R, E>);
}

/// Why a job ended without its own result.
#[derive(Debug, Clone)]
pub enum JobFailure {
    /// Ran longer than the configured maximum run time.
    Timeout(Duration),
    /// The calculation panicked (a bug; logged).
    Panicked(String),
    /// The pool went away (shutdown).
    Lost,
}

/// How long a job over its run-time limit may take to hand back its partial result after
/// the cancel flag is set (the parallel loops check the flag per point or combination).
const TIMEOUT_GRACE: Duration = Duration::from_secs(5);

/// Background jobs: accepted into the store, run on the shared pool at most `concurrency` at
/// a time, each stopped after `max_runtime`.
pub struct Jobs<R, E> {
    pub store: Arc<JobStore<R, E>>,
    pool: Arc<Pool>,
    run_permits: Arc<Semaphore>,
    max_runtime: Duration,
    recorder: Option<Arc<dyn Recorder<R, E>>>,
}

/// Bounds of the job store.
#[derive(Clone, Copy, Debug)]
pub struct JobBounds {
    pub queue_len: usize,
    pub concurrency: usize,
    pub max_runtime: Duration,
    pub ttl: Duration,
    pub max_finished: usize,
    pub max_bytes: usize,
}

impl<R, E> Jobs<R, E>
where
    R: Clone + Weigh + Send + 'static,
    E: Clone + Weigh + Send + 'static,
{
    pub fn new(
        pool: Arc<Pool>,
        queue_len: usize,
        concurrency: usize,
        max_runtime: Duration,
        ttl: Duration,
        max_finished: usize,
    ) -> Self {
        let b = JobBounds {
            queue_len,
            concurrency,
            max_runtime,
            ttl,
            max_finished,
            max_bytes: usize::MAX,
        };
        Self::with_recorder(pool, b, None)
    }

    pub fn with_recorder(
        pool: Arc<Pool>,
        b: JobBounds,
        recorder: Option<Arc<dyn Recorder<R, E>>>,
    ) -> Self {
        Jobs {
            store: Arc::new(JobStore::with_bytes(
                b.queue_len,
                b.ttl,
                b.max_finished,
                b.max_bytes,
            )),
            pool,
            run_permits: Arc::new(Semaphore::new(b.concurrency.max(1))),
            max_runtime: b.max_runtime,
            recorder,
        }
    }

    /// Whether starts and ends are recorded durably.
    pub fn is_durable(&self) -> bool {
        self.recorder.is_some()
    }

    /// Cancels a job (see [`JobStore::cancel`]) and records its end.
    pub async fn cancel(&self, id: Uuid, reason: Option<E>) -> Lookup<JobView<R, E>> {
        let l = self.store.cancel(id, reason);
        if let Lookup::Found(_) = &l {
            record_end(&self.store, &self.recorder, id).await;
        }
        l
    }

    /// Accepts `work` as a job and returns its id at once. `work` runs on the pool and should
    /// poll `Ctl::is_cancelled` in its inner loop and count finished units on `Ctl::done_counter`.
    pub fn submit<F, M>(&self, work: F, failure: M) -> Result<Uuid, QueueFull>
    where
        F: FnOnce(&Ctl) -> Result<R, E> + Send + 'static,
        M: Fn(JobFailure) -> E + Send + Sync + 'static,
    {
        let (id, ctl) = self.store.submit()?;
        self.run(id, ctl, work, failure);
        Ok(id)
    }

    /// Runs the accepted job `id` (from [`JobStore::accept`] or `restore_active`).
    pub fn run<F, M>(&self, id: Uuid, ctl: Ctl, work: F, failure: M)
    where
        F: FnOnce(&Ctl) -> Result<R, E> + Send + 'static,
        M: Fn(JobFailure) -> E + Send + Sync + 'static,
    {
        let store = self.store.clone();
        let recorder = self.recorder.clone();
        let pool = self.pool.clone();
        let permits = self.run_permits.clone();
        let max_runtime = self.max_runtime;
        tokio::spawn(async move {
            let Ok(permit) = permits.acquire_owned().await else {
                store.finish(id, Err(failure(JobFailure::Lost)));
                return;
            };
            if !store.start(id) {
                return; // cancelled while queued
            }
            if let Some(r) = recorder.clone() {
                let _ = tokio::task::spawn_blocking(move || r.started(id)).await;
            }
            let c2 = ctl.clone();
            let mut run = std::pin::pin!(pool.run(Some(permit), move || work(&c2)));
            let outcome = match tokio::time::timeout(max_runtime, &mut run).await {
                Ok(Ok(r)) => r,
                Ok(Err(PoolError::Panicked(m))) => {
                    tracing::error!(job = %id, panic = %m, "job panicked");
                    Err(failure(JobFailure::Panicked(m)))
                }
                Ok(Err(PoolError::Lost)) => Err(failure(JobFailure::Lost)),
                Err(_) => {
                    // Over the run-time limit: the cancel flag reaches the parallel loop, and
                    // work that keeps what it has found (an optimisation's partial front,
                    // marked `partial`) returns it promptly; that is kept as the result.
                    // Anything else, or no answer within the grace period, is a timeout.
                    ctl.cancel();
                    match tokio::time::timeout(TIMEOUT_GRACE, run).await {
                        Ok(Ok(Ok(r))) => Ok(r),
                        _ => Err(failure(JobFailure::Timeout(max_runtime))),
                    }
                }
            };
            if recorder.is_some() && store.is_closed() {
                // Stopped by a shutdown: the durable store keeps the job queued or running,
                // so the next start runs it again.
                return;
            }
            store.finish(id, outcome);
            record_end(&store, &recorder, id).await;
        });
    }
}

async fn record_end<R, E>(
    store: &Arc<JobStore<R, E>>,
    recorder: &Option<Arc<dyn Recorder<R, E>>>,
    id: Uuid,
) where
    R: Clone + Weigh + Send + 'static,
    E: Clone + Weigh + Send + 'static,
{
    let (Some(r), Some(state)) = (recorder.clone(), store.final_state(id)) else {
        return;
    };
    let _ = tokio::task::spawn_blocking(move || r.finished(id, state)).await;
}
