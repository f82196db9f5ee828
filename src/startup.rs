//! Builds the application (state + router + layers), binds, serves, shuts down gracefully.

use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::http::StatusCode;
use tokio::net::TcpListener;
use tower_http::request_id::{PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::timeout::TimeoutLayer;

use crate::api::error::ApiError;
use crate::api::extract::BodyLimit;
use crate::api::{self, AppState};
use crate::config::{Limits, ServeConfig};
use crate::telemetry::{MakeRequestUuidV7, REQUEST_ID_HEADER};

/// The router with every layer, ready to serve.
pub fn app(state: Arc<AppState>) -> Router {
    let limits = &state.limits;
    api::router(state.clone())
        .route_layer(axum::middleware::from_fn(api::middleware::label_route))
        .layer(DefaultBodyLimit::max(limits.max_body_bytes))
        .layer(axum::Extension(BodyLimit(limits.max_body_bytes)))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::REQUEST_TIMEOUT,
            limits.request_timeout(),
        ))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            api::auth::require_token,
        ))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            api::hygiene::check_host,
        ))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            api::middleware::finish,
        ))
        .layer(axum::middleware::from_fn(api::hygiene::security_headers))
        .layer(PropagateRequestIdLayer::new(REQUEST_ID_HEADER))
        .layer(SetRequestIdLayer::new(REQUEST_ID_HEADER, MakeRequestUuidV7))
        .layer(axum::middleware::from_fn(api::hygiene::sanitise_request_id))
}

/// Serves on `listener` until `shutdown` resolves, then stops accepting, cancels every queued
/// and running job (marking it cancelled), gives connections and the pool up to the policy's
/// grace period together, and closes what is left.
pub async fn serve(
    listener: TcpListener,
    state: Arc<AppState>,
    shutdown: impl Future<Output = ()> + Send + 'static,
    policy: api::connections::ConnectionPolicy,
) -> std::io::Result<()> {
    let sweeper = {
        let s = state.clone();
        tokio::spawn(async move {
            let mut tick = tokio::time::interval(Duration::from_secs(5));
            loop {
                tick.tick().await;
                s.jobs.store.sweep();
                api::durable::forget_evicted(&s).await;
                forget_shared(&s).await;
            }
        })
    };
    let st = state.clone();
    let signalled = Arc::new(std::sync::OnceLock::new());
    let at = signalled.clone();
    let stopping = async move {
        shutdown.await;
        let _ = at.set(Instant::now());
        begin_shutdown(&st);
    };
    api::connections::serve(
        listener,
        app(state.clone()),
        policy,
        state.connections.clone(),
        stopping,
    )
    .await;
    sweeper.abort();
    begin_shutdown(&state);
    // One grace period from the signal for connections and the pool together.
    let t0 = *signalled.get_or_init(Instant::now);
    while state.pool.busy() > 0 && t0.elapsed() < policy.grace {
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    tracing::info!(still_running = state.pool.busy(), "shut down");
    Ok(())
}

/// Deletes shared jobs that finished longer than the TTL and the "gone" hour ago.
async fn forget_shared(s: &Arc<AppState>) {
    let Some(sh) = s.shared.clone() else { return };
    let before = std::time::SystemTime::now() - s.limits.job_ttl() - Duration::from_secs(3600);
    if let Ok(Err(e)) = tokio::task::spawn_blocking(move || sh.forget_finished(before)).await {
        tracing::warn!(error = %e, "could not delete expired jobs from the shared store");
    }
}

fn begin_shutdown(state: &AppState) {
    if state.ready.swap(false, Ordering::SeqCst) {
        let reason = ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "shutdown",
            "The service shut down",
            "the service shut down before this job finished; submit it again",
        )
        .problem;
        if state.jobs.is_durable() {
            // The store keeps them queued or running: the next start runs them again.
            let n = state.jobs.store.close_for_restart();
            tracing::info!(
                stopped_jobs = n,
                "shutdown: no longer accepting work; unfinished jobs resume at the next start"
            );
        } else {
            let n = state.jobs.store.close(*reason);
            tracing::info!(cancelled_jobs = n, "shutdown: no longer accepting work");
        }
    }
}

