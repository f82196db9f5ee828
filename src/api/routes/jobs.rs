//! POST /v1/jobs, GET /v1/jobs/{id}, DELETE /v1/jobs/{id}.

use std::sync::Arc;

use axum::Json;
use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use uuid::Uuid;

use crate::api::dto::jobs::{JobAccepted, JobDto, JobStatusDto, rfc3339};
use crate::api::dto::scheme::SchemeRequest;
use crate::api::error::{ApiError, FieldError, Problem};
use crate::api::extract::ApiJson;
use crate::api::metrics::EvalOutcome;
use crate::api::service::{self, EvalFailure};
use crate::api::{AppState, JobResult};
use crate::jobs::{JobFailure, JobView, Lookup};

/// Submit a scheme for background evaluation.
///
/// The scheme is validated first (422 with JSON paths, as for /v1/evaluate); a valid one is
/// queued and the answer is 202 with `Location: /v1/jobs/{id}`. At most 64 jobs wait or run
/// at once (`ROADLUX_JOB_QUEUE_LEN`); beyond that the answer is 429 with Retry-After. A job
/// runs at most 300 s (`ROADLUX_JOB_MAX_RUNTIME_S`), then fails. Finished jobs are kept 900 s
/// (`ROADLUX_JOB_TTL_S`, at most 1 000 of them), then answer 410 Gone.
#[utoipa::path(post, path = "/v1/jobs", tag = "jobs",
    request_body = SchemeRequest,
    responses(
        (status = 202, description = "Accepted", body = JobAccepted,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scheme", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Job queue full; retry after Retry-After seconds", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Shutting down, or validation slots busy", body = Problem, content_type = "application/problem+json")))]
pub async fn submit(
    State(s): State<Arc<AppState>>,
    ApiJson(req): ApiJson<SchemeRequest>,
) -> Result<Response, ApiError> {
    // Validation parses inline photometry: pool work, under the same permits as /v1/evaluate.
    let Ok(permit) = s.eval_permits.clone().try_acquire_owned() else {
        s.metrics.record_busy_rejection();
        return Err(super::evaluate::busy());
    };
    let st = s.clone();
    let prepared = s
        .pool
        .run(Some(permit), move || {
            service::prepare(&req, &st.catalog, &st.limits)
        })
        .await
        .map_err(|e| ApiError::internal(format!("validation failed unexpectedly: {e:?}")))?;
    let prepared = match prepared {
        Ok(p) => p,
        Err(errors) => {
            s.metrics.record_evaluation(EvalOutcome::Invalid);
            return Err(ApiError::invalid("The scheme is not valid", errors));
        }
    };
    let st = s.clone();
    // The error is stored as the job's problem document; its size does not matter here.
    #[allow(clippy::result_large_err)]
    let work = move |ctl: &crate::jobs::Ctl| -> Result<JobResult, Problem> {
        let r = service::run(&prepared, ctl);
        match r {
            Ok(v) => {
                st.metrics.record_evaluation(EvalOutcome::Ok);
                crate::api::routes::optimise::to_json(&v)
            }
            Err(EvalFailure::Cancelled) => {
                st.metrics.record_evaluation(EvalOutcome::Cancelled);
                Err(*ApiError::new(
                    StatusCode::SERVICE_UNAVAILABLE,
                    "cancelled",
                    "Cancelled",
                    "the job was cancelled",
                )
                .problem)
            }
            Err(EvalFailure::Invalid(e)) => {
                Err(*ApiError::invalid("The scheme is not valid", e).problem)
            }
        }
    };
    enqueue(&s, work)
}

/// Accepts `work` as a background job on the job pool: 202 with `Location`, or 429 / 503.
pub(crate) fn enqueue<F>(s: &Arc<AppState>, work: F) -> Result<Response, ApiError>
where
    F: FnOnce(&crate::jobs::Ctl) -> Result<JobResult, Problem> + Send + 'static,
{
    let m = s.clone();
    let failure = move |f: JobFailure| -> Problem {
        m.metrics.record_evaluation(EvalOutcome::Failed);
        let e = match f {
            JobFailure::Timeout(d) => ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "job-timeout",
                "The job ran too long",
                format!(
                    "the evaluation did not finish within the job run-time limit of {} s and was stopped",
                    d.as_secs_f64()
                ),
            ),
            JobFailure::Panicked(_) => ApiError::internal(
                "the evaluation failed unexpectedly; this is a bug, please report the scheme",
            ),
            JobFailure::Lost => ApiError::internal("the calculation pool dropped the job"),
        };
        *e.problem
    };
    match s.jobs.submit(work, failure) {
        Ok(id) => {
            let body = JobAccepted {
                id: id.to_string(),
                status: JobStatusDto::Queued,
            };
            let mut res = (StatusCode::ACCEPTED, Json(body)).into_response();
            if let Ok(v) = HeaderValue::from_str(&format!("/v1/jobs/{id}")) {
                res.headers_mut().insert(header::LOCATION, v);
            }
            Ok(res)
        }
        Err(full) if full.active == usize::MAX => Err(ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "shutdown",
            "The service is shutting down",
            "no new jobs are accepted while the service shuts down",
        )
        .retry_after(5)),
        Err(full) => {
            s.metrics.record_busy_rejection();
            Err(ApiError::new(
                StatusCode::TOO_MANY_REQUESTS,
                "queue-full",
                "The job queue is full",
                format!(
                    "{} jobs are queued or running, the limit is {}; retry after the Retry-After delay",
                    full.active, s.limits.job_queue_len
                ),
            )
            .retry_after(2))
        }
    }
}

