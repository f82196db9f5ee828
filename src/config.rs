//! Service configuration: address, limits, pool and store sizes. Every value can be set by a
//! command-line flag or an environment variable; the defaults live here and only here, and
//! docs/README-api.md lists them.

use std::net::SocketAddr;
use std::time::Duration;

/// Default listen address. Loopback on purpose: exposing the service is an explicit choice
/// (`--addr 0.0.0.0:8080` or `ROADLUX_ADDR`, which the container image sets).
pub const DEFAULT_ADDR: &str = "127.0.0.1:8080";

/// Options of `roadlux serve` (also the default command).
#[derive(clap::Args, Clone, Debug)]
pub struct ServeConfig {
    /// Address to listen on (HOST:PORT). Port 0 picks a free port.
    #[arg(long, env = "ROADLUX_ADDR", default_value = DEFAULT_ADDR)]
    pub addr: SocketAddr,

    /// Log format: `text` (human) or `json` (one JSON object per line).
    #[arg(long, env = "ROADLUX_LOG_FORMAT", default_value = "text")]
    pub log_format: LogFormat,

    /// Host names the service answers for, comma-separated (`*` = any); other Host headers
    /// get 421. Default: the loopback names when listening on a loopback address, any
    /// host otherwise.
    #[arg(long, env = "ROADLUX_ALLOWED_HOSTS")]
    pub allowed_hosts: Option<String>,

    #[command(flatten)]
    pub limits: Limits,

    #[command(flatten)]
    pub connections: ConnectionLimits,

    #[command(flatten)]
    pub auth: AuthConfig,

    #[command(flatten)]
    pub store: crate::persist::StoreConfig,

    #[command(flatten)]
    pub workers: crate::api::worker::WorkerConfig,
}

/// Optional bearer-token authentication of the /v1 routes (off without tokens).
#[derive(clap::Args, Clone, Debug, Default, PartialEq)]
pub struct AuthConfig {
    /// API tokens, comma-separated (each ≥ 16 visible ASCII characters). Any token turns on
    /// `Authorization: Bearer` on every /v1 route; jobs belong to the token that made them.
    #[arg(long, env = "ROADLUX_API_TOKENS", hide_env_values = true)]
    pub api_tokens: Option<String>,

    /// A file of API tokens, one per line (`#` comments), in addition to `--api-tokens`.
    #[arg(long, env = "ROADLUX_API_TOKENS_FILE")]
    pub api_tokens_file: Option<std::path::PathBuf>,

    /// With tokens: require one on /metrics too (/healthz and /readyz always stay open).
    #[arg(long, env = "ROADLUX_AUTH_METRICS", default_value_t = false)]
    pub auth_metrics: bool,
}

impl AuthConfig {
    /// The configured tokens (None = authentication off), naming the file that cannot be read.
    pub fn tokens(&self) -> Result<Option<crate::api::auth::ApiTokens>, String> {
        let file = match &self.api_tokens_file {
            Some(p) => Some(
                std::fs::read_to_string(p)
                    .map_err(|e| format!("cannot read --api-tokens-file {}: {e}", p.display()))?,
            ),
            None => None,
        };
        crate::api::auth::ApiTokens::from_sources(
            self.api_tokens.as_deref(),
            file.as_deref(),
            self.auth_metrics,
        )
    }
}

/// Limits on connections (not requests): slow or idle clients and shutdown.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct ConnectionLimits {
    /// Time a connection has to send a complete request head, after it opens or after its
    /// previous response (an idle keep-alive connection closes after it too), seconds.
    #[arg(long, env = "ROADLUX_HEADER_READ_TIMEOUT_S", default_value_t = 10.0)]
    pub header_read_timeout_s: f64,

    /// Most connections served at once; one more is answered 503 and closed. Keep it below
    /// the process's open-file limit (`ulimit -n`).
    #[arg(long, env = "ROADLUX_MAX_CONNECTIONS", default_value_t = 1024)]
    pub max_connections: usize,

    /// After SIGTERM or SIGINT: time for requests in flight (and the synchronous pool) to
    /// finish before the remaining connections are closed and the process exits, seconds.
    #[arg(long, env = "ROADLUX_SHUTDOWN_GRACE_S", default_value_t = 5.0)]
    pub shutdown_grace_s: f64,
}

