//! Liveness, readiness and metrics.

use std::sync::Arc;
use std::sync::atomic::Ordering;

use axum::Json;
use axum::extract::State;
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::AppState;

/// Liveness: the process answers.
#[derive(Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"status": "ok", "version": "0.1.0"}))]
pub struct Health {
    /// Always `ok`.
    pub status: String,
    /// Version of the roadlux binary.
    pub version: String,
}

/// Readiness: the process accepts work.
#[derive(Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"status": "ready", "pool_threads": 2, "jobs_active": 0, "job_queue_len": 64}))]
pub struct Readiness {
    /// `ready`, or `shutting-down` (then the status code is 503).
    pub status: String,
    /// Threads of the calculation pool.
    pub pool_threads: usize,
    /// Jobs queued or running.
    pub jobs_active: usize,
    /// Configured bound on queued + running jobs.
    pub job_queue_len: usize,
}

/// Liveness probe.
#[utoipa::path(get, path = "/healthz", tag = "system",
    responses((status = 200, description = "The process is alive", body = Health)))]
pub async fn healthz() -> Json<Health> {
    Json(Health {
        status: "ok".into(),
        version: env!("CARGO_PKG_VERSION").into(),
    })
}

/// Readiness probe: 503 once shutdown has begun or when the store does not answer.
#[utoipa::path(get, path = "/readyz", tag = "system",
    responses(
        (status = 200, description = "Accepting work", body = Readiness),
        (status = 503, description = "Shutting down (Readiness), or the store does not answer (problem+json `store-unavailable`)", body = Readiness)))]
pub async fn readyz(State(s): State<Arc<AppState>>) -> Response {
    let c = s.jobs.store.counts();
    if let Some(d) = s.catalog.durable.clone() {
        let name = d.name();
        let ping = tokio::task::spawn_blocking(move || d.ping()).await;
        if !matches!(ping, Ok(Ok(()))) {
            let mut e = crate::api::routes::jobs::store_unavailable();
            e.problem.detail =
                format!("the {name} store does not answer; no work is accepted until it does");
            return e.into_response();
        }
    }
    let ready = s.ready.load(Ordering::SeqCst);
    let body = Readiness {
        status: if ready { "ready" } else { "shutting-down" }.into(),
        pool_threads: s.pool.threads(),
        jobs_active: c.queued + c.running,
        job_queue_len: s.limits.job_queue_len,
    };
    let code = if ready {
        StatusCode::OK
    } else {
        StatusCode::SERVICE_UNAVAILABLE
    };
    (code, Json(body)).into_response()
}

/// Prometheus metrics (text exposition format 0.0.4).
#[utoipa::path(get, path = "/metrics", tag = "system",
    responses((status = 200, description = "Prometheus text: roadlux_http_requests_total{route,method,status}, \
roadlux_http_request_duration_seconds (histogram by route), roadlux_evaluations_total{outcome}, \
roadlux_jobs{status}, roadlux_pool_busy, roadlux_rejected_busy_total, roadlux_store_entries{store}, roadlux_store_bytes{store}; \
with the shared PostgreSQL queue also roadlux_units{status} (queue depth), roadlux_units_claimed_total, roadlux_unit_lease_expiries_total",
        content_type = "text/plain; version=0.0.4", body = String)))]
pub async fn metrics(State(s): State<Arc<AppState>>) -> Response {
    let mut gauges = s.gauges();
    let mut units = None;
    if let Some(sh) = s.shared.clone() {
        // the shared store holds the jobs: their counts come from it, as on every replica
        match tokio::task::spawn_blocking(move || {
            Ok::<_, crate::persist::StoreError>((sh.unit_stats()?, sh.job_counts()?))
        })
        .await
        {
            Ok(Ok((u, c))) => {
                units = Some(u);
                gauges.queued = c.queued as u64;
                gauges.running = c.running as u64;
                gauges.done = c.done as u64;
                gauges.failed = c.failed as u64;
                gauges.cancelled = c.cancelled as u64;
            }
            _ => tracing::warn!("the shared store did not answer the unit and job counts"),
        }
    }
    let mut text = s.metrics.render(&gauges);
    if let Some(u) = units {
        text.push_str(&crate::api::metrics::render_units(&u));
    }
    crate::api::metrics::render_limits(&mut text, &s.limits);
    (
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        text,
    )
        .into_response()
}
