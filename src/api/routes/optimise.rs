//! POST /v1/jobs/optimise and POST /v1/jobs/batch: background jobs of the other two kinds
//! (POST /v1/jobs evaluates one scheme). Both answer like POST /v1/jobs: 202 with
//! `Location: /v1/jobs/{id}`; GET and DELETE /v1/jobs/{id} serve all kinds.

use std::sync::Arc;

use axum::Extension;
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::Response;

use crate::api::AppState;
use crate::api::auth::Owner;
use crate::api::dto::jobs::JobAccepted;
use crate::api::dto::optimise::{BatchRequest, OptimiseRequest};
use crate::api::error::{ApiError, Problem};
use crate::api::extract::ApiJson;
use crate::api::routes::jobs::submit_kind;
use crate::persist::JobKind;
use serde_json::value::RawValue;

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
/// the options found so far. Queue and run-time limits, durability and `Idempotency-Key` as for
/// POST /v1/jobs.
#[utoipa::path(post, path = "/v1/jobs/optimise", tag = "jobs",
    params(("Idempotency-Key" = Option<String>, Header, description = "Makes retries safe: the same key and request give the same job. 1–255 visible ASCII characters (422 otherwise)", pattern = r"^[!-~]{1,255}$")),
    request_body = OptimiseRequest,
    responses(
        (status = 202, description = "Accepted", body = JobAccepted,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, or more combinations than allowed", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Job queue full; retry after Retry-After seconds", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Shutting down, validation slots busy, or the store unavailable", body = Problem, content_type = "application/problem+json")))]
pub async fn submit_optimise(
    State(s): State<Arc<AppState>>,
    Extension(owner): Extension<Owner>,
    headers: HeaderMap,
    ApiJson(body): ApiJson<Box<RawValue>>,
) -> Result<Response, ApiError> {
    submit_kind(s, JobKind::Optimise, owner, &headers, body).await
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
    params(("Idempotency-Key" = Option<String>, Header, description = "Makes retries safe: the same key and request give the same job. 1–255 visible ASCII characters (422 otherwise)", pattern = r"^[!-~]{1,255}$")),
    request_body = BatchRequest,
    responses(
        (status = 202, description = "Accepted", body = JobAccepted,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "No items, too many items or combinations", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Job queue full; retry after Retry-After seconds", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Shutting down, validation slots busy, or the store unavailable", body = Problem, content_type = "application/problem+json")))]
pub async fn submit_batch(
    State(s): State<Arc<AppState>>,
    Extension(owner): Extension<Owner>,
    headers: HeaderMap,
    ApiJson(body): ApiJson<Box<RawValue>>,
) -> Result<Response, ApiError> {
    submit_kind(s, JobKind::Batch, owner, &headers, body).await
}
