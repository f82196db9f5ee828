//! Prometheus text exposition (format 0.0.4), written by hand: request counts by route and
//! status, a latency histogram by route, evaluations by outcome. Job gauges come from the store.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// Upper bounds of the latency buckets, seconds.
const BUCKETS_S: [f64; 14] = [
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0,
];

#[derive(Default)]
struct Histogram {
    counts: [u64; BUCKETS_S.len()],
    sum_s: f64,
    count: u64,
}

#[derive(Default)]
struct Inner {
    /// Requests by route, then method, then status (nested, so that a request already seen
    /// is counted without copying its route and method; the text is in the same order as one
    /// map keyed by the triple).
    requests: BTreeMap<String, BTreeMap<String, BTreeMap<u16, u64>>>,
    latency: BTreeMap<String, Histogram>,
}

/// Outcome of one evaluation (sync or job), counted in `roadlux_evaluations_total`.
#[derive(Clone, Copy, Debug)]
pub enum EvalOutcome {
    Ok,
    Invalid,
    Cancelled,
    Failed,
}

#[derive(Default)]
pub struct Metrics {
    inner: Mutex<Inner>,
    eval_ok: AtomicU64,
    eval_invalid: AtomicU64,
    eval_cancelled: AtomicU64,
    eval_failed: AtomicU64,
    rejected_busy: AtomicU64,
}

/// Job and pool gauges sampled when /metrics is read.
pub struct JobGauges {
    pub queued: u64,
    pub running: u64,
    pub done: u64,
    pub failed: u64,
    pub cancelled: u64,
    pub pool_busy_sync: u64,
    pub pool_busy_jobs: u64,
    pub photometry_entries: u64,
    pub photometry_bytes: u64,
    pub photometry_budget_bytes: u64,
    pub surface_entries: u64,
    pub surface_bytes: u64,
    pub surface_budget_bytes: u64,
    /// Serialised bytes of the results and errors the job store holds.
    pub job_result_bytes: u64,
    /// Connections open now, refused above the cap since the start, and the cap.
    pub connections_open: u64,
    pub connections_refused: u64,
    pub connections_max: u64,
    /// The cache of parsed inline photometry texts.
    pub inline_photometry: crate::api::inline_cache::CacheStats,
}

/// The value under `key`, made (and the key copied) only the first time.
fn entry<'m, V: Default>(map: &'m mut BTreeMap<String, V>, key: &str) -> &'m mut V {
    if !map.contains_key(key) {
        map.insert(key.to_string(), V::default());
    }
    map.get_mut(key).expect("inserted above")
}

impl Metrics {
    pub fn record_request(&self, route: &str, method: &str, status: u16, elapsed: Duration) {
        let s = elapsed.as_secs_f64();
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        *entry(entry(&mut g.requests, route), method)
            .entry(status)
            .or_insert(0) += 1;
        let h = entry(&mut g.latency, route);
        for (i, b) in BUCKETS_S.iter().enumerate() {
            if s <= *b {
                h.counts[i] += 1;
            }
        }
        h.sum_s += s;
        h.count += 1;
    }

    pub fn record_evaluation(&self, o: EvalOutcome) {
        let c = match o {
            EvalOutcome::Ok => &self.eval_ok,
            EvalOutcome::Invalid => &self.eval_invalid,
            EvalOutcome::Cancelled => &self.eval_cancelled,
            EvalOutcome::Failed => &self.eval_failed,
        };
        c.fetch_add(1, Ordering::Relaxed);
    }

    pub fn record_busy_rejection(&self) {
        self.rejected_busy.fetch_add(1, Ordering::Relaxed);
    }

    /// The Prometheus text of every metric, family by family.
    pub fn render(&self, jobs: &JobGauges) -> String {
        let mut out = String::with_capacity(4096);
        {
            let g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
            render_requests(&mut out, &g);
            render_latency(&mut out, &g);
        }
        self.render_evaluations(&mut out);
        render_jobs_and_pools(&mut out, jobs);
        render_stores(&mut out, jobs);
        render_connections(&mut out, jobs);
        render_inline_cache(&mut out, &jobs.inline_photometry);
        out
    }

    /// Evaluations by outcome, and the requests refused as busy.
    fn render_evaluations(&self, out: &mut String) {
        out.push_str(
            "# HELP roadlux_evaluations_total Evaluations (synchronous and jobs) by outcome.\n",
        );
        out.push_str("# TYPE roadlux_evaluations_total counter\n");
        for (name, c) in [
            ("ok", &self.eval_ok),
            ("invalid", &self.eval_invalid),
            ("cancelled", &self.eval_cancelled),
            ("failed", &self.eval_failed),
        ] {
            let _ = writeln!(
                out,
                "roadlux_evaluations_total{{outcome=\"{name}\"}} {}",
                c.load(Ordering::Relaxed)
            );
        }
        out.push_str("# HELP roadlux_rejected_busy_total Requests refused because the pool or queue was full.\n");
        out.push_str("# TYPE roadlux_rejected_busy_total counter\n");
        let _ = writeln!(
            out,
            "roadlux_rejected_busy_total {}",
            self.rejected_busy.load(Ordering::Relaxed)
        );
    }
}

