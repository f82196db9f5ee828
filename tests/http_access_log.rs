//! Black-box tests of the access log: one line per request with the request id, method, URI,
//! status and latency, in text and JSON log modes; a hostile URI cannot break the line; the
//! line is an INFO event, so `RUST_LOG=warn` removes it.

mod http_support;

use std::io::{Read, Write};
use std::time::Duration;

use http_support::Server;

/// Starts a server with these log settings, lets `requests` run against it, stops it (so
/// every line it wrote has been read) and returns its stderr.
async fn stderr_after<F, Fut>(env: &[(&str, &str)], requests: F) -> String
where
    F: FnOnce(String) -> Fut,
    Fut: std::future::Future<Output = ()>,
{
    let mut s = Server::start_with(env);
    requests(s.base.clone()).await;
    let status = s
        .terminate(Duration::from_secs(10))
        .expect("exits on SIGTERM");
    assert!(status.success(), "{status:?}");
    s.stderr()
}

/// The lines that mention `needle`.
fn lines_with<'a>(log: &'a str, needle: &str) -> Vec<&'a str> {
    log.lines().filter(|l| l.contains(needle)).collect()
}

/// Sends one raw HTTP/1.1 request (bytes as given) and returns the status line.
fn raw_request(base: &str, target: &[u8], request_id: &str) -> String {
    let addr = base.strip_prefix("http://").unwrap();
    let mut c = std::net::TcpStream::connect(addr).unwrap();
    c.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let mut req = b"GET ".to_vec();
    req.extend_from_slice(target);
    req.extend_from_slice(
        format!(
            " HTTP/1.1\r\nhost: 127.0.0.1\r\nx-request-id: {request_id}\r\nconnection: close\r\n\r\n"
        )
        .as_bytes(),
    );
    c.write_all(&req).unwrap();
    let mut answer = Vec::new();
    let _ = c.read_to_end(&mut answer);
    String::from_utf8_lossy(&answer)
        .lines()
        .next()
        .unwrap_or("")
        .to_string()
}

#[tokio::test]
async fn text_mode_one_line_per_request_with_every_field() {
    let log = stderr_after(&[("RUST_LOG", "info")], |base| async move {
        let c = reqwest::Client::new();
        let r = c
            .get(format!("{base}/healthz?probe=1"))
            .header("x-request-id", "access-text-1")
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        let r = c
            .post(format!("{base}/v1/nothing"))
            .header("x-request-id", "access-text-2")
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 404);
    })
    .await;
    let first = lines_with(&log, "access-text-1");
    assert_eq!(first.len(), 1, "{log}");
    let line = first[0];
    for part in [
        " INFO ",
        "finished processing request",
        "request_id=access-text-1",
        "method=GET",
        "uri=/healthz?probe=1",
        "status=200",
    ] {
        assert!(line.contains(part), "{part:?} missing in {line}");
    }
    // `latency=N ms`, whole milliseconds
    let latency = line
        .split("latency=")
        .nth(1)
        .and_then(|rest| rest.split_once(" ms"))
        .unwrap_or_else(|| panic!("no latency in {line}"));
    assert!(latency.0.parse::<u64>().is_ok(), "latency in {line}");
    let second = lines_with(&log, "access-text-2");
    assert_eq!(second.len(), 1, "{log}");
    for part in ["method=POST", "uri=/v1/nothing", "status=404"] {
        assert!(
            second[0].contains(part),
            "{part:?} missing in {}",
            second[0]
        );
    }
}

#[tokio::test]
async fn json_mode_one_object_per_request_with_the_same_field_names() {
    let env = [("RUST_LOG", "info"), ("ROADLUX_LOG_FORMAT", "json")];
    let log = stderr_after(&env, |base| async move {
        let r = reqwest::Client::new()
            .get(format!("{base}/readyz"))
            .header("x-request-id", "access-json-1")
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
    })
    .await;
    for line in log.lines() {
        serde_json::from_str::<serde_json::Value>(line)
            .unwrap_or_else(|e| panic!("not a JSON line ({e}): {line}"));
    }
    let lines = lines_with(&log, "access-json-1");
    assert_eq!(lines.len(), 1, "{log}");
    let v: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    assert_eq!(v["level"], "INFO");
    assert_eq!(v["message"], "finished processing request");
    assert_eq!(v["request_id"], "access-json-1");
    assert_eq!(v["method"], "GET");
    assert_eq!(v["uri"], "/readyz");
    assert_eq!(v["status"], 200);
    let latency = v["latency"].as_str().unwrap_or_else(|| panic!("{v}"));
    let ms = latency.strip_suffix(" ms").unwrap_or_else(|| panic!("{v}"));
    assert!(ms.parse::<u64>().is_ok(), "{v}");
    assert!(v["timestamp"].is_string(), "{v}");
}

/// The request parser lets quotes (in the path), backslashes and raw UTF-8 through in a
/// request target: they are percent-encoded in both log modes, so a line stays one line (and one
/// JSON object) and the URI cannot open or close a quoted value.
#[tokio::test]
async fn a_hostile_uri_is_percent_encoded() {
    let target: &[u8] = b"/v1/a\"b\\c/caf\xC3\xA9/{x}?q=a\\b%20";
    let expected = "/v1/a%22b%5Cc/caf%C3%A9/{x}?q=a%5Cb%20";
    for json in [false, true] {
        let mut env = vec![("RUST_LOG", "info")];
        if json {
            env.push(("ROADLUX_LOG_FORMAT", "json"));
        }
        let log = stderr_after(&env, |base| async move {
            let status =
                tokio::task::spawn_blocking(move || raw_request(&base, target, "access-hostile-1"))
                    .await
                    .unwrap();
            assert!(status.starts_with("HTTP/1.1 4"), "{status}");
        })
        .await;
        let lines = lines_with(&log, "access-hostile-1");
        assert_eq!(lines.len(), 1, "{log}");
        if json {
            let v: serde_json::Value = serde_json::from_str(lines[0])
                .unwrap_or_else(|e| panic!("not JSON ({e}): {}", lines[0]));
            assert_eq!(v["uri"], expected, "{v}");
        } else {
            assert!(
                lines[0].contains(&format!("uri={expected} ")),
                "{}",
                lines[0]
            );
            assert!(!lines[0].contains('"'), "{}", lines[0]);
        }
    }
}

#[tokio::test]
async fn warn_level_writes_no_access_line() {
    let log = stderr_after(&[("RUST_LOG", "warn")], |base| async move {
        let c = reqwest::Client::new();
        for path in ["/healthz", "/v1/nothing"] {
            let r = c
                .get(format!("{base}{path}"))
                .header("x-request-id", "access-quiet-1")
                .send()
                .await
                .unwrap();
            assert!(r.status() == 200 || r.status() == 404);
        }
    })
    .await;
    assert!(lines_with(&log, "access-quiet-1").is_empty(), "{log}");
    assert!(!log.contains("finished processing request"), "{log}");
}
