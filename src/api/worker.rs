//! A worker of the shared job queue (ARCHITECTURE.md "Workers and work units"): claims one
//! work unit at a time from PostgreSQL under a lease, renews the lease while the unit runs on
//! the job pool (a renewal that finds the job cancelled, or the lease lost, stops the unit
//! through its cancel flag), writes the unit's result, and merges a job whose units are all
//! done. `roadlux serve` runs one in-process unless `--no-workers`; `roadlux worker` runs one
//! with no HTTP. A store that does not answer is retried with back-off; nothing is lost, since
//! a unit whose result was not written is claimed again when its lease ends.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::http::StatusCode;
use uuid::Uuid;

use crate::api::AppState;
use crate::api::durable::Recording;
use crate::api::error::{ApiError, Problem};
use crate::api::routes::jobs::parse_request;
use crate::api::units::{self, JobWork, UnitError};
use crate::jobs::{Ctl, JobStatus, PoolError};
use crate::persist::{Claim, SharedJobs, StoreError};

/// Options of the work units and their workers.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct WorkerConfig {
    /// `serve` only: API only, answer HTTP but claim no work units (needs ROADLUX_DATABASE_URL; run
    /// `roadlux worker` processes to do the work).
    #[arg(long, env = "ROADLUX_NO_WORKERS")]
    pub no_workers: bool,
    /// Lease of a claimed work unit, ms. The worker renews it every third of it (at least
    /// every 250 ms, which is also how soon it sees a cancel); a unit whose worker died is
    /// claimed again once its lease has run out.
    #[arg(long, env = "ROADLUX_LEASE_MS", default_value_t = 15_000)]
    pub lease_ms: u64,
    /// Combinations per work unit of an optimisation (whole geometry groups: all flux
    /// factors of a layout stay in one unit).
    #[arg(long, env = "ROADLUX_UNIT_COMBINATIONS", default_value_t = 256)]
    pub unit_combinations: u64,
    /// Claims of one work unit before its job fails with the unit's last reason.
    #[arg(long, env = "ROADLUX_UNIT_ATTEMPTS", default_value_t = 3)]
    pub unit_attempts: u32,
}

impl Default for WorkerConfig {
    fn default() -> Self {
        WorkerConfig {
            no_workers: false,
            lease_ms: 15_000,
            unit_combinations: 256,
            unit_attempts: 3,
        }
    }
}

impl WorkerConfig {
    pub fn check(&self) -> Result<(), String> {
        if !(200..=3_600_000).contains(&self.lease_ms) {
            return Err(format!(
                "ROADLUX_LEASE_MS must be 200 … 3600000 ms, got {}",
                self.lease_ms
            ));
        }
        if !(1..=100).contains(&self.unit_attempts) {
            return Err(format!(
                "ROADLUX_UNIT_ATTEMPTS must be 1 … 100, got {}",
                self.unit_attempts
            ));
        }
        if !(1..=units::MAX_UNIT_COMBINATIONS).contains(&self.unit_combinations) {
            return Err(format!(
                "ROADLUX_UNIT_COMBINATIONS must be 1 … {}, got {}",
                units::MAX_UNIT_COMBINATIONS,
                self.unit_combinations
            ));
        }
        Ok(())
    }

    pub fn lease(&self) -> Duration {
        Duration::from_millis(self.lease_ms)
    }

    /// How often a running unit's lease is renewed (and its job's cancel flag read).
    pub fn renew_every(&self) -> Duration {
        (self.lease() / 3).min(Duration::from_millis(250))
    }
}

/// `roadlux worker`: a worker with no HTTP.
#[derive(clap::Args, Clone, Debug)]
pub struct WorkerCommand {
    /// Log format: `text` (human) or `json` (one JSON object per line).
    #[arg(long, env = "ROADLUX_LOG_FORMAT", default_value = "text")]
    pub log_format: crate::config::LogFormat,
    #[command(flatten)]
    pub limits: crate::config::Limits,
    #[command(flatten)]
    pub store: crate::persist::StoreConfig,
    #[command(flatten)]
    pub units: WorkerConfig,
}

