//! Middleware: metrics per route, and the last word on error bodies (every 4xx/5xx leaves as
//! problem+json carrying the request path and request id).

use std::sync::Arc;
use std::time::Instant;

use axum::extract::{MatchedPath, Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::AppState;
use super::access_log::Seen;
use super::error::{ApiError, PROBLEM_JSON, Problem};

/// The route template that matched, carried from the inner layer to the outer one (a shared
/// string: cloning it copies no text).
#[derive(Clone)]
struct RouteLabel(MatchedPath);

/// Inner layer (runs after routing): remembers which route template matched.
pub async fn label_route(req: Request, next: Next) -> Response {
    let label = req.extensions().get::<MatchedPath>().cloned();
    let mut res = next.run(req).await;
    if let Some(l) = label {
        res.extensions_mut().insert(RouteLabel(l));
    }
    res
}

/// Outer layer: finishes problem documents, counts the request and writes its access line
/// (`api::access_log`).
pub async fn finish(State(state): State<Arc<AppState>>, req: Request, next: Next) -> Response {
    let t0 = Instant::now();
    // kept as they are (reference-counted bytes); text is made only for a problem document
    // and the access line
    let seen = Seen::of(&req);
    let mut res = next.run(req).await;
    let status = res.status();
    if status.is_client_error() || status.is_server_error() {
        let request_id = seen
            .request_id
            .as_ref()
            .and_then(|v| v.to_str().ok())
            .map(str::to_string);
        res = finish_problem(
            res,
            seen.uri.path(),
            request_id,
            state.limits.max_body_bytes,
        );
    }
    let route = res.extensions().get::<RouteLabel>();
    let route = route.map_or("unmatched", |l| l.0.as_str());
    let latency = t0.elapsed();
    state
        .metrics
        .record_request(route, seen.method.as_str(), res.status().as_u16(), latency);
    seen.log(&res, latency);
    res
}

fn finish_problem(
    res: Response,
    path: &str,
    request_id: Option<String>,
    max_body: usize,
) -> Response {
    let status = res.status();
    let problem: Option<Problem> = res.extensions().get::<Problem>().cloned();
    let is_problem = res
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    if problem.is_none() && is_problem {
        return res;
    }
    let mut p = problem.unwrap_or_else(|| {
        let s = if status == StatusCode::UNPROCESSABLE_ENTITY {
            StatusCode::UNPROCESSABLE_ENTITY
        } else {
            status
        };
        *ApiError::from_status(s, max_body).problem
    });
    p.instance = Some(path.to_string());
    p.request_id = request_id;
    let (mut parts, _) = res.into_parts();
    let body = serde_json::to_vec(&p).unwrap_or_default();
    parts
        .headers
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    parts.headers.remove(header::CONTENT_LENGTH);
    parts.extensions.insert(p);
    (parts, body).into_response()
}
