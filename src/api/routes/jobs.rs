//! POST /v1/jobs, GET /v1/jobs/{id}, DELETE /v1/jobs/{id}.

use std::sync::Arc;

use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::{Extension, Json};
use serde_json::value::RawValue;
use uuid::Uuid;

use crate::api::auth::Owner;
use crate::api::dto::jobs::{JobAccepted, JobDto, JobStatusDto, rfc3339};
use crate::api::dto::optimise::{BatchRequest, OptimiseRequest};
use crate::api::dto::scheme::SchemeRequest;
use crate::api::durable::{Recording, record_job};
use crate::api::error::{ApiError, FieldError, Problem};
use crate::api::extract::{ApiJson, parse_json};
use crate::api::metrics::EvalOutcome;
use crate::api::optimise_service::{prepare_batch, prepare_optimise, run_batch, run_optimise};
use crate::api::service::{self, EvalFailure};
use crate::api::store::content_id;
use crate::api::{AppState, JobResult};
use crate::jobs::{Accept, Ctl, JobFailure, JobView, KeyMatch, Lookup, Refused};
use crate::persist::{BlobKind, JobKind, NewJob};

/// Submit a scheme for background evaluation.
///
/// The scheme is validated first (422 with JSON paths, as for /v1/evaluate); a valid one is
/// queued and the answer is 202 with `Location: /v1/jobs/{id}`. At most 64 jobs wait or run
/// at once (`ROADLUX_JOB_QUEUE_LEN`); beyond that the answer is 429 with Retry-After. A job
/// runs at most 300 s (`ROADLUX_JOB_MAX_RUNTIME_S`), then fails. Finished jobs are kept 900 s
/// (`ROADLUX_JOB_TTL_S`, at most 1 000 of them and 256 MiB of results), then answer 410 Gone.
///
/// A job is recorded in the store before the 202 is sent: with the default durable store it
/// survives a restart (a queued or running job runs again). With `Idempotency-Key: <1–255
/// visible ASCII characters>` a retry of the same request gets the same job (202, same id)
/// for as long as the job is kept; the same key with another request is 422
/// `idempotency-key-reused`.
#[utoipa::path(post, path = "/v1/jobs", tag = "jobs",
    params(("Idempotency-Key" = Option<String>, Header, description = "Makes retries safe: the same key and request give the same job. 1–255 visible ASCII characters (422 otherwise)", pattern = r"^[!-~]{1,255}$")),
    request_body = SchemeRequest,
    responses(
        (status = 202, description = "Accepted (or the job this Idempotency-Key already made)", body = JobAccepted,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, description = "Malformed JSON or Idempotency-Key", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scheme, or an Idempotency-Key reused with another request", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Job queue full; retry after Retry-After seconds", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Shutting down, validation slots busy, or the store unavailable", body = Problem, content_type = "application/problem+json")))]
pub async fn submit(
    State(s): State<Arc<AppState>>,
    Extension(owner): Extension<Owner>,
    headers: HeaderMap,
    ApiJson(body): ApiJson<Box<RawValue>>,
) -> Result<Response, ApiError> {
    submit_kind(s, JobKind::Evaluate, owner, &headers, body).await
}

/// A job request of any kind, parsed.
pub enum JobRequest {
    Evaluate(Box<SchemeRequest>),
    Optimise(Box<OptimiseRequest>),
    Batch(Box<BatchRequest>),
    Fit(Box<crate::api::dto::fit::FitRequestDto>),
}

/// Parses a stored or submitted request body of `kind`.
pub fn parse_request(kind: JobKind, body: &[u8]) -> Result<JobRequest, ApiError> {
    Ok(match kind {
        JobKind::Evaluate => JobRequest::Evaluate(parse_json(body)?),
        JobKind::Optimise => JobRequest::Optimise(parse_json(body)?),
        JobKind::Batch => JobRequest::Batch(parse_json(body)?),
        JobKind::Fit => JobRequest::Fit(parse_json(body)?),
    })
}

/// The calculation of an accepted job.
pub type Work = Box<dyn FnOnce(&Ctl) -> Result<JobResult, Problem> + Send>;

// The error is stored as the job's problem document; its size does not matter here.
#[allow(clippy::result_large_err)]
pub(crate) fn to_json<T: serde::Serialize>(v: &T) -> Result<JobResult, Problem> {
    // 422 when the result would hold a non-finite number (never stored as `null`)
    crate::api::finite::check(v).map_err(|n| *crate::api::finite::problem(&n).problem)?;
    serde_json::to_string(v)
        .map(Arc::from)
        .map_err(|e| *ApiError::internal(format!("could not serialise the result: {e}")).problem)
}

/// Validates a job request (blocking: run it on the pool) into its work and the uploads it
/// names.
// The work's error is stored as the job's problem document; its size does not matter here.
#[allow(clippy::result_large_err)]
pub fn prepare_job(
    s: &Arc<AppState>,
    req: JobRequest,
) -> Result<(Work, Vec<(BlobKind, String)>), ApiError> {
    let rec = Recording::new(&s.catalog);
    let work = prepare_work(s, req, &rec);
    if rec.store_failed() {
        return Err(store_unavailable());
    }
    Ok((work?, rec.into_refs()))
}

// The work's error is stored as the job's problem document; its size does not matter here.
#[allow(clippy::result_large_err)]
fn prepare_work(s: &Arc<AppState>, req: JobRequest, rec: &Recording) -> Result<Work, ApiError> {
    let work: Work = match req {
        JobRequest::Evaluate(req) => {
            let prepared = service::prepare(&req, rec, &s.limits).map_err(|errors| {
                s.metrics.record_evaluation(EvalOutcome::Invalid);
                ApiError::invalid("The scheme is not valid", errors)
            })?;
            let st = s.clone();
            Box::new(move |ctl: &Ctl| evaluate_work(&st, &prepared, ctl))
        }
        JobRequest::Optimise(req) => {
            let plan = prepare_optimise(&req, rec, &s.limits)?;
            Box::new(move |ctl: &Ctl| to_json(&run_optimise(&plan, ctl)))
        }
        JobRequest::Batch(req) => {
            let batch = prepare_batch(&req, rec, &s.limits)?;
            Box::new(move |ctl: &Ctl| to_json(&run_batch(&batch, ctl)))
        }
        JobRequest::Fit(req) => {
            let plan = super::fit::prepare_fit(&req, rec, &s.limits)?;
            let st = s.clone();
            Box::new(move |ctl: &Ctl| super::fit::run_fit(&st, &plan, ctl))
        }
    };
    Ok(work)
}

// The error is stored as the job's problem document; its size does not matter here.
#[allow(clippy::result_large_err)]
fn evaluate_work(
    st: &AppState,
    prepared: &service::Prepared,
    ctl: &Ctl,
) -> Result<JobResult, Problem> {
    match service::run(prepared, ctl) {
        Ok(v) => {
            st.metrics.record_evaluation(EvalOutcome::Ok);
            to_json(&v)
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
}

/// Longest accepted `Idempotency-Key`.
pub const MAX_IDEMPOTENCY_KEY: usize = 255;

fn idempotency_key(headers: &HeaderMap) -> Result<Option<String>, ApiError> {
    let Some(v) = headers.get("idempotency-key") else {
        return Ok(None);
    };
    let ok = (1..=MAX_IDEMPOTENCY_KEY).contains(&v.len())
        && v.as_bytes().iter().all(|b| (0x21..=0x7e).contains(b));
    if !ok {
        return Err(ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "bad-idempotency-key",
            "Bad Idempotency-Key",
            format!("the Idempotency-Key header must be 1–{MAX_IDEMPOTENCY_KEY} visible ASCII characters"),
        )
        .with_errors(vec![FieldError::new(
            "header:Idempotency-Key",
            format!("1–{MAX_IDEMPOTENCY_KEY} visible ASCII characters"),
        )]));
    }
    Ok(v.to_str().ok().map(String::from))
}

fn key_conflict() -> ApiError {
    ApiError::new(
        StatusCode::UNPROCESSABLE_ENTITY,
        "idempotency-key-reused",
        "Idempotency-Key reused",
        "this Idempotency-Key was already used with a different request; use a new key for a new job",
    )
    .with_errors(vec![FieldError::new(
        "header:Idempotency-Key",
        "already used with a different request",
    )])
}

/// Validates and accepts a job of `kind` from its JSON body (all three submission routes).
pub(crate) async fn submit_kind(
    s: Arc<AppState>,
    kind: JobKind,
    Owner(owner): Owner,
    headers: &HeaderMap,
    body: Box<RawValue>,
) -> Result<Response, ApiError> {
    // An idempotency key is the owner's own: another token's equal key is another key.
    let key = idempotency_key(headers)?.map(|k| match &owner {
        Some(o) => format!("{o}/{k}"),
        None => k,
    });
    // The body's own text (syntax checked), stored as is: re-validated after a restart, it
    // gives the same numbers.
    let bytes = body.get().as_bytes().to_vec();
    let req = parse_request(kind, &bytes)?;
    let mut hashed = kind.as_str().as_bytes().to_vec();
    hashed.push(0);
    hashed.extend_from_slice(&bytes);
    let key = key.map(|k| (k, content_id(&hashed)));
    if let Some(sh) = s.shared.clone() {
        return submit_shared(&s, sh, kind, (bytes, owner), req, key).await;
    }
    if let Some((k, h)) = &key {
        match s.jobs.store.find_key(k, h) {
            KeyMatch::Same(id) => return Ok(accepted_again(&s, id)),
            KeyMatch::Conflict(_) => return Err(key_conflict()),
            KeyMatch::New => {}
        }
    }
    // Validation parses inline photometry: pool work, under the same permits as /v1/evaluate.
    let Ok(permit) = s.eval_permits.clone().try_acquire_owned() else {
        s.metrics.record_busy_rejection();
        return Err(super::evaluate::busy());
    };
    let st = s.clone();
    let (work, refs) = s
        .pool
        .run(Some(permit), move || prepare_job(&st, req))
        .await
        .map_err(|e| ApiError::internal(format!("validation failed unexpectedly: {e:?}")))??;
    let job = NewJob {
        id: uuid::Uuid::nil(),
        kind,
        request: bytes,
        idempotency: key,
        created_at: std::time::SystemTime::now(),
        refs,
        owner,
    };
    enqueue(&s, job, work).await
}

/// How a job that ended without its own result is described.
pub(crate) fn failure(s: &Arc<AppState>) -> impl Fn(JobFailure) -> Problem + Send + Sync + 'static {
    let m = s.clone();
    move |f: JobFailure| -> Problem {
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
    }
}

fn accepted(id: uuid::Uuid, status: JobStatusDto) -> Response {
    let body = JobAccepted {
        id: id.to_string(),
        status,
    };
    let mut res = (StatusCode::ACCEPTED, Json(body)).into_response();
    if let Ok(v) = HeaderValue::from_str(&format!("/v1/jobs/{id}")) {
        res.headers_mut().insert(header::LOCATION, v);
    }
    res
}

/// The 202 of a retried submission: the job its key made, in its current state.
fn accepted_again(s: &AppState, id: uuid::Uuid) -> Response {
    let status = match s.jobs.store.get(id) {
        Lookup::Found(v) => v.status.into(),
        _ => JobStatusDto::Queued,
    };
    accepted(id, status)
}

/// Accepts `job` (its id is made here) with its `work` on the job pool: recorded in the store,
/// then 202 with `Location`; or 429 / 503.
pub(crate) async fn enqueue(
    s: &Arc<AppState>,
    mut job: NewJob,
    work: Work,
) -> Result<Response, ApiError> {
    let accept = Accept::fresh(job.idempotency.clone()).owned_by(job.owner.clone());
    job.created_at = accept.created_at;
    match s.jobs.store.accept(accept) {
        Ok((id, ctl)) => {
            job.id = id;
            if s.catalog.durable.is_some() {
                let st = s.clone();
                let r = tokio::task::spawn_blocking(move || record_job(&st, &job)).await;
                if let Some(e) = match r {
                    Ok(Ok(())) => None,
                    Ok(Err(e)) => Some(e.0),
                    Err(e) => Some(e.to_string()),
                } {
                    s.jobs.store.withdraw(id);
                    tracing::error!(error = %e, "could not record an accepted job");
                    return Err(store_unavailable());
                }
            }
            s.jobs.run(id, ctl, work, failure(s));
            Ok(accepted(id, JobStatusDto::Queued))
        }
        Err(Refused::Key(KeyMatch::Same(id))) => Ok(accepted_again(s, id)),
        Err(Refused::Key(_)) => Err(key_conflict()),
        Err(Refused::Full(full)) if full.active == usize::MAX => Err(shutting_down()),
        Err(Refused::Full(full)) => Err(queue_full(s, full.active as u64)),
    }
}

/// 503 when the store cannot record a job or an upload.
pub(crate) fn store_unavailable() -> ApiError {
    ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        "store-unavailable",
        "The store is unavailable",
        "the request could not be recorded in the store, so it was not accepted; retry later",
    )
    .retry_after(5)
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

/// The result as returned: the stored JSON text, or for a batch its `items` cut to the page.
fn paged_raw(r: &str, page: Page) -> Option<Box<RawValue>> {
    // Our own serialiser writes a batch result's `kind` first (`BatchResultDto`).
    if !r.starts_with(r#"{"kind":"batch""#) {
        return RawValue::from_string(r.to_string()).ok();
    }
    let v: serde_json::Value = serde_json::from_str(r).ok()?;
    serde_json::value::to_raw_value(&paged(&v, page)).ok()
}

/// A batch result's `items` cut to the page, with `page` saying which.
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
        result: v.result.and_then(|r| paged_raw(&r, page)),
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
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
    RawQuery(q): RawQuery,
) -> Result<Json<JobDto>, ApiError> {
    let page = parse_page(q.as_deref())?;
    if let Some(sh) = s.shared.clone() {
        let l = shared_lookup(&s, &id, &owner, move |u| sh.job_state(u)).await?;
        return lookup(&id, l, page);
    }
    let l = Uuid::parse_str(&id)
        .ok()
        .map(|u| (u, s.jobs.store.get(u)))
        .filter(|(u, l)| owned_by(&s, *u, l, &owner))
        .map(|(_, l)| l);
    lookup(&id, l, page)
}

/// Whether the job `l` found is the caller's: with authentication off every job is; with it
/// on only the jobs submitted with the same token (another token's job is "not found").
fn owned_by(
    s: &AppState,
    id: Uuid,
    l: &Lookup<JobView<JobResult, Problem>>,
    owner: &Owner,
) -> bool {
    match l {
        _ if owner.0.is_none() => true,
        Lookup::Found(v) => v.owner == owner.0,
        // an expired job is 410 for its owner only
        Lookup::Gone => s.jobs.store.gone_owner(id) == owner.0,
        Lookup::NotFound => true,
    }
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
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
) -> Result<Json<JobDto>, ApiError> {
    if let Some(sh) = s.shared.clone() {
        let who = owner.clone();
        // checked before cancelling: another token's job is left alone
        let l = shared_lookup(&s, &id, &owner, move |u| match sh.job_state(u)? {
            Some(j) if shared_owned(&j, &who) => sh.cancel_job(u),
            other => Ok(other),
        })
        .await?;
        return lookup(&id, l, Page::default());
    }
    let l = match Uuid::parse_str(&id) {
        // checked before cancelling: another token's job is left alone
        Ok(u) if owned_by(&s, u, &s.jobs.store.get(u), &owner) => {
            Some(s.jobs.cancel(u, None).await)
        }
        _ => None,
    };
    lookup(&id, l, Page::default())
}

/// 503 while the service shuts down: no new jobs.
fn shutting_down() -> ApiError {
    ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        "shutdown",
        "The service is shutting down",
        "no new jobs are accepted while the service shuts down",
    )
    .retry_after(5)
}