/// HTTP requests by route, method and status.
fn render_requests(out: &mut String, g: &Inner) {
    out.push_str("# HELP roadlux_http_requests_total HTTP requests by route, method and status.\n");
    out.push_str("# TYPE roadlux_http_requests_total counter\n");
    let counts = g.requests.iter().flat_map(|(route, by_method)| {
        by_method.iter().flat_map(move |(method, by_status)| {
            by_status
                .iter()
                .map(move |(status, n)| (route, method, status, n))
        })
    });
    for (route, method, status, n) in counts {
        let _ = writeln!(
            out,
            "roadlux_http_requests_total{{route=\"{}\",method=\"{}\",status=\"{}\"}} {}",
            esc(route),
            esc(method),
            status,
            n
        );
    }
}

/// The request-duration histogram per route.
fn render_latency(out: &mut String, g: &Inner) {
    out.push_str(
        "# HELP roadlux_http_request_duration_seconds Time from request to response head.\n",
    );
    out.push_str("# TYPE roadlux_http_request_duration_seconds histogram\n");
    for (route, h) in &g.latency {
        let r = esc(route);
        for (i, b) in BUCKETS_S.iter().enumerate() {
            let _ = writeln!(
                out,
                "roadlux_http_request_duration_seconds_bucket{{route=\"{r}\",le=\"{b}\"}} {}",
                h.counts[i]
            );
        }
        let _ = writeln!(
            out,
            "roadlux_http_request_duration_seconds_bucket{{route=\"{r}\",le=\"+Inf\"}} {}",
            h.count
        );
        let _ = writeln!(
            out,
            "roadlux_http_request_duration_seconds_sum{{route=\"{r}\"}} {}",
            h.sum_s
        );
        let _ = writeln!(
            out,
            "roadlux_http_request_duration_seconds_count{{route=\"{r}\"}} {}",
            h.count
        );
    }
}

/// Jobs by status and the rayon pools' busy counts.
fn render_jobs_and_pools(out: &mut String, jobs: &JobGauges) {
    out.push_str("# HELP roadlux_jobs Jobs in the store by status.\n");
    out.push_str("# TYPE roadlux_jobs gauge\n");
    for (name, v) in [
        ("queued", jobs.queued),
        ("running", jobs.running),
        ("done", jobs.done),
        ("failed", jobs.failed),
        ("cancelled", jobs.cancelled),
    ] {
        let _ = writeln!(out, "roadlux_jobs{{status=\"{name}\"}} {v}");
    }
    out.push_str("# HELP roadlux_pool_busy Calculations executing or waiting per rayon pool.\n");
    out.push_str("# TYPE roadlux_pool_busy gauge\n");
    let _ = writeln!(
        out,
        "roadlux_pool_busy{{pool=\"sync\"}} {}",
        jobs.pool_busy_sync
    );
    let _ = writeln!(
        out,
        "roadlux_pool_busy{{pool=\"jobs\"}} {}",
        jobs.pool_busy_jobs
    );
}

/// The photometry and surface stores (entries, bytes, budgets) and the finished jobs' bytes.
fn render_stores(out: &mut String, jobs: &JobGauges) {
    out.push_str("# HELP roadlux_store_entries Entries in the photometry and surface stores.\n");
    out.push_str("# TYPE roadlux_store_entries gauge\n");
    let _ = writeln!(
        out,
        "roadlux_store_entries{{store=\"photometry\"}} {}",
        jobs.photometry_entries
    );
    let _ = writeln!(
        out,
        "roadlux_store_entries{{store=\"surface\"}} {}",
        jobs.surface_entries
    );
    out.push_str(
        "# HELP roadlux_store_bytes Bytes held by the store (the parsed tables, not their source text).\n",
    );
    out.push_str("# TYPE roadlux_store_bytes gauge\n");
    out.push_str("# HELP roadlux_store_budget_bytes Byte budget of the store (then least recently used entries are evicted).\n");
    out.push_str("# TYPE roadlux_store_budget_bytes gauge\n");
    for (store, held, budget) in [
        (
            "photometry",
            jobs.photometry_bytes,
            jobs.photometry_budget_bytes,
        ),
        ("surface", jobs.surface_bytes, jobs.surface_budget_bytes),
    ] {
        let _ = writeln!(out, "roadlux_store_bytes{{store=\"{store}\"}} {held}");
        let _ = writeln!(
            out,
            "roadlux_store_budget_bytes{{store=\"{store}\"}} {budget}"
        );
    }
    out.push_str(
        "# HELP roadlux_job_store_bytes Serialised bytes of the finished jobs' results and errors held.\n",
    );
    out.push_str("# TYPE roadlux_job_store_bytes gauge\n");
    out.push_str(&format!(
        "roadlux_job_store_bytes {}\n",
        jobs.job_result_bytes
    ));
}