impl Default for ConnectionLimits {
    /// The same values as the flag defaults above.
    fn default() -> Self {
        ConnectionLimits {
            header_read_timeout_s: 10.0,
            max_connections: 1024,
            shutdown_grace_s: 5.0,
        }
    }
}

impl ConnectionLimits {
    /// Rejects a zero cap or a timeout that is not a positive number, naming the flag.
    pub fn check(&self) -> Result<(), String> {
        if self.max_connections == 0 {
            return Err("--max-connections must be at least 1".into());
        }
        for (flag, v) in [
            ("--header-read-timeout-s", self.header_read_timeout_s),
            ("--shutdown-grace-s", self.shutdown_grace_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "{flag} must be a positive number of seconds, got {v}"
                ));
            }
        }
        Ok(())
    }

    pub fn policy(&self) -> crate::api::connections::ConnectionPolicy {
        crate::api::connections::ConnectionPolicy {
            header_read_timeout: secs(self.header_read_timeout_s),
            max_connections: self.max_connections,
            grace: secs(self.shutdown_grace_s),
        }
    }
}

impl Default for ServeConfig {
    fn default() -> Self {
        ServeConfig {
            addr: DEFAULT_ADDR.parse().expect("valid default address"),
            log_format: LogFormat::Text,
            allowed_hosts: None,
            limits: Limits::default(),
            connections: ConnectionLimits::default(),
            auth: AuthConfig::default(),
            store: crate::persist::StoreConfig::default(),
            workers: crate::api::worker::WorkerConfig::default(),
        }
    }
}

impl ServeConfig {
    /// The Host allow-list in effect (None = every host), see `allowed_hosts`.
    pub fn host_allow_list(&self) -> Option<Vec<String>> {
        let list = match &self.allowed_hosts {
            Some(l) => l.clone(),
            None if self.addr.ip().is_loopback() => crate::api::hygiene::LOOPBACK_HOSTS.into(),
            None => return None,
        };
        let v: Vec<String> = list
            .split(',')
            .map(|h| h.trim().to_string())
            .filter(|h| !h.is_empty())
            .collect();
        (!v.iter().any(|h| h == "*")).then_some(v)
    }
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogFormat {
    Text,
    Json,
}

/// Resource limits. Each one protects the service from one kind of oversized or slow request;
/// exceeding one gives a problem+json answer (413, 422, 429 or 503), never a crash.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct Limits {
    /// Largest accepted request body, bytes (scheme JSON, IES/LDT text, r-table data).
    #[arg(long, env = "ROADLUX_MAX_BODY_BYTES", default_value_t = 4 * 1024 * 1024)]
    pub max_body_bytes: usize,

    /// Most calculation points (grid points × observers) in one evaluation.
    #[arg(long, env = "ROADLUX_MAX_POINTS", default_value_t = 200_000)]
    pub max_points: usize,

    /// Most luminaires taken into account in one evaluation (after expanding rows).
    #[arg(long, env = "ROADLUX_MAX_LUMINAIRES", default_value_t = 2_000)]
    pub max_luminaires: usize,

    /// Most (area, observer) combinations in one evaluation (strips + observers of every
    /// carriageway).
    #[arg(long, env = "ROADLUX_MAX_COMBINATIONS", default_value_t = 256)]
    pub max_combinations: usize,

    /// Most predicted luminaire·point contributions of one evaluation (grid points ×
    /// luminaires in their window + TI positions × luminaires within the TI distance;
    /// ≈ 50 ns each on one core).
    #[arg(long, env = "ROADLUX_MAX_CONTRIBUTIONS", default_value_t = 200_000_000)]
    pub max_contributions: usize,

