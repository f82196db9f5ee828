//! The access log: one INFO event per request (target [`TARGET`], message
//! "finished processing request") with the request id, method, URI, status and latency, and an
//! ERROR event "response failed" for 5xx answers. No span: the fields go on the event itself,
//! so the subscriber formats the line once (into its reused buffer) and writes it once.
//! `RUST_LOG=warn` (or `roadlux::access=warn`) turns the INFO line off. The line is written by
//! the outer middleware (`api::middleware::finish`), which takes the request's facts once for
//! the metrics, problem documents and this line.

use std::fmt;
use std::time::Duration;

use axum::extract::Request;
use axum::http::{HeaderValue, Method, Uri};
use axum::response::Response;

use crate::telemetry::REQUEST_ID_HEADER;

/// The events' target, for `RUST_LOG` directives.
pub const TARGET: &str = "roadlux::access";

/// What the line needs from the request, kept while it is answered (clones are reference
/// counts, no copies: `Uri` and header values are shared bytes). Taken by the outer
/// middleware (`api::middleware::finish`), which also counts the request from it and logs
/// the line once the answer is final.
pub(crate) struct Seen {
    pub(crate) request_id: Option<HeaderValue>,
    pub(crate) method: Method,
    pub(crate) uri: Uri,
}

impl Seen {
    pub(crate) fn of(req: &Request) -> Seen {
        Seen {
            request_id: req.headers().get(REQUEST_ID_HEADER).cloned(),
            method: req.method().clone(),
            uri: req.uri().clone(),
        }
    }

    pub(crate) fn log(&self, res: &Response, latency: Duration) {
        // The id is made by `telemetry::MakeRequestUuidV7` or is a client's that passed
        // `hygiene::safe_request_id`: plain ASCII; "-" if neither (as before).
        let request_id = self
            .request_id
            .as_ref()
            .and_then(|v| v.to_str().ok())
            .unwrap_or("-");
        let method = self.method.as_str();
        let uri = EscapedUri(&self.uri);
        let latency = Millis(latency);
        let status = res.status();
        tracing::info!(
            target: TARGET,
            %request_id,
            %method,
            %uri,
            status = status.as_u16(),
            %latency,
            "finished processing request"
        );
        if status.is_server_error() {
            tracing::error!(
                target: TARGET,
                %request_id,
                %method,
                %uri,
                status = status.as_u16(),
                %latency,
                "response failed"
            );
        }
    }
}

/// A duration as whole milliseconds, `"12 ms"` (the access line's former form).
pub struct Millis(pub Duration);

impl fmt::Display for Millis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ms", self.0.as_millis())
    }
}

/// A URI as written in the log: every byte outside printable ASCII, and `"` and `\`, as `%XX`
/// (RFC 3986 §2.1 percent-encoding), so a request target can neither end the line, nor open
/// or close a quoted value, nor carry terminal escapes. The request parser already refuses
/// control bytes and spaces; it lets `"` (in the path), `\`, `{`, `}` and UTF-8 through.
pub struct EscapedUri<'a>(pub &'a Uri);

impl fmt::Display for EscapedUri<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let u = self.0;
        if let Some(scheme) = u.scheme() {
            write_escaped(f, scheme.as_str())?;
            f.write_str("://")?;
        }
        if let Some(authority) = u.authority() {
            write_escaped(f, authority.as_str())?;
        }
        // as `Uri`'s own Display: the asterisk-form in absolute form has an empty path
        if u.authority().is_none() || u.path() != "*" {
            write_escaped(f, u.path())?;
        }
        if let Some(query) = u.query() {
            f.write_str("?")?;
            write_escaped(f, query)?;
        }
        Ok(())
    }
}

/// Whether a byte is written as it is.
fn plain(b: u8) -> bool {
    (0x21..=0x7e).contains(&b) && b != b'"' && b != b'\\'
}

/// `s` with every byte that is not [`plain`] as `%XX` (each byte of a multi-byte character
/// too); runs of plain bytes in one write.
fn write_escaped(f: &mut fmt::Formatter<'_>, s: &str) -> fmt::Result {
    let bytes = s.as_bytes();
    let mut start = 0;
    for (i, &b) in bytes.iter().enumerate() {
        if plain(b) {
            continue;
        }
        write_ascii(f, &bytes[start..i])?;
        write_ascii(f, &percent(b))?;
        start = i + 1;
    }
    write_ascii(f, &bytes[start..])
}

/// `%XX`, upper-case hexadecimal (RFC 3986 §2.1).
fn percent(b: u8) -> [u8; 3] {
    const HEX: &[u8; 16] = b"0123456789ABCDEF";
    [b'%', HEX[usize::from(b >> 4)], HEX[usize::from(b & 0xf)]]
}

