//! POST /v1/jobs/optimise and POST /v1/jobs/batch: background jobs of the other two kinds
//! (POST /v1/jobs evaluates one scheme). Both answer like POST /v1/jobs: 202 with
//! `Location: /v1/jobs/{id}`; GET and DELETE /v1/jobs/{id} serve all kinds.

use std::sync::Arc;

use axum::extract::State;
use axum::response::Response;

use crate::api::dto::jobs::JobAccepted;
use crate::api::dto::optimise::{BatchRequest, OptimiseRequest};
use crate::api::error::{ApiError, Problem};
use crate::api::extract::ApiJson;
use crate::api::optimise_service::{prepare_batch, prepare_optimise, run_batch, run_optimise};
use crate::api::routes::evaluate::busy;
use crate::api::routes::jobs::enqueue;
use crate::api::{AppState, JobResult};

/// A job's result as JSON, or its problem: 422 when the result would hold a non-finite
/// number (never stored as `null`), 500 when it cannot be serialised.
// The error is stored as the job's problem document; its size does not matter here.
#[allow(clippy::result_large_err)]
pub(crate) fn to_json<T: serde::Serialize>(v: &T) -> Result<JobResult, Problem> {
    crate::api::finite::check(v).map_err(|n| *crate::api::finite::problem(&n).problem)?;
    serde_json::to_value(v)
        .map(Arc::new)
        .map_err(|e| *ApiError::internal(format!("could not serialise the result: {e}")).problem)
}

/// Submit an optimisation: the widest spacing / cheapest layout that passes.
///
/// A base scheme plus lists or ranges of mounting height, overhang or row position, tilt,
/// photometry candidates, flux factor and arrangement, and a spacing (fixed, list/range, or
/// `max`: per combination the largest passing spacing of a sweep + refinement). Every layout is
/// scored with a grid-free evaluation whose figures are bit-identical to the full one; the
/// top-K by `rank_by` and the Pareto front over `pareto` are re-verified by a full evaluation
/// and returned with their compliance checks and margins.
///
/// Validated before it is accepted (422 with JSON paths). At most 1 000 000 combinations per job
/// (`ROADLUX_MAX_OPTIMISE_COMBINATIONS`): above it 422 `too-many-combinations` naming `vary`
/// (or `spacing.max` when the spacing samples multiply it past 20 000 000 layouts). Progress =
/// combinations done / total. DELETE /v1/jobs/{id} stops the calculation within milliseconds; the
/// job is then `cancelled` and its `result` (once the pool has stopped, `partial: true`) holds
/// the options found so far. Queue and run-time limits as for POST /v1/jobs.
#[utoipa::path(post, path = "/v1/jobs/optimise", tag = "jobs",
    request_body = OptimiseRequest,
    responses(
        (status = 202, description = "Accepted", body = JobAccepted,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, or more combinations than allowed", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Job queue full; retry after Retry-After seconds", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Shutting down, or validation slots busy", body = Problem, content_type = "application/problem+json")))]
pub async fn submit_optimise(
    State(s): State<Arc<AppState>>,
    ApiJson(req): ApiJson<OptimiseRequest>,
) -> Result<Response, ApiError> {
    let Ok(permit) = s.eval_permits.clone().try_acquire_owned() else {
        s.metrics.record_busy_rejection();
        return Err(busy());
    };
    let st = s.clone();
    let plan = s
        .pool
        .run(Some(permit), move || {
            prepare_optimise(&req, &st.catalog, &st.limits)
        })
        .await
        .map_err(|e| ApiError::internal(format!("validation failed unexpectedly: {e:?}")))??;
    // The error is stored as the job's problem document; its size does not matter here.
    #[allow(clippy::result_large_err)]
    let work = move |ctl: &crate::jobs::Ctl| -> Result<JobResult, Problem> {
        to_json(&run_optimise(&plan, ctl))
    };
    enqueue(&s, work)
}

/// Submit a batch: many schemes (e.g. every street of a district) in one job.
///
/// `items[i]` is `{"kind": "evaluate", "scheme": {...}}` (as POST /v1/evaluate; grids only when
/// `include_grids` is true) or `{"kind": "optimise", "optimise": {...}}` (as POST
/// /v1/jobs/optimise). Each item is validated on its own: a malformed item gets a problem with
/// paths `items[i]…` in its place of the result, the others run. At most 1 000 items
/// (`ROADLUX_MAX_BATCH_ITEMS`) and 1 000 000 optimisation combinations together
/// (`ROADLUX_MAX_OPTIMISE_COMBINATIONS`), else 422 naming `items`. Progress = items done / items.
/// GET /v1/jobs/{id}?offset=&limit= pages the items of the result.
#[utoipa::path(post, path = "/v1/jobs/batch", tag = "jobs",
    request_body = BatchRequest,
    responses(
        (status = 202, description = "Accepted", body = JobAccepted,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "No items, too many items or combinations", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Job queue full; retry after Retry-After seconds", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Shutting down, or validation slots busy", body = Problem, content_type = "application/problem+json")))]
pub async fn submit_batch(
    State(s): State<Arc<AppState>>,
    ApiJson(req): ApiJson<BatchRequest>,
) -> Result<Response, ApiError> {
    let Ok(permit) = s.eval_permits.clone().try_acquire_owned() else {
        s.metrics.record_busy_rejection();
        return Err(busy());
    };
    let st = s.clone();
    let batch = s
        .pool
        .run(Some(permit), move || {
            prepare_batch(&req, &st.catalog, &st.limits)
        })
        .await
        .map_err(|e| ApiError::internal(format!("validation failed unexpectedly: {e:?}")))??;
    #[allow(clippy::result_large_err)]
    let work = move |ctl: &crate::jobs::Ctl| -> Result<JobResult, Problem> {
        to_json(&run_batch(&batch, ctl))
    };
    enqueue(&s, work)
}