    /// Most combinations one optimisation job (or all optimisation items of one batch job
    /// together) may ask for; above it POST /v1/jobs/optimise and /v1/jobs/batch answer 422.
    #[arg(
        long,
        env = "ROADLUX_MAX_OPTIMISE_COMBINATIONS",
        default_value_t = 1_000_000
    )]
    pub max_optimise_combinations: u64,

    /// Most items of one batch job (POST /v1/jobs/batch); more get 422.
    #[arg(long, env = "ROADLUX_MAX_BATCH_ITEMS", default_value_t = 1_000)]
    pub max_batch_items: usize,

    /// Threads of the pool for synchronous work (POST /v1/evaluate, uploads, job validation);
    /// 0 = one per CPU core.
    #[arg(long, env = "ROADLUX_WORKERS", default_value_t = 0)]
    pub workers: usize,

    /// Threads of the separate pool that runs background jobs, so that long jobs never hold
    /// up synchronous requests; 0 = one per CPU core.
    #[arg(long, env = "ROADLUX_JOB_WORKERS", default_value_t = 0)]
    pub job_workers: usize,

    /// Synchronous evaluations (POST /v1/evaluate) allowed in flight at once; more get 503.
    #[arg(long, env = "ROADLUX_MAX_CONCURRENT_EVALUATIONS", default_value_t = 16)]
    pub max_concurrent_evaluations: usize,

    /// Time limit of one synchronous request (POST /v1/evaluate and all others), seconds.
    #[arg(long, env = "ROADLUX_REQUEST_TIMEOUT_S", default_value_t = 10.0)]
    pub request_timeout_s: f64,

    /// Jobs that may wait or run at once (POST /v1/jobs); more get 429 with Retry-After.
    #[arg(long, env = "ROADLUX_JOB_QUEUE_LEN", default_value_t = 64)]
    pub job_queue_len: usize,

    /// Jobs running on the pool at once; the rest of the queue waits.
    #[arg(long, env = "ROADLUX_JOB_CONCURRENCY", default_value_t = 2)]
    pub job_concurrency: usize,

    /// Longest run time of one job, seconds; a job over it is stopped: an optimisation or
    /// batch ends done with its partial result (`partial: true`), an evaluation job failed.
    #[arg(long, env = "ROADLUX_JOB_MAX_RUNTIME_S", default_value_t = 300.0)]
    pub job_max_runtime_s: f64,

    /// How long a finished job (done, failed, cancelled) stays readable, seconds; then 410 Gone.
    #[arg(long, env = "ROADLUX_JOB_TTL_S", default_value_t = 900.0)]
    pub job_ttl_s: f64,

    /// Most finished jobs kept; the oldest are dropped first (then 410 Gone).
    #[arg(long, env = "ROADLUX_JOB_STORE_MAX", default_value_t = 1_000)]
    pub job_store_max: usize,

    /// Most bytes of finished jobs' results (serialised JSON) kept; the oldest are dropped
    /// first (then 410 Gone).
    #[arg(long, env = "ROADLUX_JOB_STORE_BYTES", default_value_t = 256 * 1024 * 1024)]
    pub job_store_bytes: usize,

    /// Most photometry files kept in the store (least recently used evicted).
    #[arg(long, env = "ROADLUX_PHOTOMETRY_STORE_MAX", default_value_t = 256)]
    pub photometry_store_max: usize,

    /// Most bytes of parsed photometry tables kept in the store (least recently used evicted).
    #[arg(long, env = "ROADLUX_PHOTOMETRY_STORE_BYTES", default_value_t = 64 * 1024 * 1024)]
    pub photometry_store_bytes: usize,

    /// Most uploaded r-tables kept in the store (least recently used evicted).
    #[arg(long, env = "ROADLUX_SURFACE_STORE_MAX", default_value_t = 128)]
    pub surface_store_max: usize,

    /// Most bytes of parsed r-tables (values, axes and their look-up indices) kept in the
    /// store (least recently used evicted).
    #[arg(long, env = "ROADLUX_SURFACE_STORE_BYTES", default_value_t = 16 * 1024 * 1024)]
    pub surface_store_bytes: usize,
}

