//! Connections over real sockets: the header-read timeout, the connection cap, the bounded
//! graceful shutdown and the 413 that reaches a client sending a large body (ARCHITECTURE.md,
//! "Connections").

mod http_support;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use http_support::Server;

fn addr(s: &Server) -> String {
    s.base.trim_start_matches("http://").to_string()
}

/// A connection that sent the start of a request head and nothing more.
fn half_sent(addr: &str) -> TcpStream {
    let mut c = TcpStream::connect(addr).expect("connect");
    c.write_all(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n")
        .expect("write");
    c
}

/// True once the server closed `c` (end of file or reset), false if it stayed open for `wait`.
fn closed_within(c: &mut TcpStream, wait: Duration) -> bool {
    c.set_read_timeout(Some(wait)).unwrap();
    let mut buf = [0u8; 256];
    loop {
        match c.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => continue,
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => return true,
            Err(_) => return false,
        }
    }
}

/// Status line and body of one raw request on a fresh connection.
fn raw_get(addr: &str, path: &str) -> String {
    let mut c = TcpStream::connect(addr).expect("connect");
    c.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(
        c,
        "GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut out = Vec::new();
    let _ = c.read_to_end(&mut out);
    String::from_utf8_lossy(&out).into_owned()
}

#[tokio::test]
async fn a_thousand_half_sent_requests_leave_healthz_answering_and_are_closed_after_the_timeout() {
    let s = Server::start_with(&[("ROADLUX_HEADER_READ_TIMEOUT_S", "2")]);
    let a = addr(&s);
    let opened = Instant::now();
    let mut slow: Vec<TcpStream> = (0..1000).map(|_| half_sent(&a)).collect();
    let res = s.get("/healthz").send().await.expect("healthz answers");
    assert_eq!(res.status(), 200);
    // Still open well before the timeout: the server waits for the rest of the head.
    if opened.elapsed() < Duration::from_secs(1) {
        assert!(
            !closed_within(&mut slow[0], Duration::from_millis(500)),
            "a half-sent request was closed before the header-read timeout"
        );
    }
    let still_open = slow
        .iter_mut()
        .map(|c| closed_within(c, Duration::from_secs(8)))
        .filter(|closed| !closed)
        .count();
    assert_eq!(still_open, 0, "connections still open after the timeout");
    // A fresh connection: the client's pooled one was idle longer than the timeout, and closed.
    let ok = raw_get(&a, "/healthz");
    assert!(ok.starts_with("HTTP/1.1 200"), "{ok:?}");
}

#[tokio::test]
async fn a_connection_above_the_cap_is_refused_with_503_and_healthz_answers_once_slots_free() {
    let s = Server::start_with(&[
        ("ROADLUX_MAX_CONNECTIONS", "20"),
        ("ROADLUX_HEADER_READ_TIMEOUT_S", "2"),
    ]);
    let a = addr(&s);
    let slow: Vec<TcpStream> = (0..20).map(|_| half_sent(&a)).collect();
    std::thread::sleep(Duration::from_millis(300));
    let refused = raw_get(&a, "/healthz");
    assert!(
        refused.starts_with("HTTP/1.1 503"),
        "above the cap: {refused:?}"
    );
    assert!(refused.contains("application/problem+json"), "{refused}");
    assert!(refused.contains("too-many-connections"), "{refused}");
    // The slow clients lose their slots at the header-read timeout.
    std::thread::sleep(Duration::from_secs(3));
    let ok = raw_get(&a, "/healthz");
    assert!(ok.starts_with("HTTP/1.1 200"), "after the timeout: {ok:?}");
    assert!(s.metric("roadlux_connections_refused_total").await >= Some(1.0));
    assert_eq!(s.metric("roadlux_connections_max").await, Some(20.0));
    drop(slow);
}

#[tokio::test]
async fn shutdown_with_slow_clients_open_exits_within_the_grace_period() {
    let mut s = Server::start_with(&[
        ("ROADLUX_HEADER_READ_TIMEOUT_S", "60"),
        ("ROADLUX_REQUEST_TIMEOUT_S", "60"),
        ("ROADLUX_SHUTDOWN_GRACE_S", "1"),
    ]);
    let a = addr(&s);
    let _head = half_sent(&a);
    // A request in flight whose body never comes: its handler waits for the body.
    let mut body = TcpStream::connect(&a).unwrap();
    body.write_all(
        b"POST /v1/evaluate HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n{\"a\"",
    )
    .unwrap();
    // An idle keep-alive connection after one answered request.
    let mut idle = TcpStream::connect(&a).unwrap();
    idle.write_all(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        .unwrap();
    let mut buf = [0u8; 512];
    assert!(idle.read(&mut buf).unwrap() > 0);
    std::thread::sleep(Duration::from_millis(200));
    let t0 = Instant::now();
    let status = s.terminate(Duration::from_secs(20)).expect("exited");
    let took = t0.elapsed();
    assert!(status.success(), "{status:?}");
    assert!(
        took < Duration::from_secs(4),
        "exit took {took:?} with a 1 s grace period"
    );
}

/// Sends a `len`-byte body to `path` from a thread of its own while this thread reads the
/// answer; returns the answer and the writer's error, if the connection was reset under it.
fn upload_while_reading(
    addr: &str,
    path: &str,
    content_type: &str,
    len: usize,
) -> (String, Option<std::io::Error>) {
    let mut c = TcpStream::connect(addr).expect("connect");
    c.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    write!(
        c,
        "POST {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: {content_type}\r\nContent-Length: {len}\r\n\r\n"
    )
    .unwrap();
    let mut w = c.try_clone().unwrap();
    let writer = std::thread::spawn(move || {
        let chunk = vec![b'x'; 64 * 1024];
        let mut left = len;
        while left > 0 {
            let n = left.min(chunk.len());
            w.write_all(&chunk[..n])?;
            left -= n;
        }
        Ok::<_, std::io::Error>(())
    });
    let mut out = Vec::new();
    let read = c.read_to_end(&mut out);
    let wrote = writer.join().unwrap();
    let answer = String::from_utf8_lossy(&out).into_owned();
    (
        answer,
        read.err().or(wrote.err()).filter(|e| {
            matches!(
                e.kind(),
                std::io::ErrorKind::ConnectionReset | std::io::ErrorKind::BrokenPipe
            )
        }),
    )
}

#[tokio::test]
async fn a_100_mb_upload_reads_its_413_without_a_connection_reset() {
    let s = Server::start();
    let a = addr(&s);
    for (path, ct) in [
        ("/v1/photometry", "text/plain"),
        ("/v1/surfaces", "text/plain"),
        ("/v1/evaluate", "application/json"),
    ] {
        let (answer, reset) = upload_while_reading(&a, path, ct, 100 * 1024 * 1024);
        assert!(
            reset.is_none(),
            "{path}: connection reset: {reset:?}; read {answer:?}"
        );
        assert!(answer.starts_with("HTTP/1.1 413"), "{path}: {answer:?}");
        assert!(
            answer.contains("application/problem+json"),
            "{path}: {answer}"
        );
        let body = &answer[answer.find("\r\n\r\n").unwrap() + 4..];
        let v: serde_json::Value = serde_json::from_str(body).expect("problem+json body");
        assert_eq!(v["status"], 413, "{path}: {body}");
    }
    assert_eq!(s.get("/healthz").send().await.unwrap().status(), 200);
}

#[tokio::test]
async fn a_client_that_reads_only_after_sending_100_mb_still_gets_its_413() {
    let s = Server::start();
    let mut c = TcpStream::connect(addr(&s)).unwrap();
    c.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let len = 100 * 1024 * 1024;
    write!(
        c,
        "POST /v1/photometry HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: text/plain\r\nContent-Length: {len}\r\n\r\n"
    )
    .unwrap();
    let chunk = vec![b'x'; 64 * 1024];
    for _ in 0..len / chunk.len() {
        c.write_all(&chunk)
            .expect("the server reads the whole body");
    }
    let mut out = Vec::new();
    c.read_to_end(&mut out).expect("no reset");
    let answer = String::from_utf8_lossy(&out);
    assert!(answer.starts_with("HTTP/1.1 413"), "{answer:?}");
    assert!(
        answer.contains("urn:roadlux:problem:body-too-large"),
        "{answer}"
    );
}