/// Batch items returned by GET when no `limit` is given, and the largest `limit`.
pub const DEFAULT_PAGE: usize = 100;
pub const MAX_PAGE: usize = 1_000;

/// Which batch items a GET returns.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Page {
    offset: usize,
    limit: usize,
}

impl Default for Page {
    fn default() -> Self {
        Page {
            offset: 0,
            limit: DEFAULT_PAGE,
        }
    }
}

fn parse_page(q: Option<&str>) -> Result<Page, ApiError> {
    let mut page = Page::default();
    let mut errors = Vec::new();
    for pair in q.unwrap_or("").split('&').filter(|p| !p.is_empty()) {
        let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
        let n = v.parse::<usize>();
        match (k, n) {
            ("offset", Ok(n)) => page.offset = n,
            ("limit", Ok(n)) if (1..=MAX_PAGE).contains(&n) => page.limit = n,
            ("offset", Err(_)) => errors.push(FieldError::new(
                "offset",
                format!("must be a whole number ≥ 0, got \"{v}\""),
            )),
            ("limit", _) => errors.push(FieldError::new(
                "limit",
                format!("must be a whole number 1 … {MAX_PAGE}, got \"{v}\""),
            )),
            _ => errors.push(FieldError::new(
                k,
                "unknown query parameter (only offset and limit)",
            )),
        }
    }
    if errors.is_empty() {
        Ok(page)
    } else {
        Err(ApiError::invalid("Bad query parameters", errors))
    }
}

/// The result as returned: a batch result's `items` cut to the page, with `page` saying which.
fn paged(r: &serde_json::Value, page: Page) -> serde_json::Value {
    let Some(items) = r
        .get("items")
        .and_then(|i| i.as_array())
        .filter(|_| r.get("kind").and_then(|k| k.as_str()) == Some("batch"))
    else {
        return r.clone();
    };
    let total = items.len();
    let from = page.offset.min(total);
    let to = from.saturating_add(page.limit).min(total);
    let mut out = serde_json::Map::new();
    if let Some(m) = r.as_object() {
        for (k, v) in m {
            if k != "items" {
                out.insert(k.clone(), v.clone());
            }
        }
    }
    out.insert(
        "items".into(),
        serde_json::Value::Array(items[from..to].to_vec()),
    );
    out.insert(
        "page".into(),
        serde_json::json!({"offset": from, "limit": page.limit, "returned": to - from, "total": total}),
    );
    serde_json::Value::Object(out)
}

fn view_dto(v: JobView<JobResult, Problem>, page: Page) -> JobDto {
    JobDto {
        id: v.id.to_string(),
        status: v.status.into(),
        progress: v.progress,
        created_at: rfc3339(v.created_at),
        finished_at: v.finished_at.map(rfc3339),
        result: v.result.map(|r| paged(&r, page)),
        error: v.error,
    }
}

fn lookup(
    id: &str,
    l: Option<Lookup<JobView<JobResult, Problem>>>,
    page: Page,
) -> Result<Json<JobDto>, ApiError> {
    match l {
        Some(Lookup::Found(v)) => Ok(Json(view_dto(v, page))),
        Some(Lookup::Gone) => Err(ApiError::new(
            StatusCode::GONE,
            "gone",
            "Job expired",
            format!(
                "job {id} finished longer ago than the retention time and its result was dropped"
            ),
        )),
        _ => Err(ApiError::not_found(
            "Job",
            format!("no job with id \"{id}\""),
        )),
    }
}

/// A job's status, progress and (when done) result.
///
/// A batch result's `items` are paged: `offset` (default 0) and `limit` (default 100, at most
/// 1 000); the result's `page` says which items were returned. Evaluation and optimisation
/// results come whole (an optimisation returns at most `top_k` ≤ 100 plus 200 front options).
#[utoipa::path(get, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id from POST /v1/jobs, /v1/jobs/optimise or /v1/jobs/batch"),
        ("offset" = Option<u64>, Query, description = "Batch results: first item returned (default 0)", minimum = 0),
        ("limit" = Option<u64>, Query, description = "Batch results: items returned, 1 … 1000 (default 100)", minimum = 1, maximum = 1000)),
    responses(
        (status = 200, description = "The job", body = JobDto),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Bad `offset` or `limit`, or an unknown query parameter (each named in `errors`)", body = Problem, content_type = "application/problem+json"),
        (status = 410, description = "Finished longer ago than the retention time", body = Problem, content_type = "application/problem+json")))]
pub async fn get_one(
    State(s): State<Arc<AppState>>,
    Path(id): Path<String>,
    RawQuery(q): RawQuery,
) -> Result<Json<JobDto>, ApiError> {
    let page = parse_page(q.as_deref())?;
    let l = Uuid::parse_str(&id).ok().map(|u| s.jobs.store.get(u));
    lookup(&id, l, page)
}

/// Cancel a queued or running job (the calculation stops promptly). A finished job is
/// returned unchanged.
#[utoipa::path(delete, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id from POST /v1/jobs")),
    responses(
        (status = 200, description = "The job after cancelling", body = JobDto),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 410, description = "Finished longer ago than the retention time", body = Problem, content_type = "application/problem+json")))]
pub async fn cancel(
    State(s): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Json<JobDto>, ApiError> {
    let l = Uuid::parse_str(&id)
        .ok()
        .map(|u| s.jobs.store.cancel(u, None));
    lookup(&id, l, Page::default())
}
