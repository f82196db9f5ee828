//! The accept loop: HTTP/1.1 connections with a header-read timeout, a cap on open connections
//! and a bounded graceful shutdown (ARCHITECTURE.md, "Connections").
//!
//! - A connection must deliver a complete request head within `header_read_timeout` after it
//!   opens or after its previous response (so an idle keep-alive connection is closed after the
//!   same time); otherwise it is closed without an answer.
//! - At most `max_connections` are served at once. A connection above the cap is answered at
//!   once with 503 problem+json (`Retry-After: 1`) and closed: it is refused, not queued, so a
//!   client (a health check) learns the state within a round trip instead of waiting behind
//!   slow clients; slots held by half-sent requests free within the header-read timeout.
//! - A request body the answer did not need (413, 415, …) is read and thrown away for a while
//!   after the answer, so the connection closes cleanly and the client reads the answer.
//! - On shutdown the listener closes, idle connections close at once, requests in flight get
//!   up to `grace` to finish; then every remaining connection is dropped.

use std::convert::Infallible;
use std::future::Future;
use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::Duration;

use axum::Router;
use axum::extract::Request;
use axum::http::{HeaderValue, header};
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Semaphore, watch};
use tokio::task::JoinSet;
use tower::ServiceExt;

/// How connections are limited; the values come from `config::ConnectionLimits`.
#[derive(Clone, Copy, Debug)]
pub struct ConnectionPolicy {
    pub header_read_timeout: Duration,
    pub max_connections: usize,
    pub grace: Duration,
}

/// Connection counters for /metrics.
#[derive(Default)]
pub struct ConnectionStats {
    pub open: AtomicU64,
    pub refused: AtomicU64,
    pub max: AtomicU64,
}

/// Refusals answered at once; a flood beyond this many is closed without an answer.
const MAX_REFUSALS_IN_FLIGHT: usize = 64;

/// How long a refusal waits to write its answer and to see the client's request go by.
const REFUSAL_LINGER: Duration = Duration::from_secs(1);

/// Serves `app` on `listener` until `shutdown` resolves, then closes connections as described
/// in the module documentation.
pub async fn serve(
    listener: TcpListener,
    app: Router,
    policy: ConnectionPolicy,
    stats: Arc<ConnectionStats>,
    shutdown: impl Future<Output = ()> + Send + 'static,
) {
    stats
        .max
        .store(policy.max_connections as u64, Ordering::Relaxed);
    let slots = Arc::new(Semaphore::new(policy.max_connections));
    let refusals = Arc::new(Semaphore::new(MAX_REFUSALS_IN_FLIGHT));
    let (closing_tx, closing_rx) = watch::channel(false);
    let mut tasks = JoinSet::new();
    let mut shutdown = std::pin::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            accepted = listener.accept() => {
                let Some((stream, peer)) = accepted_or_pause(accepted).await else { continue };
                if let Ok(slot) = slots.clone().try_acquire_owned() {
                    let conn = serve_one(stream, peer, app.clone(), policy, stats.clone(), closing_rx.clone());
                    tasks.spawn(async move { conn.await; drop(slot) });
                } else {
                    stats.refused.fetch_add(1, Ordering::Relaxed);
                    if let Ok(r) = refusals.clone().try_acquire_owned() {
                        tasks.spawn(async move { refuse(stream).await; drop(r) });
                    }
                }
            }
            Some(_) = tasks.join_next(), if !tasks.is_empty() => {}
        }
    }
    drop(listener);
    let _ = closing_tx.send(true);
    let drained = tokio::time::timeout(policy.grace, async {
        while tasks.join_next().await.is_some() {}
    })
    .await;
    if drained.is_err() {
        tracing::info!(
            connections = tasks.len(),
            "shutdown: grace period over, closing the remaining connections"
        );
        tasks.shutdown().await;
    }
}

