//! HTTP hygiene layers: client request ids limited to a safe charset, a Host allow-list
//! against DNS rebinding, and security headers on every response (CSP and framing rules on
//! the HTML pages under /docs).

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::AppState;
use super::error::ApiError;
use crate::telemetry::REQUEST_ID_HEADER;

/// Longest client-supplied request id kept, bytes.
pub const MAX_REQUEST_ID_LEN: usize = 128;

/// Host names allowed by default when the service listens on a loopback address.
pub const LOOPBACK_HOSTS: &str = "localhost,127.0.0.1,::1,[::1]";

/// Whether a client's request id may be echoed and logged as it is: 1 to
/// [`MAX_REQUEST_ID_LEN`] characters of `A–Z a–z 0–9 - _ . :`.
pub fn safe_request_id(id: &[u8]) -> bool {
    !id.is_empty()
        && id.len() <= MAX_REQUEST_ID_LEN
        && id
            .iter()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.' | b':'))
}

/// Outermost layer: a client request id that is not [`safe_request_id`] is dropped, so the
/// next layer makes a fresh one (and logs and answers never carry the client's bytes).
pub async fn sanitise_request_id(mut req: Request, next: Next) -> Response {
    let unsafe_id = req
        .headers()
        .get_all(REQUEST_ID_HEADER)
        .iter()
        .enumerate()
        .any(|(i, v)| i > 0 || !safe_request_id(v.as_bytes()));
    if unsafe_id {
        req.headers_mut().remove(REQUEST_ID_HEADER);
    }
    next.run(req).await
}

/// The host part of a Host header or authority (`[::1]:8080` → `[::1]`, `a.b:80` → `a.b`).
fn host_name(authority: &str) -> &str {
    if authority.starts_with('[') {
        return match authority.find(']') {
            Some(i) => &authority[..=i],
            None => authority,
        };
    }
    match authority.rsplit_once(':') {
        Some((h, port)) if port.bytes().all(|b| b.is_ascii_digit()) => h,
        _ => authority,
    }
}

/// Whether `authority` names an allowed host (`*` allows every host).
pub fn host_allowed(allowed: &[String], authority: &str) -> bool {
    let host = host_name(authority.trim());
    allowed
        .iter()
        .any(|a| a == "*" || a.eq_ignore_ascii_case(host))
}

/// Refuses requests whose Host (or HTTP/2 authority) is not on the allow-list with 421.
pub async fn check_host(State(state): State<Arc<AppState>>, req: Request, next: Next) -> Response {
    let Some(allowed) = state.allowed_hosts.as_deref() else {
        return next.run(req).await;
    };
    let authority = req
        .headers()
        .get(header::HOST)
        .and_then(|v| v.to_str().ok())
        .map(str::to_string)
        .or_else(|| req.uri().authority().map(|a| a.to_string()));
    match authority {
        Some(a) if host_allowed(allowed, &a) => next.run(req).await,
        _ => ApiError::new(
            StatusCode::MISDIRECTED_REQUEST,
            "host-not-allowed",
            "Host not allowed",
            "the Host header names no host this service answers for (ROADLUX_ALLOWED_HOSTS)",
        )
        .into_response(),
    }
}

/// Content-Security-Policy of the HTML pages (Swagger UI loads its own scripts and styles
/// from /docs; it styles elements inline and shows inline SVG/data images).
const DOCS_CSP: &str = "default-src 'self'; script-src 'self' 'unsafe-inline'; \
     style-src 'self' 'unsafe-inline'; img-src 'self' data:; connect-src 'self'; \
     object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

/// `X-Content-Type-Options: nosniff` on every answer; CSP, `X-Frame-Options: DENY` and
/// `Referrer-Policy` on the HTML pages.
pub async fn security_headers(req: Request, next: Next) -> Response {
    let mut res = next.run(req).await;
    let h = res.headers_mut();
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    let html = h
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(b"text/html"));
    if html {
        // a page that sets its own (stricter) policy keeps it (the playground)
        h.entry(header::CONTENT_SECURITY_POLICY)
            .or_insert(HeaderValue::from_static(DOCS_CSP));
        h.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
        h.insert(
            header::REFERRER_POLICY,
            HeaderValue::from_static("no-referrer"),
        );
    }
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn request_ids() {
        assert!(safe_request_id(b"0190f3a2-7b1c-7d00-8000-abcdef012345"));
        assert!(safe_request_id(b"client.trace:42_a"));
        assert!(!safe_request_id(b""));
        assert!(!safe_request_id(b"a b"));
        assert!(!safe_request_id(b"x\r\nINFO forged"));
        assert!(!safe_request_id(&[b'a'; MAX_REQUEST_ID_LEN + 1]));
    }

    #[test]
    fn hosts() {
        let allowed: Vec<String> = LOOPBACK_HOSTS.split(',').map(String::from).collect();
        assert!(host_allowed(&allowed, "127.0.0.1:8080"));
        assert!(host_allowed(&allowed, "LOCALHOST"));
        assert!(host_allowed(&allowed, "[::1]:80"));
        assert!(!host_allowed(&allowed, "evil.example:8080"));
        assert!(!host_allowed(&allowed, "127.0.0.1.evil.example"));
        assert!(host_allowed(&["*".to_string()], "any.host"));
    }
}