impl Default for Limits {
    /// The same values as the flag defaults above (a unit test keeps the two in step).
    fn default() -> Self {
        Limits {
            max_body_bytes: 4 * 1024 * 1024,
            max_points: 200_000,
            max_luminaires: 2_000,
            max_combinations: 256,
            max_contributions: 200_000_000,
            max_optimise_combinations: 1_000_000,
            max_batch_items: 1_000,
            workers: 0,
            job_workers: 0,
            max_concurrent_evaluations: 16,
            request_timeout_s: 10.0,
            job_queue_len: 64,
            job_concurrency: 2,
            job_max_runtime_s: 300.0,
            job_ttl_s: 900.0,
            job_store_max: 1_000,
            job_store_bytes: 256 * 1024 * 1024,
            photometry_store_max: 256,
            photometry_store_bytes: 64 * 1024 * 1024,
            surface_store_max: 128,
            surface_store_bytes: 16 * 1024 * 1024,
        }
    }
}

impl Limits {
    pub fn worker_threads(&self) -> usize {
        threads_or_cores(self.workers)
    }

    pub fn job_worker_threads(&self) -> usize {
        threads_or_cores(self.job_workers)
    }

    pub fn request_timeout(&self) -> Duration {
        secs(self.request_timeout_s)
    }

    pub fn job_max_runtime(&self) -> Duration {
        secs(self.job_max_runtime_s)
    }

    pub fn job_ttl(&self) -> Duration {
        secs(self.job_ttl_s)
    }

    /// The engine's share of the limits: what `Scheme::new_with` checks before any work.
    pub fn scheme_limits(&self) -> crate::scheme::Limits {
        crate::scheme::Limits {
            max_points: self.max_points,
            max_luminaires: self.max_luminaires,
            max_combinations: self.max_combinations,
            max_contributions: self.max_contributions,
        }
    }

    /// Rejects settings that would make the service useless or unstable, naming the flag.
    pub fn check(&self) -> Result<(), String> {
        let positive = [
            ("--max-body-bytes", self.max_body_bytes),
            ("--max-points", self.max_points),
            ("--max-luminaires", self.max_luminaires),
            ("--max-combinations", self.max_combinations),
            ("--max-contributions", self.max_contributions),
            ("--max-batch-items", self.max_batch_items),
            (
                "--max-concurrent-evaluations",
                self.max_concurrent_evaluations,
            ),
            ("--job-queue-len", self.job_queue_len),
            ("--job-concurrency", self.job_concurrency),
            ("--photometry-store-max", self.photometry_store_max),
            ("--surface-store-max", self.surface_store_max),
        ];
        for (flag, v) in positive {
            if v == 0 {
                return Err(format!("{flag} must be at least 1"));
            }
        }
        if self.max_optimise_combinations == 0 {
            return Err("--max-optimise-combinations must be at least 1".into());
        }
        for (flag, v) in [
            ("--request-timeout-s", self.request_timeout_s),
            ("--job-max-runtime-s", self.job_max_runtime_s),
            ("--job-ttl-s", self.job_ttl_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "{flag} must be a positive number of seconds, got {v}"
                ));
            }
        }
        Ok(())
    }
}

fn threads_or_cores(n: usize) -> usize {
    if n > 0 {
        n
    } else {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(2)
    }
}

fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s.clamp(0.001, 1.0e7))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(clap::Parser)]
    struct Only {
        #[command(flatten)]
        limits: Limits,
    }

    #[test]
    fn flag_defaults_equal_default_impl() {
        // Skip when the developer's shell sets ROADLUX_* variables: then clap reads them.
        if std::env::vars().any(|(k, _)| k.starts_with("ROADLUX_")) {
            return;
        }
        let parsed = Only::try_parse_from(["roadlux"]).unwrap().limits;
        assert_eq!(parsed, Limits::default());
        let parsed = Conn::try_parse_from(["roadlux"]).unwrap().c;
        assert_eq!(parsed, ConnectionLimits::default());
    }

    #[derive(clap::Parser)]
    struct Conn {
        #[command(flatten)]
        c: ConnectionLimits,
    }

    #[test]
    fn zero_queue_is_rejected_with_flag_name() {
        let l = Limits {
            job_queue_len: 0,
            ..Limits::default()
        };
        assert_eq!(l.check().unwrap_err(), "--job-queue-len must be at least 1");
    }

    #[test]
    fn negative_timeout_is_rejected() {
        let l = Limits {
            request_timeout_s: -1.0,
            ..Limits::default()
        };
        assert!(l.check().unwrap_err().starts_with("--request-timeout-s"));
    }
}