/// The cache of parsed inline photometry (`api::inline_cache`): look-ups by outcome, entries,
/// held bytes and the byte budget.
fn render_inline_cache(out: &mut String, c: &crate::api::inline_cache::CacheStats) {
    out.push_str("# HELP roadlux_inline_photometry_cache_total Inline photometry texts answered from the parse cache (hit) or parsed (miss).\n");
    out.push_str("# TYPE roadlux_inline_photometry_cache_total counter\n");
    let _ = writeln!(
        out,
        "roadlux_inline_photometry_cache_total{{outcome=\"hit\"}} {}",
        c.hits
    );
    let _ = writeln!(
        out,
        "roadlux_inline_photometry_cache_total{{outcome=\"miss\"}} {}",
        c.misses
    );
    for (name, help, v) in [
        ("entries", "Parsed inline photometry texts held.", c.entries),
        (
            "bytes",
            "Bytes held by the inline photometry cache (texts and parsed tables).",
            c.bytes,
        ),
        (
            "budget_bytes",
            "Byte budget of the inline photometry cache (then least recently used entries are evicted).",
            c.budget_bytes,
        ),
    ] {
        let _ = writeln!(out, "# HELP roadlux_inline_photometry_cache_{name} {help}");
        let _ = writeln!(out, "# TYPE roadlux_inline_photometry_cache_{name} gauge");
        let _ = writeln!(out, "roadlux_inline_photometry_cache_{name} {v}");
    }
}

/// The configured limits, one gauge each (`roadlux_limit{name="max_body_bytes"}`), so that a
/// dashboard can put every usage gauge next to its bound.
pub fn render_limits(out: &mut String, l: &crate::config::Limits) {
    out.push_str(
        "# HELP roadlux_limit Configured limits (bytes, counts, seconds), named by setting.\n",
    );
    out.push_str("# TYPE roadlux_limit gauge\n");
    let limits: [(&str, f64); 16] = [
        ("max_body_bytes", l.max_body_bytes as f64),
        ("max_points", l.max_points as f64),
        ("max_luminaires", l.max_luminaires as f64),
        ("max_combinations", l.max_combinations as f64),
        ("max_contributions", l.max_contributions as f64),
        (
            "max_concurrent_evaluations",
            l.max_concurrent_evaluations as f64,
        ),
        ("request_timeout_s", l.request_timeout_s),
        ("job_queue_len", l.job_queue_len as f64),
        ("job_concurrency", l.job_concurrency as f64),
        ("job_max_runtime_s", l.job_max_runtime_s),
        ("job_store_max", l.job_store_max as f64),
        ("job_store_bytes", l.job_store_bytes as f64),
        ("photometry_store_max", l.photometry_store_max as f64),
        ("photometry_store_bytes", l.photometry_store_bytes as f64),
        ("surface_store_max", l.surface_store_max as f64),
        ("surface_store_bytes", l.surface_store_bytes as f64),
    ];
    for (name, v) in limits {
        let _ = writeln!(out, "roadlux_limit{{name=\"{name}\"}} {v}");
    }
}

fn render_connections(out: &mut String, g: &JobGauges) {
    out.push_str("# HELP roadlux_connections_open HTTP connections open now.\n");
    out.push_str("# TYPE roadlux_connections_open gauge\n");
    let _ = writeln!(out, "roadlux_connections_open {}", g.connections_open);
    out.push_str(
        "# HELP roadlux_connections_max Most HTTP connections served at once (then 503).\n",
    );
    out.push_str("# TYPE roadlux_connections_max gauge\n");
    let _ = writeln!(out, "roadlux_connections_max {}", g.connections_max);
    out.push_str("# HELP roadlux_connections_refused_total Connections refused above the cap.\n");
    out.push_str("# TYPE roadlux_connections_refused_total counter\n");
    let _ = writeln!(
        out,
        "roadlux_connections_refused_total {}",
        g.connections_refused
    );
}

