//! Optional bearer-token authentication (RFC 6750) on every /v1 route, and job ownership.
//!
//! Off unless tokens are configured (`ROADLUX_API_TOKENS`, `ROADLUX_API_TOKENS_FILE`). The
//! service keeps only the SHA-256 digest of each token; a presented token is hashed and
//! compared with every digest in constant time, so neither the comparison nor the position of
//! a match tells anything about the tokens. A job belongs to the digest of the token that
//! submitted it ([`Owner`]); the durable store keeps that digest, never the token.

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use sha2::{Digest, Sha256};

use super::AppState;
use super::error::ApiError;

/// The configured tokens, as digests.
#[derive(Clone, Debug)]
pub struct ApiTokens {
    digests: Vec<[u8; 32]>,
    /// Also require a token on /metrics (/healthz and /readyz always stay open for probes).
    pub protect_metrics: bool,
}

/// Who makes a request: the hex digest of its token, or None when authentication is off.
/// Put on every request by [`require_token`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Owner(pub Option<String>);

impl ApiTokens {
    /// Tokens from a comma-separated list and/or a file (one per line; blank lines and lines
    /// starting with `#` skipped). None when there are none, i.e. authentication off.
    pub fn from_sources(
        list: Option<&str>,
        file_text: Option<&str>,
        protect_metrics: bool,
    ) -> Result<Option<Self>, String> {
        let from_list = list.into_iter().flat_map(|l| l.split(','));
        let from_file = file_text
            .into_iter()
            .flat_map(str::lines)
            .filter(|l| !l.trim_start().starts_with('#'));
        let mut digests = Vec::new();
        for t in from_list.chain(from_file).map(str::trim) {
            if t.is_empty() {
                continue;
            }
            if t.len() < 16 || !t.bytes().all(|b| (0x21..=0x7e).contains(&b)) {
                return Err(
                    "every API token must be at least 16 visible ASCII characters (no spaces)"
                        .into(),
                );
            }
            digests.push(digest(t));
        }
        Ok((!digests.is_empty()).then_some(ApiTokens {
            digests,
            protect_metrics,
        }))
    }

    /// The owner for `token` if it is one of ours. Every digest is compared, each in
    /// constant time.
    pub fn owner_of(&self, token: &str) -> Option<String> {
        let d = digest(token);
        let mut found = 0u8;
        for k in &self.digests {
            found |= constant_time_eq(k, &d);
        }
        (found == 1).then(|| hex(&d))
    }

    fn protects(&self, path: &str) -> bool {
        path.starts_with("/v1/") || (self.protect_metrics && path == "/metrics")
    }
}

fn digest(token: &str) -> [u8; 32] {
    Sha256::digest(token.as_bytes()).into()
}

/// 1 if equal, 0 otherwise, touching every byte whatever the contents.
fn constant_time_eq(a: &[u8; 32], b: &[u8; 32]) -> u8 {
    let diff = a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y));
    // diff == 0 → 1, else 0, without a data-dependent branch
    (((diff as u16).wrapping_sub(1) >> 8) & 1) as u8
}

fn hex(d: &[u8; 32]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Checks `Authorization: Bearer <token>` on the protected paths when tokens are configured;
/// every request gets its [`Owner`].
pub async fn require_token(
    State(state): State<Arc<AppState>>,
    mut req: Request,
    next: Next,
) -> Response {
    let Some(tokens) = state
        .tokens
        .as_ref()
        .filter(|t| t.protects(req.uri().path()))
    else {
        req.extensions_mut().insert(Owner(None));
        return next.run(req).await;
    };
    let presented = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(bearer);
    match presented.map(|t| tokens.owner_of(t)) {
        Some(Some(owner)) => {
            req.extensions_mut().insert(Owner(Some(owner)));
            next.run(req).await
        }
        Some(None) => unauthorized(true),
        None => unauthorized(false),
    }
}

/// The token of an `Authorization: Bearer <token>` value (scheme case-insensitive).
fn bearer(v: &str) -> Option<&str> {
    let (scheme, token) = v.trim().split_once(' ')?;
    scheme
        .eq_ignore_ascii_case("bearer")
        .then(|| token.trim())
        .filter(|t| !t.is_empty())
}

fn unauthorized(presented: bool) -> Response {
    let (detail, challenge) = if presented {
        (
            "the bearer token is not one this service accepts",
            r#"Bearer realm="roadlux", error="invalid_token""#,
        )
    } else {
        (
            "this route needs `Authorization: Bearer <token>` (the service runs with ROADLUX_API_TOKENS)",
            r#"Bearer realm="roadlux""#,
        )
    };
    let mut res = ApiError::new(
        StatusCode::UNAUTHORIZED,
        "unauthorized",
        "Authentication required",
        detail,
    )
    .into_response();
    res.headers_mut().insert(
        header::WWW_AUTHENTICATE,
        HeaderValue::from_static(challenge),
    );
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: &str = "token-a-0123456789";
    const B: &str = "token-b-0123456789";

    #[test]
    fn a_listed_token_is_found_and_others_are_not() {
        let t = ApiTokens::from_sources(Some(&format!("{A}, {B}")), None, false)
            .unwrap()
            .unwrap();
        assert_eq!(t.owner_of(A), Some(hex(&digest(A))));
        assert_eq!(t.owner_of(B), Some(hex(&digest(B))));
        assert_ne!(t.owner_of(A), t.owner_of(B));
        assert_eq!(t.owner_of("token-c-0123456789"), None);
        assert_eq!(t.owner_of(&A[..A.len() - 1]), None);
    }

    #[test]
    fn the_owner_is_a_digest_not_the_token() {
        let t = ApiTokens::from_sources(None, Some("# comment\n\n  token-a-0123456789 \n"), false)
            .unwrap()
            .unwrap();
        let o = t.owner_of(A).unwrap();
        assert_eq!(o.len(), 64);
        assert!(!o.contains(A));
    }

    #[test]
    fn no_tokens_means_off_and_short_tokens_are_refused() {
        assert!(
            ApiTokens::from_sources(Some(" , "), None, false)
                .unwrap()
                .is_none()
        );
        assert!(
            ApiTokens::from_sources(None, None, false)
                .unwrap()
                .is_none()
        );
        assert!(ApiTokens::from_sources(Some("short"), None, false).is_err());
    }

    #[test]
    fn constant_time_eq_is_one_only_for_equal_digests() {
        let a = digest(A);
        let mut b = a;
        assert_eq!(constant_time_eq(&a, &b), 1);
        for i in [0, 17, 31] {
            b = a;
            b[i] ^= 0x80;
            assert_eq!(constant_time_eq(&a, &b), 0);
        }
    }

    #[test]
    fn bearer_scheme_is_case_insensitive_and_needs_a_token() {
        assert_eq!(bearer("Bearer abc"), Some("abc"));
        assert_eq!(bearer("bearer  abc "), Some("abc"));
        assert_eq!(bearer("Basic abc"), None);
        assert_eq!(bearer("Bearer "), None);
    }
}
