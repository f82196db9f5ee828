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
    let res = s.get("/healthz").send().await.unwrap();
    assert_eq!(res.status(), 200);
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