const BACKOFF_MIN: Duration = Duration::from_millis(250);
const BACKOFF_MAX: Duration = Duration::from_secs(5);
/// Wait between claims when no unit is claimable.
const IDLE: Duration = Duration::from_millis(100);
/// Prepared jobs kept by a worker (their parsed photometry and plan).
const CACHE: usize = 4;

/// One worker loop.
pub struct Worker {
    state: Arc<AppState>,
    shared: Arc<dyn SharedJobs>,
    cfg: WorkerConfig,
    id: String,
    stop: Arc<AtomicBool>,
    cache: Mutex<VecDeque<(Uuid, Arc<JobWork>)>>,
}

/// How preparing a claimed unit's job went.
enum Prep {
    Ready(Arc<JobWork>),
    /// The request is no longer valid (its upload was evicted): the job fails.
    Invalid(Box<Problem>),
    /// The store did not answer: the unit is given back.
    Store,
}

fn problem_bytes(p: &Problem) -> Vec<u8> {
    serde_json::to_vec(p).unwrap_or_default()
}

fn unit_failed(detail: String) -> Box<Problem> {
    ApiError::new(
        StatusCode::UNPROCESSABLE_ENTITY,
        "unit-failed",
        "A work unit of the job failed",
        detail,
    )
    .problem
}

impl Worker {
    pub fn new(
        state: Arc<AppState>,
        shared: Arc<dyn SharedJobs>,
        cfg: WorkerConfig,
        stop: Arc<AtomicBool>,
    ) -> Self {
        let host = std::env::var("HOSTNAME").unwrap_or_else(|_| "host".into());
        let id = format!("{host}-{}-{}", std::process::id(), Uuid::now_v7().simple());
        Worker {
            state,
            shared,
            cfg,
            id,
            stop,
            cache: Mutex::new(VecDeque::new()),
        }
    }