/// Writes bytes that are ASCII ([`plain`] runs, [`percent`] codes); anything else (never
/// the case) as `?`, so that the writer cannot fail or split a character.
fn write_ascii(f: &mut fmt::Formatter<'_>, ascii: &[u8]) -> fmt::Result {
    f.write_str(std::str::from_utf8(ascii).unwrap_or("?"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn escaped(uri: &str) -> String {
        EscapedUri(&uri.parse::<Uri>().unwrap()).to_string()
    }

    #[test]
    fn ordinary_uris_are_written_as_they_are() {
        for u in [
            "/v1/evaluate",
            "/v1/jobs/0190f3a2-7b1c?wait=1&x=%20y",
            "*",
            "http://localhost:8080/healthz?a=b",
        ] {
            assert_eq!(escaped(u), u);
            assert_eq!(escaped(u), u.parse::<Uri>().unwrap().to_string());
        }
    }

    #[test]
    fn quotes_backslashes_and_non_ascii_are_percent_encoded() {
        // RFC 3986 §2.1: '"' = %22, '\' = %5C; UTF-8 "é" = C3 A9
        assert_eq!(escaped("/a\"b"), "/a%22b");
        assert_eq!(escaped("/a\\b?q=a\\b"), "/a%5Cb?q=a%5Cb");
        assert_eq!(escaped("/caf\u{e9}/x"), "/caf%C3%A9/x");
        assert_eq!(escaped("/\u{e9}\u{e9}"), "/%C3%A9%C3%A9");
        assert_eq!(escaped("/{\"k\":1}"), "/{%22k%22:1}");
    }

    #[test]
    fn control_bytes_would_be_percent_encoded() {
        // `Uri` refuses them, so the writer is tested on its own
        struct W(&'static str);
        impl fmt::Display for W {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write_escaped(f, self.0)
            }
        }
        assert_eq!(W("/a\r\nINFO x").to_string(), "/a%0D%0AINFO%20x");
        assert_eq!(W("\u{1b}[31m\u{7f}").to_string(), "%1B[31m%7F");
        assert_eq!(W("").to_string(), "");
    }

    /// A writer the test's subscriber writes into.
    #[derive(Clone, Default)]
    struct Captured(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

    impl std::io::Write for Captured {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl<'a> tracing_subscriber::fmt::MakeWriter<'a> for Captured {
        type Writer = Captured;
        fn make_writer(&'a self) -> Captured {
            self.clone()
        }
    }

    /// The lines logged for one answer of `status`, with `RUST_LOG`-style `filter`.
    fn logged(filter: &str, status: u16) -> Vec<String> {
        let out = Captured::default();
        let subscriber = tracing_subscriber::fmt()
            .with_env_filter(tracing_subscriber::EnvFilter::new(filter))
            .with_writer(out.clone())
            .with_ansi(false)
            .finish();
        tracing::subscriber::with_default(subscriber, || {
            let req = Request::builder()
                .method("POST")
                .uri("/v1/evaluate")
                .header(REQUEST_ID_HEADER, "rid-1")
                .body(axum::body::Body::empty())
                .unwrap();
            let res = Response::builder()
                .status(status)
                .body(axum::body::Body::empty())
                .unwrap();
            Seen::of(&req).log(&res, Duration::from_micros(7_400));
        });
        let text = String::from_utf8(out.0.lock().unwrap().clone()).unwrap();
        text.lines().map(str::to_string).collect()
    }

    fn has_fields(line: &str, status: u16) -> bool {
        [
            "request_id=rid-1",
            "method=POST",
            "uri=/v1/evaluate",
            &format!("status={status}"),
            "latency=7 ms",
        ]
        .iter()
        .all(|f| line.contains(f))
    }

    #[test]
    fn one_info_line_per_answer_and_an_error_line_for_a_5xx() {
        let ok = logged("info", 200);
        assert_eq!(ok.len(), 1, "{ok:?}");
        assert!(ok[0].contains(" INFO ") && ok[0].contains("finished processing request"));
        assert!(has_fields(&ok[0], 200), "{ok:?}");

        let failed = logged("info", 503);
        assert_eq!(failed.len(), 2, "{failed:?}");
        assert!(failed[0].contains(" INFO ") && has_fields(&failed[0], 503));
        assert!(failed[1].contains("ERROR") && failed[1].contains("response failed"));
        assert!(has_fields(&failed[1], 503), "{failed:?}");
    }

    #[test]
    fn warn_level_keeps_only_the_error_line() {
        assert!(logged("warn", 200).is_empty());
        assert!(logged("warn", 404).is_empty());
        let failed = logged("warn", 500);
        assert_eq!(failed.len(), 1, "{failed:?}");
        assert!(failed[0].contains("response failed") && has_fields(&failed[0], 500));
        assert!(logged("info,roadlux::access=warn", 200).is_empty());
    }

    #[test]
    fn latency_in_whole_milliseconds() {
        assert_eq!(Millis(Duration::from_micros(12_999)).to_string(), "12 ms");
        assert_eq!(Millis(Duration::from_micros(999)).to_string(), "0 ms");
    }
}