/// 429 when `active` jobs fill the queue (counted as a busy rejection).
fn queue_full(s: &AppState, active: u64) -> ApiError {
    s.metrics.record_busy_rejection();
    ApiError::new(
        StatusCode::TOO_MANY_REQUESTS,
        "queue-full",
        "The job queue is full",
        format!(
            "{active} jobs are queued or running, the limit is {}; retry after the Retry-After delay",
            s.limits.job_queue_len
        ),
    )
    .retry_after(2)
}

// ---- the shared job queue (PostgreSQL): jobs as work units, their state read from the store

/// Runs a store call off the runtime; a store that does not answer is 503.
async fn blocking<T: Send + 'static>(
    f: impl FnOnce() -> Result<T, crate::persist::StoreError> + Send + 'static,
) -> Result<T, ApiError> {
    match tokio::task::spawn_blocking(f).await {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => {
            tracing::warn!(error = %e, "the shared store did not answer");
            Err(store_unavailable())
        }
        Err(e) => Err(ApiError::internal(e.to_string())),
    }
}

/// Accepts a job into the shared queue: validated here, recorded with its work units before
/// the 202; any worker runs it.
async fn submit_shared(
    s: &Arc<AppState>,
    sh: Arc<dyn crate::persist::SharedJobs>,
    kind: JobKind,
    (bytes, owner): (Vec<u8>, Option<String>),
    req: JobRequest,
    key: Option<(String, String)>,
) -> Result<Response, ApiError> {
    if !s.ready.load(std::sync::atomic::Ordering::SeqCst) {
        return Err(shutting_down());
    }
    let (sh1, k1) = (sh.clone(), key.clone());
    let (found, active) = blocking(move || {
        let found = match &k1 {
            Some((k, _)) => sh1.find_key(k)?,
            None => None,
        };
        Ok((found, sh1.active_jobs()?))
    })
    .await?;
    if let (Some((id, hash)), Some((_, h))) = (&found, &key) {
        return if hash == h {
            Ok(accepted(*id, JobStatusDto::Queued))
        } else {
            Err(key_conflict())
        };
    }
    if active >= s.limits.job_queue_len as u64 {
        return Err(queue_full(s, active));
    }
    let Ok(permit) = s.eval_permits.clone().try_acquire_owned() else {
        s.metrics.record_busy_rejection();
        return Err(super::evaluate::busy());
    };
    let st = s.clone();
    let (units, refs) = s
        .pool
        .run(Some(permit), move || {
            let rec = Recording::new(&st.catalog);
            let work = crate::api::units::prepare(&st, req, &rec);
            if rec.store_failed() {
                return Err(store_unavailable());
            }
            let units = crate::api::units::split(&work?, st.units.unit_combinations);
            Ok((units, rec.into_refs()))
        })
        .await
        .map_err(|e| ApiError::internal(format!("validation failed unexpectedly: {e:?}")))??;
    let job = NewJob {
        id: Uuid::now_v7(),
        kind,
        request: bytes,
        idempotency: key.clone(),
        created_at: std::time::SystemTime::now(),
        refs,
        owner,
    };
    let id = job.id;
    let sh1 = sh.clone();
    match blocking(move || sh1.insert_job_units(&job, &units)).await {
        Ok(()) => Ok(accepted(id, JobStatusDto::Queued)),
        Err(e) => {
            // Another replica took the same key meanwhile: its job is the answer.
            if let Some((k, h)) = key
                && let Ok(Some((other, hash))) = blocking(move || sh.find_key(&k)).await
            {
                return if hash == h {
                    Ok(accepted(other, JobStatusDto::Queued))
                } else {
                    Err(key_conflict())
                };
            }
            Err(e)
        }
    }
}