    /// Runs the loop on a thread of its own until `stop` is set.
    pub fn spawn(self) -> std::io::Result<std::thread::JoinHandle<()>> {
        std::thread::Builder::new()
            .name("roadlux-worker".into())
            .spawn(move || self.run())
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Claims and runs units until `stop` is set.
    pub fn run(&self) {
        tracing::info!(worker = %self.id, "worker started");
        let mut backoff = BACKOFF_MIN;
        while !self.stopped() {
            match self.shared.claim(&self.id, self.cfg.lease()) {
                Ok(Some(c)) => {
                    backoff = BACKOFF_MIN;
                    self.handle(c);
                }
                Ok(None) => std::thread::sleep(IDLE),
                Err(e) => {
                    tracing::warn!(error = %e, retry_in_ms = backoff.as_millis() as u64, "claiming a work unit");
                    std::thread::sleep(backoff);
                    backoff = (backoff * 2).min(BACKOFF_MAX);
                }
            }
        }
        tracing::info!(worker = %self.id, "worker stopped");
    }

    /// Retries a store write with back-off (about two minutes, or until stopped).
    fn retry<T>(&self, what: &str, f: impl Fn() -> Result<T, StoreError>) -> Option<T> {
        let mut wait = BACKOFF_MIN;
        let t0 = Instant::now();
        loop {
            match f() {
                Ok(v) => return Some(v),
                Err(e) if t0.elapsed() > Duration::from_secs(120) || self.stopped() => {
                    tracing::error!(error = %e, "{what}: giving up; the unit is claimed again after its lease");
                    return None;
                }
                Err(e) => {
                    tracing::warn!(error = %e, "{what}; retrying");
                    std::thread::sleep(wait);
                    wait = (wait * 2).min(BACKOFF_MAX);
                }
            }
        }
    }

    fn handle(&self, c: Claim) {
        if c.expired {
            tracing::info!(job = %c.job, unit = c.seq, attempt = c.attempts, "claimed a unit whose lease had expired");
        }
        if c.attempts > self.cfg.unit_attempts as i32 {
            let p = unit_failed(format!(
                "work unit {} was claimed {} times without finishing (its workers went away)",
                c.seq, c.attempts
            ));
            self.retry("failing a job", || {
                self.shared.fail_job(c.job, &problem_bytes(&p))
            });
            return;
        }
        let work = match self.prepare(&c) {
            Prep::Ready(w) => w,
            Prep::Invalid(p) => {
                self.retry("failing a job", || {
                    self.shared.fail_job(c.job, &problem_bytes(&p))
                });
                return;
            }
            Prep::Store => {
                self.give_back(&c, "the store did not answer while preparing the job");
                std::thread::sleep(BACKOFF_MIN);
                return;
            }
        };
        if c.merge {
            self.merge(&c, &work);
        } else {
            self.run_unit(&c, &work);
        }
    }

    /// Gives the unit back at once (not counted as a failure beyond its claim).
    fn give_back(&self, c: &Claim, why: &str) {
        let _ = self.shared.fail_unit(c, &self.id, why, i32::MAX, b"");
    }

    fn prepare(&self, c: &Claim) -> Prep {
        {
            let g = self.cache.lock().unwrap_or_else(|p| p.into_inner());
            if let Some((_, w)) = g.iter().find(|(id, _)| *id == c.job) {
                return Prep::Ready(w.clone());
            }
        }
        let st = &self.state;
        let rec = Recording::new(&st.catalog);
        let r = self.state.job_pool.install(|| {
            parse_request(c.kind, &c.request).and_then(|req| units::prepare(st, req, &rec))
        });
        if rec.store_failed() {
            return Prep::Store;
        }
        let work = match r {
            Ok(Ok(w)) => Arc::new(w),
            Ok(Err(e)) => return Prep::Invalid(e.problem),
            Err(_) => {
                return Prep::Invalid(unit_failed(
                    "preparing the job failed unexpectedly; this is a bug".into(),
                ));
            }
        };
        let mut g = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        g.push_back((c.job, work.clone()));
        if g.len() > CACHE {
            g.pop_front();
        }
        Prep::Ready(work)
    }

    /// Runs `f` on the job pool while a sidecar renews the lease; `ctl` is cancelled when the
    /// job is no longer active, the lease was lost, the run-time limit passed or the worker
    /// stops. Returns `f`'s value and whether the run-time limit stopped it.
    fn leased<T: Send>(
        &self,
        c: &Claim,
        ctl: &Ctl,
        f: impl FnOnce() -> T + Send,
    ) -> (Result<T, PoolError>, bool) {
        let timed_out = AtomicBool::new(false);
        let max = self.state.limits.job_max_runtime();
        // Dropping `done` wakes the renewer at once when the unit ends.
        let (done, wake) = std::sync::mpsc::channel::<()>();
        let timed = &timed_out;
        let out = std::thread::scope(|sc| {
            sc.spawn(move || {
                let t0 = Instant::now();
                while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                    wake.recv_timeout(self.cfg.renew_every())
                {
                    match self.shared.renew(c, &self.id, self.cfg.lease()) {
                        Ok(true) => {}
                        Ok(false) => ctl.cancel(),
                        Err(e) => tracing::warn!(error = %e, "renewing a lease"),
                    }
                    if t0.elapsed() > max {
                        timed.store(true, Ordering::Relaxed);
                        ctl.cancel();
                    }
                    if self.stopped() {
                        ctl.cancel();
                    }
                }
            });
            let r = self.state.job_pool.install(f);
            drop(done);
            r
        });
        (out, timed_out.load(Ordering::Relaxed))
    }

    fn run_unit(&self, c: &Claim, work: &JobWork) {
        let ctl = Ctl::new();
        let (out, timed_out) = self.leased(c, &ctl, || {
            units::run_unit(&self.state, work, c.range, &ctl)
        });
        match out {
            Ok(Ok(bytes)) => {
                let ok = self.retry("writing a unit's result", || {
                    self.shared.complete_unit(c, &self.id, &bytes)
                });
                if ok == Some(false) {
                    tracing::info!(job = %c.job, unit = c.seq, "the unit's lease was lost; its result was not kept");
                }
            }
            Ok(Err(UnitError::Cancelled)) if timed_out => {
                let p = ApiError::new(
                    StatusCode::UNPROCESSABLE_ENTITY,
                    "job-timeout",
                    "The job ran too long",
                    format!(
                        "a work unit did not finish within the job run-time limit of {} s and was stopped",
                        self.state.limits.job_max_runtime().as_secs_f64()
                    ),
                )
                .problem;
                self.retry("failing a job", || {
                    self.shared.fail_job(c.job, &problem_bytes(&p))
                });
            }
            Ok(Err(UnitError::Cancelled)) => {
                // The worker stops, the job was cancelled, or another worker holds the unit
                // now (then this gives nothing back).
                tracing::info!(job = %c.job, unit = c.seq, "stopped the unit: the job was cancelled, the lease lost or the worker stops");
                self.give_back(c, "stopped");
            }
            Ok(Err(UnitError::Failed(p))) => self.failed(c, &p.detail.clone(), &p),
            Err(e) => {
                let m = match e {
                    PoolError::Panicked(m) => m,
                    PoolError::Lost => "the pool dropped the unit".into(),
                };
                tracing::error!(job = %c.job, unit = c.seq, panic = %m, "a work unit panicked");
                let p = unit_failed(format!(
                    "work unit {} failed {} times: the calculation failed unexpectedly (a bug; please report the request)",
                    c.seq, self.cfg.unit_attempts
                ));
                self.failed(c, &m, &p);
            }
        }
    }

    fn failed(&self, c: &Claim, reason: &str, p: &Problem) {
        let max = self.cfg.unit_attempts as i32;
        let failed = self.retry("giving a failed unit back", || {
            self.shared
                .fail_unit(c, &self.id, reason, max, &problem_bytes(p))
        });
        if failed == Some(true) {
            tracing::warn!(job = %c.job, unit = c.seq, reason, "a unit failed too often; its job failed");
        }
    }

    fn merge(&self, c: &Claim, work: &JobWork) {
        let Some(results) = self.retry("reading the units' results", || {
            self.shared.unit_results(c.job)
        }) else {
            return;
        };
        let ctl = Ctl::new();
        let (out, _) = self.leased(c, &ctl, || units::merge(work, &results));
        let (status, result, error) = match out {
            Ok(Ok(r)) => (JobStatus::Done, Some(r), None),
            Ok(Err(p)) => (JobStatus::Failed, None, Some(problem_bytes(&p))),
            Err(_) => (
                JobStatus::Failed,
                None,
                Some(problem_bytes(&unit_failed(
                    "merging the units' results failed unexpectedly (a bug)".into(),
                ))),
            ),
        };
        self.retry("recording a job's end", || {
            self.shared.finish_merged(
                c,
                &self.id,
                status,
                result.as_deref().map(str::as_bytes),
                error.as_deref(),
            )
        });
        tracing::info!(job = %c.job, status = ?status, "job merged");
    }
}

/// Gives the active jobs that were recorded without work units (accepted by a roadlux from
/// before the shared queue) their units, so that workers run them; one that is no longer
/// valid fails with its problem. Blocking; returns how many were queued.
pub fn queue_unsplit(state: &Arc<AppState>, shared: &dyn SharedJobs) -> Result<usize, StoreError> {
    let mut n = 0;
    for (id, kind, request) in shared.jobs_without_units()? {
        let rec = Recording::new(&state.catalog);
        let r = state.job_pool.install(|| {
            parse_request(kind, &request).and_then(|req| units::prepare(state, req, &rec))
        });
        if rec.store_failed() {
            return Err(StoreError(
                "the store did not answer while preparing a job".into(),
            ));
        }
        match r {
            Ok(Ok(work)) => {
                shared.add_units(id, &units::split(&work, state.units.unit_combinations))?;
                n += 1;
            }
            Ok(Err(e)) => shared.fail_job(id, &problem_bytes(&e.problem))?,
            Err(_) => shared.fail_job(
                id,
                &problem_bytes(&unit_failed("preparing the job failed unexpectedly".into())),
            )?,
        }
    }
    Ok(n)
}
