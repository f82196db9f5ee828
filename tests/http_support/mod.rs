//! Test harness: runs the real `roadlux` binary on 127.0.0.1 port 0 and talks HTTP to it.
#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The binary under test. `ROADLUX_TEST_BIN` overrides it (useful when several checkouts
/// share one target directory and the uplifted binary may belong to another one).
pub fn bin() -> String {
    std::env::var("ROADLUX_TEST_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_roadlux").to_string())
}

pub struct Server {
    child: Option<Child>,
    pub base: String,
    pub client: reqwest::Client,
    stdout: Arc<Mutex<Vec<String>>>,
    stderr: Arc<Mutex<Vec<u8>>>,
    /// The threads draining stdout and stderr; they end at EOF, once the server has exited.
    readers: Vec<std::thread::JoinHandle<()>>,
}

/// The address of the first stdout line: `roadlux listening on URL`, or in JSON log mode the
/// same message as a JSON object with `url`.
fn listening_url(first: &str) -> String {
    if let Ok(v) = serde_json::from_str::<serde_json::Value>(first)
        && let Some(url) = v["url"].as_str()
    {
        return url.to_string();
    }
    first
        .strip_prefix("roadlux listening on ")
        .unwrap_or_else(|| panic!("unexpected first line {first:?}"))
        .to_string()
}

impl Server {
    /// Starts a server with default limits.
    pub fn start() -> Server {
        Server::start_with(&[])
    }

