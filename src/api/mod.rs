//! HTTP boundary: routes, DTOs (serde + utoipa), problem+json errors, OpenAPI. Only this module
//! knows HTTP/JSON; it converts to and from the engine types and hands calculations to `jobs`.

pub mod access_log;
pub mod auth;
pub mod cli;
pub mod connections;
pub mod dto;
pub mod durable;
pub mod error;
pub mod extract;
pub mod finite;
pub mod hygiene;
pub mod inline_cache;
pub mod metrics;
pub mod middleware;
pub mod openapi;
pub mod optimise_service;
pub mod pictures;
pub mod playground;
pub mod routes;
pub mod service;
pub mod store;
pub mod units;
pub mod worker;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use axum::Router;
use tokio::sync::Semaphore;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;
use utoipa_swagger_ui::SwaggerUi;

use crate::config::Limits;
use crate::jobs::{Jobs, Pool};
use error::Problem;
use metrics::{JobGauges, Metrics};
use service::Catalog;

/// A finished job's result: the response serialised as JSON text (compact, counted in bytes
/// against the job store's budget, written as is to the durable store), shared between GETs.
pub type JobResult = Arc<str>;

/// Everything the handlers share.
pub struct AppState {
    pub limits: Limits,
    pub metrics: Metrics,
    /// Pool for synchronous work; background jobs run on their own pool inside `jobs`.
    pub pool: Arc<Pool>,
    pub job_pool: Arc<Pool>,
    /// Permits for synchronous evaluations; each permit moves into its pool job.
    pub eval_permits: Arc<Semaphore>,
    pub jobs: Jobs<JobResult, Problem>,
    /// Uploaded photometry and r-tables.
    pub catalog: Catalog,
    /// False once shutdown has begun (readyz answers 503).
    pub ready: AtomicBool,
    /// Host names answered (None = every host); see [`hygiene::check_host`].
    pub allowed_hosts: Option<Vec<String>>,
    /// The shared job queue (PostgreSQL): jobs are split into work units that any worker
    /// claims, and their state is read from the store (see [`units`], [`worker`]).
    pub shared: Option<Arc<dyn crate::persist::SharedJobs>>,
    /// Work-unit options (unit size at submission; lease and attempts of workers).
    pub units: worker::WorkerConfig,
    /// API tokens (None = authentication off); see [`auth::require_token`].
    pub tokens: Option<auth::ApiTokens>,
    /// Open and refused connections (the accept loop counts them).
    pub connections: Arc<connections::ConnectionStats>,
}

impl AppState {
    pub fn new(limits: Limits) -> Result<Self, String> {
        Self::with_store(limits, None)
    }

    /// The state over a durable store (`None`: in memory only).
    pub fn with_store(
        limits: Limits,
        durable: Option<Arc<dyn crate::persist::Durable>>,
    ) -> Result<Self, String> {
        limits.check()?;
        let pool = Arc::new(Pool::new(limits.worker_threads(), "roadlux-sync")?);
        let job_pool = Arc::new(Pool::new(limits.job_worker_threads(), "roadlux-job")?);
        let bounds = crate::jobs::JobBounds {
            queue_len: limits.job_queue_len,
            concurrency: limits.job_concurrency,
            max_runtime: limits.job_max_runtime(),
            ttl: limits.job_ttl(),
            max_finished: limits.job_store_max,
            max_bytes: limits.job_store_bytes,
        };
        let recorder = durable.clone().map(|d| {
            Arc::new(durable::DurableRecorder(d))
                as Arc<dyn crate::jobs::Recorder<JobResult, Problem>>
        });
        let jobs = Jobs::with_recorder(job_pool.clone(), bounds, recorder);
        let mut catalog = Catalog::new(&limits);
        catalog.durable = durable;
        Ok(AppState {
            eval_permits: Arc::new(Semaphore::new(limits.max_concurrent_evaluations)),
            metrics: Metrics::default(),
            catalog,
            pool,
            job_pool,
            jobs,
            ready: AtomicBool::new(true),
            allowed_hosts: None,
            shared: None,
            units: worker::WorkerConfig::default(),
            connections: Arc::default(),
            tokens: None,
            limits,
        })
    }

    pub fn gauges(&self) -> JobGauges {
        use std::sync::atomic::Ordering::Relaxed;
        let c = self.jobs.store.counts();
        JobGauges {
            queued: c.queued as u64,
            running: c.running as u64,
            done: c.done as u64,
            failed: c.failed as u64,
            cancelled: c.cancelled as u64,
            pool_busy_sync: self.pool.busy() as u64,
            pool_busy_jobs: self.job_pool.busy() as u64,
            photometry_entries: self.catalog.photometry.len() as u64,
            photometry_bytes: self.catalog.photometry.bytes() as u64,
            photometry_budget_bytes: self.catalog.photometry.max_bytes() as u64,
            surface_entries: self.catalog.surfaces.len() as u64,
            job_result_bytes: self.jobs.store.bytes() as u64,
            surface_bytes: self.catalog.surfaces.bytes() as u64,
            surface_budget_bytes: self.catalog.surfaces.max_bytes() as u64,
            connections_open: self.connections.open.load(Relaxed),
            connections_refused: self.connections.refused.load(Relaxed),
            connections_max: self.connections.max.load(Relaxed),
            inline_photometry: self.catalog.inline.stats(),
        }
    }
}

/// All documented routes, with their OpenAPI description.
fn api_router() -> OpenApiRouter<Arc<AppState>> {
    OpenApiRouter::with_openapi(openapi::base())
        .routes(routes!(routes::system::healthz))
        .routes(routes!(routes::system::readyz))
        .routes(routes!(routes::system::metrics))
        .routes(routes!(routes::photometry::upload))
        .routes(routes!(routes::photometry::get_one))
        .routes(routes!(routes::surfaces::list, routes::surfaces::upload))
        .routes(routes!(routes::surfaces::get_one))
        .routes(routes!(routes::fit::submit_fit))
        .routes(routes!(routes::fit::download_csv))
        .routes(routes!(routes::fit::download_radiance))
        .routes(routes!(routes::evaluate::evaluate))
        .routes(routes!(routes::export::radiance))
        .routes(routes!(routes::jobs::submit))
        .routes(routes!(routes::optimise::submit_optimise))
        .routes(routes!(routes::optimise::submit_batch))
        .routes(routes!(routes::jobs::get_one, routes::jobs::cancel))
        .routes(routes!(routes::classes::list))
        .routes(routes!(routes::classes::get_one))
        .merge(routes::pictures::router())
}

/// The OpenAPI document (also committed as openapi/openapi.json).
pub fn openapi() -> utoipa::openapi::OpenApi {
    let mut doc = api_router().split_for_parts().1;
    openapi::add_layer_responses(&mut doc);
    doc
}

/// The complete router (API + /openapi.json + /docs + the playground page at /), without the outer layers.
pub fn router(state: Arc<AppState>) -> Router {
    let (r, mut doc) = api_router().split_for_parts();
    openapi::add_layer_responses(&mut doc);
    r.merge(SwaggerUi::new("/docs").url("/openapi.json", doc))
        .merge(playground::router())
        .with_state(state)
}