/// The accepted connection, or None after an accept error (too many open files: pause briefly
/// so the loop does not spin; a per-connection error: go on at once).
async fn accepted_or_pause(
    r: std::io::Result<(TcpStream, SocketAddr)>,
) -> Option<(TcpStream, SocketAddr)> {
    match r {
        Ok(x) => Some(x),
        Err(e) => {
            use std::io::ErrorKind::*;
            if !matches!(e.kind(), ConnectionAborted | ConnectionReset | Interrupted) {
                tracing::warn!(error = %e, "accept failed; pausing 100 ms");
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
            None
        }
    }
}

/// One HTTP/1.1 connection with the header-read timeout, shut down gracefully once `closing`.
async fn serve_one(
    stream: TcpStream,
    peer: SocketAddr,
    app: Router,
    policy: ConnectionPolicy,
    stats: Arc<ConnectionStats>,
    mut closing: watch::Receiver<bool>,
) {
    let _ = stream.set_nodelay(true);
    stats.open.fetch_add(1, Ordering::Relaxed);
    let service = hyper::service::service_fn(move |req: Request<Incoming>| {
        let app = app.clone();
        async move {
            let left = Arc::new(Mutex::new(None));
            let req = req.map(|b| {
                axum::body::Body::new(Watched {
                    inner: Some(b),
                    left: left.clone(),
                })
            });
            let mut res = app.oneshot(req).await.unwrap_or_else(|e| match e {});
            let unread = left.lock().unwrap_or_else(|p| p.into_inner()).take();
            if let Some(body) = unread {
                res.headers_mut()
                    .insert(header::CONNECTION, HeaderValue::from_static("close"));
                tokio::spawn(drain(body));
            }
            Ok::<_, Infallible>(res)
        }
    });
    let mut builder = hyper::server::conn::http1::Builder::new();
    builder
        .timer(TokioTimer::new())
        .header_read_timeout(policy.header_read_timeout);
    let conn = builder.serve_connection(TokioIo::new(stream), service);
    let mut conn = std::pin::pin!(conn);
    let mut closing_seen = *closing.borrow();
    if closing_seen {
        conn.as_mut().graceful_shutdown();
    }
    loop {
        tokio::select! {
            r = conn.as_mut() => {
                if let Err(e) = r {
                    tracing::debug!(%peer, error = %e, "connection ended");
                }
                break;
            }
            changed = closing.changed(), if !closing_seen => {
                closing_seen = true;
                if changed.is_ok() {
                    conn.as_mut().graceful_shutdown();
                }
            }
        }
    }
    stats.open.fetch_sub(1, Ordering::Relaxed);
}

/// Longest time, and most bytes, read and thrown away from a request body the answer did not
/// need (a 413, 415 or 404 before the body was read).
const LINGER: Duration = Duration::from_secs(10);
const LINGER_BYTES: u64 = 1 << 30;

/// A request body that hands itself back (`left`) when it is dropped before its end, so that
/// the rest can be drained: closing a socket with unread data resets the connection, and the
/// client, still sending, may lose the answer (a 413 for a 100 MB upload).
struct Watched {
    inner: Option<Incoming>,
    left: Arc<Mutex<Option<Incoming>>>,
}

impl http_body::Body for Watched {
    type Data = axum::body::Bytes;
    type Error = hyper::Error;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<http_body::Frame<Self::Data>, Self::Error>>> {
        let this = self.get_mut();
        let Some(b) = this.inner.as_mut() else {
            return Poll::Ready(None);
        };
        let r = Pin::new(b).poll_frame(cx);
        if matches!(r, Poll::Ready(None) | Poll::Ready(Some(Err(_)))) {
            this.inner = None;
        }
        r
    }

    fn is_end_stream(&self) -> bool {
        self.inner.as_ref().is_none_or(|b| b.is_end_stream())
    }

    fn size_hint(&self) -> http_body::SizeHint {
        self.inner
            .as_ref()
            .map_or_else(|| http_body::SizeHint::with_exact(0), |b| b.size_hint())
    }
}

impl Drop for Watched {
    fn drop(&mut self) {
        use http_body::Body as _;
        if let Some(b) = self.inner.take().filter(|b| !b.is_end_stream()) {
            *self.left.lock().unwrap_or_else(|p| p.into_inner()) = Some(b);
        }
    }
}

/// Reads and discards the rest of `body` (at most [`LINGER`] and [`LINGER_BYTES`]); the
/// connection then closes after its answer without a reset.
async fn drain(mut body: Incoming) {
    use http_body::Body as _;
    let _ = tokio::time::timeout(LINGER, async {
        let mut seen = 0u64;
        while seen < LINGER_BYTES {
            let frame = std::future::poll_fn(|cx| Pin::new(&mut body).poll_frame(cx)).await;
            match frame {
                Some(Ok(f)) => seen += f.data_ref().map_or(0, |d| d.len() as u64),
                _ => break,
            }
        }
    })
    .await;
}

/// The answer to a connection above the cap: 503 problem+json, then close after the request
/// has gone by (closing with unread data would reset the connection and lose the answer).
async fn refuse(mut stream: TcpStream) {
    let body = r#"{"type":"urn:roadlux:problem:too-many-connections","title":"Too many connections","status":503,"detail":"the service has as many open connections as it allows; retry shortly"}"#;
    let head = format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/problem+json\r\nretry-after: 1\r\nconnection: close\r\ncontent-length: {}\r\n\r\n",
        body.len()
    );
    let _ = tokio::time::timeout(REFUSAL_LINGER, async {
        stream.write_all(head.as_bytes()).await?;
        stream.write_all(body.as_bytes()).await?;
        stream.shutdown().await?;
        let mut sink = [0u8; 4096];
        while stream.read(&mut sink).await? > 0 {}
        Ok::<_, std::io::Error>(())
    })
    .await;
}
