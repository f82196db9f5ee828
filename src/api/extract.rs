//! Body extractors whose rejections are problem+json: malformed JSON is 400, a JSON value of
//! the wrong type or a missing field is 422 with the JSON path, an oversized body is 413.

use axum::body::Bytes;
use axum::extract::{FromRequest, Request};
use axum::http::{StatusCode, header};
use serde::de::DeserializeOwned;
use serde_json::error::Category;

use super::error::{ApiError, FieldError, json_path};

/// The configured body limit, put on every request so rejections can state it.
#[derive(Clone, Copy, Debug)]
pub struct BodyLimit(pub usize);

/// A JSON body deserialised with JSON paths in its errors.
pub struct ApiJson<T>(pub T);

/// Bodies from this many bytes are parsed on tokio's blocking threads: the example's body
/// costs ≈ 2.5–3 µs per kB to parse (docs/PERFORMANCE.md, "HTTP throughput"), so a 4 MiB one
/// would hold an I/O thread, and every connection on it, for ≈ 10 ms; on 2 cores there is
/// one.
pub const PARSE_OFF_THREAD_BYTES: usize = 64 * 1024;

impl<S: Send + Sync, T: DeserializeOwned + Send + 'static> FromRequest<S> for ApiJson<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        // A JSON body needs its media type: a browser can send text/plain or no type at all
        // cross-origin without a CORS pre-flight, application/json it cannot.
        let ct = req
            .headers()
            .get(header::CONTENT_TYPE)
            .map(|v| v.to_str().unwrap_or("").to_ascii_lowercase());
        let essence = ct
            .as_deref()
            .map(|c| c.split(';').next().unwrap_or("").trim().to_string());
        if !essence
            .as_deref()
            .is_some_and(|e| e == "application/json" || e.ends_with("+json"))
        {
            let got = essence.map_or_else(|| "no Content-Type".to_string(), |e| format!("`{e}`"));
            return Err(ApiError::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported-media-type",
                "Unsupported media type",
                format!("the body must be JSON (Content-Type: application/json), got {got}"),
            ));
        }
        let RawBody(bytes) = RawBody::from_request(req, state).await?;
        parse_json_body(bytes).await.map(ApiJson)
    }
}

/// [`parse_json`] here for a small body, on a blocking thread from
/// [`PARSE_OFF_THREAD_BYTES`] on: the same value or the same problem either way.
pub async fn parse_json_body<T: DeserializeOwned + Send + 'static>(
    bytes: Bytes,
) -> Result<T, ApiError> {
    if bytes.len() < PARSE_OFF_THREAD_BYTES {
        return parse_json(&bytes);
    }
    match tokio::task::spawn_blocking(move || parse_json(&bytes)).await {
        Ok(r) => r,
        Err(e) => Err(ApiError::internal(format!(
            "the request body could not be parsed: {e}"
        ))),
    }
}

/// Deserialises `bytes`, classifying errors the way the API documents them. A valid body is
/// read once without path tracking (serde_path_to_error keeps a path segment per key and
/// element); only a body that fails is read again, tracked, for the error and its path, so the
/// value and the problem are those of [`parse_json_tracked`].
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    match serde_json::from_slice(bytes) {
        Ok(v) => Ok(v),
        Err(_) => parse_json_tracked(bytes),
    }
}

/// [`parse_json`] with the JSON path tracked throughout (the error's path).
fn parse_json_tracked<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value: T = match serde_path_to_error::deserialize(&mut de) {
        Ok(v) => v,
        Err(e) => {
            let path = json_path(e.path());
            let inner = e.into_inner();
            // A syntax error of a body that is valid JSON comes from a field's own deserializer
            // (a value of the wrong shape inside it): a 422 naming the field, never a 400.
            let valid_json = serde_json::from_slice::<serde::de::IgnoredAny>(bytes).is_ok();
            return Err(match inner.classify() {
                Category::Syntax | Category::Eof | Category::Io if !valid_json => malformed(&inner),
                _ => ApiError::invalid(
                    "The request body has a field of the wrong type or a missing field",
                    vec![FieldError::new(path, strip_position(&inner.to_string()))],
                ),
            });
        }
    };
    de.end().map_err(|e| malformed(&e))?;
    Ok(value)
}

fn malformed(e: &serde_json::Error) -> ApiError {
    ApiError::new(
        StatusCode::BAD_REQUEST,
        "malformed-json",
        "The request body is not valid JSON",
        format!(
            "malformed JSON at line {} column {}: {}",
            e.line(),
            e.column(),
            strip_position(&e.to_string())
        ),
    )
}

/// serde_json appends " at line L column C"; the path says more, so drop it from field errors,
/// and name Rust types in words.
fn strip_position(msg: &str) -> String {
    let m = match msg.rfind(" at line ") {
        Some(i) => &msg[..i],
        None => msg,
    };
    m.replace("expected f64", "expected a number")
        .replace("expected usize", "expected a whole number ≥ 0")
        .replace("expected u64", "expected a whole number ≥ 0")
        .replace("expected i64", "expected a whole number")
        .replace("expected a boolean", "expected true or false")
}

