//! Logging set-up (tracing; text or one-JSON-object-per-line) and request ids.

use axum::http::{HeaderName, Request};
use tower_http::request_id::{MakeRequestId, RequestId};
use tracing_subscriber::EnvFilter;
use tracing_subscriber::fmt::format::Writer;
use tracing_subscriber::fmt::time::{FormatTime, SystemTime};

use crate::config::LogFormat;

/// Header carrying the request id; a client-supplied value is kept, otherwise one is made.
pub const REQUEST_ID_HEADER: HeaderName = HeaderName::from_static("x-request-id");

/// Installs the global subscriber. Level from `RUST_LOG` (default `info`). Safe to call twice
/// (the second call is ignored), which tests that start several servers rely on.
pub fn init(format: LogFormat) {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    use std::io::IsTerminal;
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr);
    let _ = match format {
        LogFormat::Json => builder
            .json()
            .flatten_event(true)
            .with_current_span(true)
            .with_span_list(false)
            .try_init(),
        LogFormat::Text => builder.try_init(),
    };
}

/// The line on stdout that announces the address (tests and scripts read it to learn the
/// port): `roadlux listening on URL`, or in JSON mode one JSON object shaped like the log
/// lines, with the same message and the address in `url`.
pub fn listening_line(format: LogFormat, url: &str) -> String {
    let message = format!("roadlux listening on {url}");
    match format {
        LogFormat::Text => message,
        LogFormat::Json => {
            let mut timestamp = String::new();
            let _ = SystemTime.format_time(&mut Writer::new(&mut timestamp));
            serde_json::json!({
                "timestamp": timestamp,
                "level": "INFO",
                "message": message,
                "url": url,
                "target": module_path!(),
            })
            .to_string()
        }
    }
}

/// Reports an error that stops the service: a plain `roadlux: …` line on stderr, or in JSON
/// mode an ERROR log line (the subscriber of [`init`] writes it to stderr as JSON).
pub fn fatal(format: LogFormat, error: &str) {
    match format {
        LogFormat::Text => eprintln!("roadlux: {error}"),
        LogFormat::Json => tracing::error!(error = %error, "roadlux stopped"),
    }
}

/// Request ids are UUID v7: unique without coordination and sortable by time in log searches.
#[derive(Clone, Copy, Default)]
pub struct MakeRequestUuidV7;

impl MakeRequestId for MakeRequestUuidV7 {
    fn make_request_id<B>(&mut self, _request: &Request<B>) -> Option<RequestId> {
        let id = uuid::Uuid::now_v7().to_string();
        id.parse().ok().map(RequestId::new)
    }
}