/// Whether a job of the shared store is the caller's (as [`owned_by`]).
fn shared_owned(j: &crate::persist::SharedJob, owner: &Owner) -> bool {
    owner.0.is_none() || j.owner == owner.0
}

/// A job as the shared store has it; `None` for an id that is not a UUID. Another token's
/// job is "not found" (as [`owned_by`]).
async fn shared_lookup(
    s: &AppState,
    id: &str,
    owner: &Owner,
    f: impl FnOnce(Uuid) -> Result<Option<crate::persist::SharedJob>, crate::persist::StoreError>
    + Send
    + 'static,
) -> Result<Option<Lookup<JobView<JobResult, Problem>>>, ApiError> {
    let Ok(u) = Uuid::parse_str(id) else {
        return Ok(None);
    };
    let Some(j) = blocking(move || f(u))
        .await?
        .filter(|j| shared_owned(j, owner))
    else {
        return Ok(Some(Lookup::NotFound));
    };
    let ttl = s.limits.job_ttl();
    if j.finished_at
        .is_some_and(|t| t + ttl <= std::time::SystemTime::now())
    {
        return Ok(Some(Lookup::Gone));
    }
    let progress = match j.status {
        crate::jobs::JobStatus::Done => 1.0,
        _ if j.units_total > 0 => (j.units_done as f64 / j.units_total as f64).clamp(0.0, 0.99),
        _ => 0.0,
    };
    Ok(Some(Lookup::Found(JobView {
        id: u,
        status: j.status,
        progress,
        created_at: j.created_at,
        finished_at: j.finished_at,
        result: j
            .result
            .and_then(|r| String::from_utf8(r).ok())
            .map(JobResult::from),
        error: j
            .error
            .and_then(|e| serde_json::from_slice::<Problem>(&e).ok()),
        owner: j.owner,
    })))
}