    /// Starts a server with extra environment variables (ROADLUX_* limits).
    pub fn start_with(env: &[(&str, &str)]) -> Server {
        let mut cmd = Command::new(bin());
        cmd.args(["serve", "--addr", "127.0.0.1:0"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        for (k, _) in std::env::vars() {
            if k.starts_with("ROADLUX_") {
                cmd.env_remove(k);
            }
        }
        // Servers of parallel tests must not share the default data directory: in memory
        // unless the test names a store.
        if !env
            .iter()
            .any(|(k, _)| *k == "ROADLUX_STORE" || *k == "ROADLUX_DATA_DIR")
        {
            cmd.env("ROADLUX_STORE", "memory");
        }
        for (k, v) in env {
            cmd.env(k, v);
        }
        let mut child = cmd.spawn().expect("spawn roadlux");
        let stdout = child.stdout.take().unwrap();
        let mut lines = BufReader::new(stdout).lines();
        let first = lines
            .next()
            .expect("roadlux printed nothing")
            .expect("read stdout");
        let base = listening_url(&first);
        // Keep draining stdout and stderr so the child never blocks on a full pipe.
        let stdout = Arc::new(Mutex::new(vec![first]));
        let out_sink = stdout.clone();
        let out_reader = std::thread::spawn(move || {
            for line in lines.map_while(Result::ok) {
                out_sink.lock().unwrap().push(line);
            }
        });
        let stderr = Arc::new(Mutex::new(Vec::new()));
        let mut err_pipe = child.stderr.take().unwrap();
        let sink = stderr.clone();
        let err_reader = std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = err_pipe.read(&mut buf) {
                if n == 0 {
                    break;
                }
                sink.lock().unwrap().extend_from_slice(&buf[..n]);
            }
        });
        let client = reqwest::Client::builder()
            .timeout(Duration::from_secs(30))
            // the server closes a keep-alive connection idle for its header-read timeout
            // (10 s); a pooled connection reused just then fails (IncompleteMessage), so
            // idle connections are dropped well before (README, "Connections")
            .pool_idle_timeout(Duration::from_secs(5))
            .build()
            .unwrap();
        Server {
            child: Some(child),
            base,
            client,
            stdout,
            stderr,
            readers: vec![out_reader, err_reader],
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{}", self.base, path)
    }

    pub fn get(&self, path: &str) -> reqwest::RequestBuilder {
        self.client.get(self.url(path))
    }

    pub fn post(&self, path: &str) -> reqwest::RequestBuilder {
        self.client.post(self.url(path))
    }

    pub fn delete(&self, path: &str) -> reqwest::RequestBuilder {
        self.client.delete(self.url(path))
    }

    pub fn post_json(&self, path: &str, body: &serde_json::Value) -> reqwest::RequestBuilder {
        self.client.post(self.url(path)).json(body)
    }

    /// Every line the server printed on stdout so far.
    pub fn stdout_lines(&self) -> Vec<String> {
        self.stdout.lock().unwrap().clone()
    }

    pub fn stderr(&self) -> String {
        String::from_utf8_lossy(&self.stderr.lock().unwrap()).into_owned()
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().unwrap().id()
    }

    /// Sends SIGTERM and waits for the exit status (at most `wait`).
    pub fn terminate(&mut self, wait: Duration) -> Option<std::process::ExitStatus> {
        let mut child = self.child.take()?;
        let _ = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status();
        let t0 = std::time::Instant::now();
        while t0.elapsed() < wait {
            if let Ok(Some(s)) = child.try_wait() {
                // everything the server wrote before it exited is read, up to EOF
                for r in self.readers.drain(..) {
                    let _ = r.join();
                }
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = child.kill();
        let _ = child.wait();
        None
    }

    /// The value of a metric line (exact label set) from /metrics.
    pub async fn metric(&self, line_prefix: &str) -> Option<f64> {
        let text = self.get("/metrics").send().await.ok()?.text().await.ok()?;
        text.lines()
            .find(|l| l.starts_with(line_prefix) && l[line_prefix.len()..].starts_with(' '))
            .and_then(|l| l.rsplit(' ').next())
            .and_then(|v| v.parse().ok())
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Reads a problem+json answer, checking the media type and the status field.
pub async fn problem(res: reqwest::Response, status: u16) -> serde_json::Value {
    assert_eq!(res.status().as_u16(), status, "status");
    let ct = res
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    assert!(
        ct.starts_with("application/problem+json"),
        "content-type {ct}"
    );
    let v: serde_json::Value = res.json().await.unwrap();
    assert_eq!(v["status"], status);
    assert!(
        v["type"]
            .as_str()
            .unwrap()
            .starts_with("urn:roadlux:problem:")
    );
    assert!(!v["detail"].as_str().unwrap().is_empty());
    v
}

/// Paths of the `errors` entries of a problem.
pub fn error_paths(p: &serde_json::Value) -> Vec<String> {
    p["errors"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|e| e["path"].as_str().unwrap_or("").to_string())
                .collect()
        })
        .unwrap_or_default()
}

/// Path of a file in the repository.
pub fn repo_file(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// An example scheme from examples/.
pub fn example(name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(repo_file(&format!("examples/{name}.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The two-lane example with a very fine grid: seconds of work in a debug build, so that
/// cancellation and queueing can be observed. `n` longitudinal points, `ppl` per lane.
pub fn heavy_scheme(n: usize, ppl: usize) -> serde_json::Value {
    let mut s = example("two-lane-m-class");
    s["rules"] = serde_json::json!({"n": n, "points_per_lane": ppl});
    s["include_grids"] = serde_json::json!(false);
    s
}

/// Polls GET /v1/jobs/{id} until `done(status)` or the deadline; returns the last body.
pub async fn wait_job(
    s: &Server,
    id: &str,
    deadline: Duration,
    done: impl Fn(&str) -> bool,
) -> serde_json::Value {
    let t0 = std::time::Instant::now();
    loop {
        let v: serde_json::Value = s
            .get(&format!("/v1/jobs/{id}"))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        if done(v["status"].as_str().unwrap_or("")) || t0.elapsed() > deadline {
            return v;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Waits until /metrics shows no calculation on the pool; returns how long that took.
pub async fn wait_pool_idle(s: &Server, deadline: Duration) -> Option<Duration> {
    let t0 = std::time::Instant::now();
    while t0.elapsed() < deadline {
        if s.metric(r#"roadlux_pool_busy{pool="sync"}"#).await == Some(0.0)
            && s.metric(r#"roadlux_pool_busy{pool="jobs"}"#).await == Some(0.0)
        {
            return Some(t0.elapsed());
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    None
}