/// The raw body bytes, with the body limit turned into a 413 problem.
pub struct RawBody(pub Bytes);

impl<S: Send + Sync> FromRequest<S> for RawBody {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        let limit = req
            .extensions()
            .get::<BodyLimit>()
            .map(|b| b.0)
            .unwrap_or(0);
        match Bytes::from_request(req, state).await {
            Ok(b) => Ok(RawBody(b)),
            Err(rej) if rej.status() == StatusCode::PAYLOAD_TOO_LARGE => {
                Err(ApiError::from_status(StatusCode::PAYLOAD_TOO_LARGE, limit))
            }
            Err(rej) => Err(ApiError::new(
                StatusCode::BAD_REQUEST,
                "bad-body",
                "The request body could not be read",
                rej.body_text(),
            )),
        }
    }
}

/// Text of an uploaded file. Photometry files in the wild are often Latin-1 / Windows-1252,
/// so bytes that are not UTF-8 are read as Latin-1 rather than rejected.
pub fn decode_text(bytes: &[u8]) -> String {
    match std::str::from_utf8(bytes) {
        Ok(s) => s.strip_prefix('\u{feff}').unwrap_or(s).to_string(),
        Err(_) => bytes.iter().map(|&b| b as char).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Deserialize, Debug)]
    #[allow(dead_code)]
    struct Strip {
        width: f64,
    }
    #[derive(Deserialize, Debug)]
    #[allow(dead_code)]
    struct Body {
        profile: Vec<Strip>,
    }

    #[test]
    fn wrong_type_names_the_path() {
        let e = parse_json::<Body>(br#"{"profile":[{"width":1},{"width":"wide"}]}"#).unwrap_err();
        assert_eq!(e.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(e.problem.errors[0].path, "profile[1].width");
    }

    #[test]
    fn syntax_error_is_400() {
        let e = parse_json::<Body>(b"{\"profile\": [").unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
        let e = parse_json::<Body>(br#"{"profile": []} trailing"#).unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
    }

    /// A body above the threshold is parsed on a blocking thread: the same value, and the
    /// same problem with the same JSON path, as the direct parse.
    #[tokio::test]
    async fn a_large_body_parses_as_a_small_one() {
        let pad = "0.5,".repeat(PARSE_OFF_THREAD_BYTES / 4);
        let wide = format!(r#"{{"pad":[{pad}1],"profile":[{{"width":2}}]}}"#);
        assert!(wide.len() >= PARSE_OFF_THREAD_BYTES);
        #[derive(Deserialize, Debug)]
        struct Padded {
            pad: Vec<f64>,
            profile: Vec<Strip>,
        }
        let v: Padded = parse_json_body(Bytes::from(wide)).await.unwrap();
        assert_eq!(
            (v.pad.len(), v.profile[0].width),
            (PARSE_OFF_THREAD_BYTES / 4 + 1, 2.0)
        );

        let bad = format!(r#"{{"pad":[{pad}1],"profile":[{{"width":"wide"}}]}}"#);
        let off = parse_json_body::<Padded>(Bytes::from(bad.clone()))
            .await
            .unwrap_err();
        let here = parse_json::<Padded>(bad.as_bytes()).unwrap_err();
        assert_eq!(off.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(off.problem.errors[0].path, "profile[0].width");
        assert_eq!(off.problem.errors, here.problem.errors);

        let broken = format!(r#"{{"pad":[{pad}"#);
        let e = parse_json_body::<Padded>(Bytes::from(broken))
            .await
            .unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
    }

    /// The untracked first reading gives the value of the tracked one: the example scheme,
    /// field for field (`Debug`), and both refuse the same bad bodies alike.
    #[test]
    fn untracked_and_tracked_readings_agree() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/two-lane-m-class.json"
        );
        let body = std::fs::read(path).unwrap();
        type Scheme = crate::api::dto::scheme::SchemeRequest;
        let fast: Scheme = parse_json(&body).unwrap();
        let tracked: Scheme = parse_json_tracked(&body).unwrap();
        assert_eq!(format!("{fast:?}"), format!("{tracked:?}"));
        let direct: Scheme = serde_json::from_slice(&body).unwrap();
        assert_eq!(format!("{fast:?}"), format!("{direct:?}"));
        for bad in [
            &br#"{"profile":[{"width":1},{"width":"wide"}]}"#[..],
            b"{\"profile\": [",
            br#"{"profile": []} trailing"#,
        ] {
            let a = parse_json::<Body>(bad).unwrap_err();
            let b = parse_json_tracked::<Body>(bad).unwrap_err();
            assert_eq!((a.status, &a.problem.errors), (b.status, &b.problem.errors));
            assert_eq!(a.problem.detail, b.problem.detail);
        }
    }

    #[test]
    fn latin1_is_decoded() {
        assert_eq!(decode_text(b"Stra\xdfe"), "Straße");
        assert_eq!(decode_text("Straße".as_bytes()), "Straße");
    }
}