/// SIGINT or SIGTERM. The handlers are installed by this call, not when the future is first
/// polled (axum polls it on a task of its own, possibly after the first requests), so a signal
/// that comes right after the listening line already shuts down gracefully.
pub fn shutdown_signal() -> impl Future<Output = ()> + Send + 'static {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        let term = signal(SignalKind::terminate()).ok();
        let int = signal(SignalKind::interrupt()).ok();
        async move {
            let wait = |s: Option<tokio::signal::unix::Signal>| async move {
                match s {
                    Some(mut s) => {
                        s.recv().await;
                    }
                    None => std::future::pending::<()>().await,
                }
            };
            tokio::select! {
                _ = wait(term) => {},
                _ = wait(int) => {},
            }
        }
    }
    #[cfg(not(unix))]
    async {
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// Binds `addr`, prints the actual address (port 0 picks one) on stdout, serves until a signal.
pub async fn run(config: ServeConfig) -> Result<(), String> {
    // Bad limits are refused before the store is opened (or a data directory made).
    config.limits.check()?;
    config.workers.check()?;
    config.connections.check()?;
    let tokens = config.auth.tokens()?;
    // Opening may block on the network (PostgreSQL): off the runtime's threads.
    let store = config.store.clone();
    let (durable, shared) = tokio::task::spawn_blocking(move || store.open_shared())
        .await
        .map_err(|e| e.to_string())??;
    if config.workers.no_workers && shared.is_none() {
        return Err(
            "--no-workers (ROADLUX_NO_WORKERS) needs the shared PostgreSQL store \
                    (ROADLUX_DATABASE_URL): with SQLite or memory, this process is the only one \
                    that can run its jobs"
                .into(),
        );
    }
    let mut state = AppState::with_store(config.limits.clone(), durable)?;
    state.allowed_hosts = config.host_allow_list();
    state.shared = shared.clone();
    state.units = config.workers.clone();
    warn_if_open(config.addr, tokens.is_some());
    state.tokens = tokens;
    let state = Arc::new(state);
    // With the shared queue the store is the job state: nothing to restore, workers resume.
    let (finished, resumed) = match shared.clone() {
        Some(sh) => {
            let st = state.clone();
            let n = tokio::task::spawn_blocking(move || api::worker::queue_unsplit(&st, &*sh))
                .await
                .map_err(|e| e.to_string())?
                .map_err(|e| format!("cannot queue the stored jobs: {e}"))?;
            (0, n)
        }
        None => api::durable::recover(&state).await?,
    };
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let worker = match (&shared, config.workers.no_workers) {
        (Some(sh), false) => Some(
            api::worker::Worker::new(
                state.clone(),
                sh.clone(),
                config.workers.clone(),
                stop.clone(),
            )
            .spawn()
            .map_err(|e| format!("cannot start the worker: {e}"))?,
        ),
        _ => None,
    };
    tracing::info!(
        store = state.catalog.durable.as_ref().map_or("memory", |d| d.name()),
        data_dir = %config.store.data_dir.display(),
        finished_jobs = finished,
        resumed_jobs = resumed,
        "store opened"
    );
    let listener = TcpListener::bind(config.addr)
        .await
        .map_err(|e| format!("cannot listen on {}: {e}", config.addr))?;
    let local: SocketAddr = listener.local_addr().map_err(|e| e.to_string())?;
    let shutdown = shutdown_signal();
    // Tests and scripts read this line to learn the port.
    println!(
        "{}",
        crate::telemetry::listening_line(config.log_format, &format!("http://{local}"))
    );
    tracing::info!(
        addr = %local,
        workers = state.pool.threads(),
        job_workers = state.job_pool.threads(),
        "listening"
    );
    let r = serve(listener, state, shutdown, config.connections.policy())
        .await
        .map_err(|e| e.to_string());
    stop_worker(&stop, worker).await;
    r
}

/// Stops a worker thread (it gives its unit back) and waits for it.
async fn stop_worker(
    stop: &std::sync::atomic::AtomicBool,
    worker: Option<std::thread::JoinHandle<()>>,
) {
    stop.store(true, Ordering::SeqCst);
    if let Some(w) = worker {
        let _ = tokio::task::spawn_blocking(move || w.join()).await;
    }
}

/// `roadlux worker`: claims and runs work units of the shared queue until SIGTERM or SIGINT;
/// no HTTP. Prints `worker ready` on stdout once the store is open.
pub async fn run_worker(cmd: api::worker::WorkerCommand) -> Result<(), String> {
    cmd.limits.check()?;
    cmd.units.check()?;
    let store = cmd.store.clone();
    let (durable, shared) = tokio::task::spawn_blocking(move || store.open_shared())
        .await
        .map_err(|e| e.to_string())??;
    let Some(shared) = shared else {
        return Err(
            "roadlux worker needs the shared PostgreSQL store: set ROADLUX_DATABASE_URL".into(),
        );
    };
    let mut state = AppState::with_store(cmd.limits.clone(), durable)?;
    state.shared = Some(shared.clone());
    state.units = cmd.units.clone();
    let state = Arc::new(state);
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let shutdown = shutdown_signal();
    let w = api::worker::Worker::new(state, shared, cmd.units.clone(), stop.clone())
        .spawn()
        .map_err(|e| format!("cannot start the worker: {e}"))?;
    println!("worker ready");
    shutdown.await;
    tracing::info!("worker: stopping after giving back its unit");
    stop_worker(&stop, Some(w)).await;
    Ok(())
}

/// A warning when the port may be reachable from other machines and anyone reaching it may
/// use every /v1 route.
fn warn_if_open(addr: SocketAddr, has_tokens: bool) {
    if !has_tokens && !addr.ip().is_loopback() {
        tracing::warn!(
            addr = %addr,
            "listening on a non-loopback address without API tokens: anyone who reaches the \
             port can upload, start and cancel jobs; set ROADLUX_API_TOKENS or ROADLUX_API_TOKENS_FILE"
        );
    }
}

/// Limits as configured, for the CLI (no server).
pub fn cli_limits() -> Limits {
    Limits::default()
}
