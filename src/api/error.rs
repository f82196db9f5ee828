//! Errors as `application/problem+json` (RFC 9457). Every error answer of the service, including
//! the ones produced by tower layers (413, 408, 405, 404), goes out in this shape; bad input
//! names the JSON path (`profile[1].width`) or the line of the uploaded file.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

pub const PROBLEM_JSON: &str = "application/problem+json";

/// An RFC 9457 problem document.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema, PartialEq)]
#[schema(example = json!({
    "type": "urn:roadlux:problem:invalid-scheme",
    "title": "The scheme is not valid",
    "status": 422,
    "detail": "1 field is invalid",
    "instance": "/v1/evaluate",
    "request_id": "01934e3c-7d1a-7c3e-9b2f-4f1f0c0e5a11",
    "errors": [{"path": "profile[1].width", "message": "width must be greater than 0 m, got -3.5"}]
}))]
pub struct Problem {
    /// URI naming the kind of problem (`urn:roadlux:problem:<kind>`); stable, safe to switch on.
    #[serde(rename = "type")]
    pub type_uri: String,
    /// Short human summary of the kind of problem.
    pub title: String,
    /// HTTP status code, repeated for convenience.
    pub status: u16,
    /// What went wrong in this request, in words a lighting designer understands.
    pub detail: String,
    /// Path of the request that failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instance: Option<String>,
    /// The `x-request-id` of the request (also in the logs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub request_id: Option<String>,
    /// One entry per bad field or line (validation problems only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
}

/// One bad field of a JSON body, or one bad line of an uploaded file.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema, PartialEq)]
pub struct FieldError {
    /// JSON path of the field (`rows[0].spacing`); for uploaded files the field or keyword name.
    pub path: String,
    /// 1-based line of an uploaded file, when the error is tied to one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// What is wrong and what is expected.
    pub message: String,
}

impl FieldError {
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        FieldError {
            path: path.into(),
            line: None,
            message: message.into(),
        }
    }
}

/// An error answer: a problem document plus the status and optional `Retry-After`.
#[derive(Debug, Clone)]
pub struct ApiError {
    pub status: StatusCode,
    /// Boxed: keeps `Result<_, ApiError>` small on the happy path.
    pub problem: Box<Problem>,
    pub retry_after_s: Option<u64>,
}

impl ApiError {
    pub fn new(status: StatusCode, kind: &str, title: &str, detail: impl Into<String>) -> Self {
        ApiError {
            status,
            problem: Box::new(Problem {
                type_uri: format!("urn:roadlux:problem:{kind}"),
                title: title.to_string(),
                status: status.as_u16(),
                detail: detail.into(),
                instance: None,
                request_id: None,
                errors: Vec::new(),
            }),
            retry_after_s: None,
        }
    }

    pub fn with_errors(mut self, errors: Vec<FieldError>) -> Self {
        self.problem.errors = errors;
        self
    }

    /// Replaces the problem kind (`urn:roadlux:problem:<kind>`).
    pub fn kind(mut self, kind: &str) -> Self {
        self.problem.type_uri = format!("urn:roadlux:problem:{kind}");
        self
    }

    pub fn retry_after(mut self, s: u64) -> Self {
        self.retry_after_s = Some(s);
        self
    }

    /// 422 for a body that parsed as JSON but holds invalid values.
    pub fn invalid(title: &str, errors: Vec<FieldError>) -> Self {
        let n = errors.len();
        let detail = match errors.as_slice() {
            [one] if one.path.is_empty() => one.message.clone(),
            [one] => format!("{}: {}", one.path, one.message),
            _ => format!("{n} fields are invalid; see errors"),
        };
        ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid-scheme",
            title,
            detail,
        )
        .with_errors(errors)
    }

    pub fn not_found(what: &str, detail: impl Into<String>) -> Self {
        ApiError::new(
            StatusCode::NOT_FOUND,
            "not-found",
            &format!("{what} not found"),
            detail,
        )
    }

    pub fn internal(detail: impl Into<String>) -> Self {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            "Internal error",
            detail,
        )
    }

    /// The generic problem for a status that a layer (not a handler) produced.
    pub fn from_status(status: StatusCode, max_body_bytes: usize) -> Self {
        let (kind, title, detail): (&str, &str, String) = match status {
            StatusCode::PAYLOAD_TOO_LARGE => (
                "body-too-large",
                "Request body too large",
                format!("the request body is larger than the limit of {max_body_bytes} bytes"),
            ),
            StatusCode::REQUEST_TIMEOUT => (
                "timeout",
                "Request took too long",
                "the request did not finish within the time limit; submit long calculations to POST /v1/jobs".into(),
            ),
            StatusCode::NOT_FOUND => (
                "not-found",
                "Not found",
                "no such resource; GET /openapi.json lists the routes".into(),
            ),
            StatusCode::METHOD_NOT_ALLOWED => (
                "method-not-allowed",
                "Method not allowed",
                "this route does not accept this HTTP method".into(),
            ),
            StatusCode::UNSUPPORTED_MEDIA_TYPE => (
                "unsupported-media-type",
                "Unsupported media type",
                "send the body as application/json".into(),
            ),
            s => (
                "http",
                s.canonical_reason().unwrap_or("Error"),
                s.canonical_reason().unwrap_or("error").to_lowercase(),
            ),
        };
        ApiError::new(status, kind, title, detail)
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = serde_json::to_vec(&self.problem).unwrap_or_default();
        let mut res = (self.status, body).into_response();
        res.headers_mut()
            .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(s) = self.retry_after_s {
            res.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        // The finishing middleware adds `instance` and `request_id` from the request.
        res.extensions_mut().insert(*self.problem);
        res
    }
}

/// Formats a serde_path_to_error path the way the API documents it (`rows[0].spacing`; the
/// whole body is the empty path).
pub fn json_path(path: &serde_path_to_error::Path) -> String {
    let s = path.to_string();
    if s == "." { String::new() } else { s }
}
