//! The hand-off from tokio to a dedicated rayon pool. Heavy work never runs on tokio workers:
//! it is spawned on the pool, its result comes back over a oneshot, and the concurrency permit
//! travels *into* the job so it is released when the CPU work really ends, not when the
//! awaiting request goes away. Cancellation is a flag the engine checks inside its parallel loop.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use tokio::sync::{OwnedSemaphorePermit, oneshot};

/// Cancel flag and progress of one unit of work, shared between the request/job and the pool.
/// Progress is counted in work units (calculation points) against an expected total.
#[derive(Clone, Debug, Default)]
pub struct Ctl {
    cancel: Arc<AtomicBool>,
    done: Arc<AtomicUsize>,
    total: Arc<AtomicUsize>,
}

impl Ctl {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// The flag itself, for engine code that takes `&AtomicBool`.
    pub fn cancel_flag(&self) -> &AtomicBool {
        &self.cancel
    }

    /// The flag itself, for code that checks it on its own thread (`crate::cancel`).
    pub fn shared_flag(&self) -> Arc<AtomicBool> {
        self.cancel.clone()
    }

    /// The counter the engine increments once per unit done.
    pub fn done_counter(&self) -> &AtomicUsize {
        &self.done
    }

    /// Sets the expected number of units (0 = unknown).
    pub fn set_total(&self, n: usize) {
        self.total.store(n, Ordering::Relaxed);
    }

    /// Fraction done in 0..1; stays below 1 until the work has really finished, because the
    /// total is an estimate and the last step (building the result) is not counted.
    pub fn progress(&self) -> f64 {
        let total = self.total.load(Ordering::Relaxed);
        if total == 0 {
            return 0.0;
        }
        let done = self.done.load(Ordering::Relaxed);
        (done as f64 / total as f64).clamp(0.0, 0.99)
    }
}

/// Sets the cancel flag when dropped: a request future dropped by a timeout or a client that
/// went away stops its calculation this way.
pub struct CancelOnDrop(pub Ctl);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.cancel();
    }
}

/// What came back from the pool.
#[derive(Debug)]
pub enum PoolError {
    /// The work panicked; the message is logged, the service keeps running.
    Panicked(String),
    /// The pool dropped the work without an answer (only during shutdown).
    Lost,
}

pub struct Pool {
    pool: rayon::ThreadPool,
    busy: Arc<AtomicUsize>,
}

impl Pool {
    pub fn new(threads: usize, name: &str) -> Result<Self, String> {
        let name = name.to_string();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .thread_name(move |i| format!("{name}-{i}"))
            .build()
            .map_err(|e| format!("cannot start the calculation pool: {e}"))?;
        Ok(Pool {
            pool,
            busy: Arc::new(AtomicUsize::new(0)),
        })
    }

    /// Runs `f` on the pool from a plain (non-tokio) thread and waits for it: a worker's
    /// work unit. A panic comes back as [`PoolError::Panicked`].
    pub fn install<T, F>(&self, f: F) -> Result<T, PoolError>
    where
        T: Send,
        F: FnOnce() -> T + Send,
    {
        self.busy.fetch_add(1, Ordering::SeqCst);
        let out = self
            .pool
            .install(|| catch_unwind(AssertUnwindSafe(f)))
            .map_err(|p| {
                PoolError::Panicked(
                    p.downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| p.downcast_ref::<String>().cloned())
                        .unwrap_or_else(|| "unknown panic".into()),
                )
            });
        self.busy.fetch_sub(1, Ordering::SeqCst);
        out
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Units of work currently executing or waiting inside the pool.
    pub fn busy(&self) -> usize {
        self.busy.load(Ordering::SeqCst)
    }

    /// Runs `f` on the pool. `permit` is held until `f` returns. Parallel iterators inside `f`
    /// use this pool, because rayon runs nested work on the pool of the calling thread.
    pub async fn run<T, F>(
        &self,
        permit: Option<OwnedSemaphorePermit>,
        f: F,
    ) -> Result<T, PoolError>
    where
        T: Send + 'static,
        F: FnOnce() -> T + Send + 'static,
    {
        let (tx, rx) = oneshot::channel();
        let busy = self.busy.clone();
        busy.fetch_add(1, Ordering::SeqCst);
        self.pool.spawn(move || {
            let out = catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
                let msg = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                PoolError::Panicked(msg)
            });
            busy.fetch_sub(1, Ordering::SeqCst);
            // Release the slot before answering: a client that sends its next request as soon
            // as it has the answer must find the slot free (else a full-capacity client sees
            // spurious 503s).
            drop(permit);
            // The receiver may be gone (request timed out); the work is over either way.
            let _ = tx.send(out);
        });
        match rx.await {
            Ok(r) => r,
            Err(_) => Err(PoolError::Lost),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};
    use tokio::sync::Semaphore;

    #[tokio::test]
    async fn permit_is_released_when_work_ends_not_when_caller_leaves() {
        let pool = Arc::new(Pool::new(1, "test").unwrap());
        let sem = Arc::new(Semaphore::new(1));
        let permit = sem.clone().try_acquire_owned().unwrap();
        let ctl = Ctl::new();
        let c2 = ctl.clone();
        let p2 = pool.clone();
        let task = tokio::spawn(async move {
            p2.run(Some(permit), move || {
                while !c2.is_cancelled() {
                    std::thread::sleep(Duration::from_millis(1));
                }
            })
            .await
        });
        tokio::time::sleep(Duration::from_millis(50)).await;
        task.abort(); // the caller goes away ...
        tokio::time::sleep(Duration::from_millis(50)).await;
        // ... but the work still runs and still holds the permit.
        assert!(sem.clone().try_acquire_owned().is_err());
        assert_eq!(pool.busy(), 1);
        ctl.cancel();
        let t0 = Instant::now();
        while pool.busy() > 0 && t0.elapsed() < Duration::from_secs(2) {
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        assert_eq!(pool.busy(), 0);
        assert!(sem.try_acquire_owned().is_ok());
    }

    #[tokio::test]
    async fn panic_becomes_an_error() {
        let pool = Pool::new(1, "test").unwrap();
        let r: Result<(), _> = pool.run(None, || panic!("boom")).await;
        match r {
            Err(PoolError::Panicked(m)) => assert_eq!(m, "boom"),
            other => panic!("unexpected {other:?}"),
        }
        // The pool still works afterwards.
        assert_eq!(pool.run(None, || 2 + 2).await.unwrap(), 4);
    }

    #[test]
    fn cancel_on_drop_sets_the_flag() {
        let ctl = Ctl::new();
        {
            let _g = CancelOnDrop(ctl.clone());
        }
        assert!(ctl.is_cancelled());
    }
}

#[cfg(test)]
mod progress_tests {
    use super::*;

    #[test]
    fn progress_is_a_fraction_below_one() {
        let c = Ctl::new();
        assert_eq!(c.progress(), 0.0);
        c.set_total(200);
        c.done_counter().fetch_add(50, Ordering::Relaxed);
        assert_eq!(c.progress(), 0.25);
        c.done_counter().fetch_add(500, Ordering::Relaxed);
        assert_eq!(c.progress(), 0.99);
    }
}