fn esc(s: &str) -> String {
    s.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

/// The work-unit lines of `/metrics` (shared queue only), read from the store so that every
/// replica shows the same numbers; the counters cover the jobs the store still holds.
pub fn render_units(u: &crate::persist::UnitStats) -> String {
    let mut out = String::new();
    out.push_str(
        "# HELP roadlux_units Work units of the shared queue by status (queued = queue depth).\n",
    );
    out.push_str("# TYPE roadlux_units gauge\n");
    let _ = writeln!(out, "roadlux_units{{status=\"queued\"}} {}", u.queued);
    let _ = writeln!(out, "roadlux_units{{status=\"running\"}} {}", u.running);
    out.push_str("# HELP roadlux_units_claimed_total Claims of work units by workers.\n");
    out.push_str("# TYPE roadlux_units_claimed_total counter\n");
    let _ = writeln!(out, "roadlux_units_claimed_total {}", u.claimed);
    out.push_str("# HELP roadlux_unit_lease_expiries_total Work units claimed again after their worker's lease expired.\n");
    out.push_str("# TYPE roadlux_unit_lease_expiries_total counter\n");
    let _ = writeln!(
        out,
        "roadlux_unit_lease_expiries_total {}",
        u.lease_expiries
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gauges for rendering (the tests read the request counters).
    fn gauges() -> JobGauges {
        JobGauges {
            queued: 0,
            running: 0,
            done: 0,
            failed: 0,
            cancelled: 0,
            pool_busy_sync: 0,
            pool_busy_jobs: 0,
            photometry_entries: 0,
            photometry_bytes: 0,
            photometry_budget_bytes: 0,
            surface_entries: 0,
            surface_bytes: 0,
            surface_budget_bytes: 0,
            job_result_bytes: 0,
            connections_open: 0,
            connections_refused: 0,
            connections_max: 0,
            inline_photometry: crate::api::inline_cache::CacheStats {
                hits: 7,
                misses: 2,
                entries: 1,
                bytes: 4096,
                budget_bytes: 8192,
            },
        }
    }

    /// Counted per route, method and status, in the order of the triple (route, then method,
    /// then status), every count exact.
    #[test]
    fn requests_counted_by_route_method_and_status() {
        let m = Metrics::default();
        let ms = Duration::from_millis(1);
        for (route, method, status) in [
            ("/v1/evaluate", "POST", 200),
            ("/healthz", "GET", 200),
            ("/v1/evaluate", "POST", 422),
            ("/v1/evaluate", "POST", 200),
            ("/v1/evaluate", "GET", 405),
            ("/healthz", "GET", 200),
            ("/healthz", "GET", 200),
        ] {
            m.record_request(route, method, status, ms);
        }
        let t = m.render(&gauges());
        let lines: Vec<&str> = t
            .lines()
            .filter(|l| l.starts_with("roadlux_http_requests_total{"))
            .collect();
        let want = [
            r#"roadlux_http_requests_total{route="/healthz",method="GET",status="200"} 3"#,
            r#"roadlux_http_requests_total{route="/v1/evaluate",method="GET",status="405"} 1"#,
            r#"roadlux_http_requests_total{route="/v1/evaluate",method="POST",status="200"} 2"#,
            r#"roadlux_http_requests_total{route="/v1/evaluate",method="POST",status="422"} 1"#,
        ];
        assert_eq!(lines, want);
        assert!(t.contains("roadlux_http_request_duration_seconds_count{route=\"/healthz\"} 3"));
        assert!(
            t.contains("roadlux_http_request_duration_seconds_count{route=\"/v1/evaluate\"} 4")
        );
    }

    #[test]
    fn histogram_buckets_are_cumulative() {
        let m = Metrics::default();
        m.record_request("/healthz", "GET", 200, Duration::from_millis(3));
        let g = gauges();
        let t = m.render(&g);
        assert!(t.contains("roadlux_inline_photometry_cache_total{outcome=\"hit\"} 7\n"));
        assert!(t.contains("roadlux_inline_photometry_cache_total{outcome=\"miss\"} 2\n"));
        assert!(t.contains("roadlux_inline_photometry_cache_bytes 4096\n"));
        assert!(t.contains("roadlux_inline_photometry_cache_budget_bytes 8192\n"));
        // 3 ms lies above 2.5 ms and below 5 ms.
        assert!(t.contains("route=\"/healthz\",le=\"0.0025\"} 0"));
        assert!(t.contains("route=\"/healthz\",le=\"0.005\"} 1"));
        assert!(t.contains("route=\"/healthz\",le=\"10\"} 1"));
        assert!(t.contains(
            "roadlux_http_requests_total{route=\"/healthz\",method=\"GET\",status=\"200\"} 1"
        ));
    }
}
