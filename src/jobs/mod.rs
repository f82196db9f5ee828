//! Job layer: the rayon pool hand-off, permits, cancellation, the bounded job store.
//! Knows nothing of HTTP; `api` turns its outcomes into answers.

pub mod pool;
pub mod store;

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::Semaphore;
use uuid::Uuid;

pub use pool::{CancelOnDrop, Ctl, Pool, PoolError};
pub use store::{Counts, JobStatus, JobStore, JobView, Lookup, QueueFull};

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
}

impl<R, E> Jobs<R, E>
where
    R: Clone + Send + 'static,
    E: Clone + Send + 'static,
{
    pub fn new(
        pool: Arc<Pool>,
        queue_len: usize,
        concurrency: usize,
        max_runtime: Duration,
        ttl: Duration,
        max_finished: usize,
    ) -> Self {
        Jobs {
            store: Arc::new(JobStore::new(queue_len, ttl, max_finished)),
            pool,
            run_permits: Arc::new(Semaphore::new(concurrency.max(1))),
            max_runtime,
        }
    }

    /// Accepts `work` as a job and returns its id at once. `work` runs on the pool and should
    /// poll `Ctl::is_cancelled` in its inner loop and count finished units on `Ctl::done_counter`.
    pub fn submit<F, M>(&self, work: F, failure: M) -> Result<Uuid, QueueFull>
    where
        F: FnOnce(&Ctl) -> Result<R, E> + Send + 'static,
        M: Fn(JobFailure) -> E + Send + Sync + 'static,
    {
        let (id, ctl) = self.store.submit()?;
        let store = self.store.clone();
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
            store.finish(id, outcome);
        });
        Ok(id)
    }
}
