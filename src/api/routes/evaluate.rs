//! POST /v1/evaluate: one scheme, answered synchronously within the request time limit.

use std::sync::Arc;

use axum::extract::{Query, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

use crate::api::AppState;
use crate::api::dto::result::EvaluationResult;
use crate::api::dto::scheme::{IncludePart, SchemeRequest};
use crate::api::error::{ApiError, FieldError, Problem};
use crate::api::extract::ApiJson;
use crate::api::finite;
use crate::api::metrics::EvalOutcome;
use crate::api::service::{self, EvalFailure};
use crate::jobs::{CancelOnDrop, Ctl, PoolError};

/// Query parameters of POST /v1/evaluate.
#[derive(Debug, serde::Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct EvaluateQuery {
    /// The bulky parts of the result to include, comma-separated: `grids`, `ti_positions`
    /// (`include=` with nothing gives the figures only). Replaces the body's `include`;
    /// default: both.
    pub include: Option<String>,
}

/// The parts named by the query parameter `include` (422 `query.include` for another name).
fn include_parts(q: &str) -> Result<Vec<IncludePart>, ApiError> {
    let mut parts = Vec::new();
    for name in q.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        let Some(p) = IncludePart::parse(name) else {
            return Err(ApiError::invalid(
                "The request is not valid",
                vec![FieldError::new(
                    "query.include",
                    format!("unknown part `{name}`: expected `grids` or `ti_positions`"),
                )],
            ));
        };
        parts.push(p);
    }
    Ok(parts)
}

/// Evaluate one scheme and return the result.
///
/// Bounded: the body (4 MiB), the calculation points (200 000) and luminaires in reach (2 000)
/// are checked before any work, and the request is cancelled after 10 s (408); larger
/// calculations belong in POST /v1/jobs. At most 16 evaluations run or wait at once; beyond
/// that the answer is 503 with Retry-After. All limits are configurable. `include` (query or
/// body) leaves out the grids and the TI positions when the figures are enough.
#[utoipa::path(post, path = "/v1/evaluate", tag = "evaluate", params(EvaluateQuery),
    request_body = SchemeRequest,
    responses(
        (status = 200, description = "Result", body = EvaluationResult),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Over the time limit (the calculation is stopped)", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scheme or query parameter (`query.include`); `errors` gives the JSON path of each bad field", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "All evaluation slots busy; retry after Retry-After seconds", body = Problem, content_type = "application/problem+json")))]
pub async fn evaluate(
    State(s): State<Arc<AppState>>,
    Query(q): Query<EvaluateQuery>,
    ApiJson(mut req): ApiJson<SchemeRequest>,
) -> Result<Response, ApiError> {
    if let Some(include) = &q.include {
        req.include = Some(include_parts(include)?);
    }
    let Ok(permit) = s.eval_permits.clone().try_acquire_owned() else {
        s.metrics.record_busy_rejection();
        return Err(busy());
    };
    let ctl = Ctl::new();
    // Dropped when this future is dropped (timeout, client gone): the engine then stops.
    let _guard = CancelOnDrop(ctl.clone());
    let st = s.clone();
    let out = s
        .pool
        .run(Some(permit), move || {
            let r = service::evaluate(&req, &st.catalog, &st.limits, &ctl);
            let outcome = match &r {
                Ok(_) => EvalOutcome::Ok,
                Err(EvalFailure::Invalid(_)) => EvalOutcome::Invalid,
                Err(EvalFailure::Cancelled) => EvalOutcome::Cancelled,
            };
            st.metrics.record_evaluation(outcome);
            // Check and serialise on the pool too: large grids make this measurable work.
            r.map(|v| {
                finite::to_json(&v, v.json_size_hint()).map_err(|e| match e {
                    finite::ToJsonError::NonFinite(n) => finite::problem(&n),
                    finite::ToJsonError::Json(e) => {
                        ApiError::internal(format!("could not serialise the result: {e}"))
                    }
                })
            })
        })
        .await;
    match out {
        Ok(Ok(Ok(body))) => {
            let mut res = (StatusCode::OK, body).into_response();
            res.headers_mut().insert(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/json"),
            );
            Ok(res)
        }
        Ok(Ok(Err(e))) => Err(e),
        Ok(Err(EvalFailure::Invalid(errors))) => {
            Err(ApiError::invalid("The scheme is not valid", errors))
        }
        Ok(Err(EvalFailure::Cancelled)) => Err(ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "cancelled",
            "The evaluation was cancelled",
            "the evaluation was stopped (the service is shutting down)",
        )),
        Err(PoolError::Panicked(m)) => {
            s.metrics.record_evaluation(EvalOutcome::Failed);
            tracing::error!(panic = %m, "evaluation panicked");
            Err(ApiError::internal(
                "the evaluation failed unexpectedly; this is a bug, please report the scheme",
            ))
        }
        Err(PoolError::Lost) => Err(ApiError::internal(
            "the calculation pool dropped the evaluation",
        )),
    }
}

/// A slot for an upload's parsing on the pool: uploads share the evaluation slots (and run
/// under the same request time limit), so many large uploads cannot starve evaluations.
pub fn upload_permit(s: &AppState) -> Result<tokio::sync::OwnedSemaphorePermit, ApiError> {
    s.eval_permits.clone().try_acquire_owned().map_err(|_| {
        s.metrics.record_busy_rejection();
        busy()
    })
}

pub fn busy() -> ApiError {
    ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        "busy",
        "All evaluation slots are busy",
        "too many evaluations are running; retry after the Retry-After delay, or use POST /v1/jobs",
    )
    .retry_after(1)
}
