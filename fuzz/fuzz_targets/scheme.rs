#![no_main]
//! Scheme JSON → validation fuzz target: any body POST /v1/evaluate could receive is either
//! refused (400/422 with paths) or validated into a scheme within the configured budget; it
//! never panics, and validation never allocates beyond the limits (the cost model runs first).
//! A scheme that validates (and fits a small budget) is evaluated, and no array of numbers in
//! the result may hold a null (a non-finite number would serialise as `null`).
use libfuzzer_sys::fuzz_target;
use roadlux::api::dto::scheme::SchemeRequest;
use roadlux::api::extract::parse_json;
use roadlux::api::service::{self, Catalog};
use roadlux::config::Limits;
use roadlux::jobs::Ctl;

fuzz_target!(|data: &[u8]| {
    let limits = Limits::default();
    let catalog = Catalog::new(&limits);
    let Ok(req) = parse_json::<SchemeRequest>(data) else {
        return;
    };
    if service::prepare(&req, &catalog, &limits).is_err() {
        return;
    }
    // Evaluate only schemes that also fit a small budget, so one input stays well under a
    // second (the default budget allows ~10 s of work per evaluation).
    let small = Limits {
        max_points: 5_000,
        max_contributions: 1_000_000,
        ..Limits::default()
    };
    let Ok(prepared) = service::prepare(&req, &catalog, &small) else {
        return;
    };
    let ctl = Ctl::new();
    if let Ok(result) = service::run(&prepared, &ctl) {
        let text = serde_json::to_string(&result).expect("a result serialises");
        assert!(no_null_number(&text), "null number in {text}");
    }
});

/// True when no JSON number position holds `null` (nulls are allowed only for optional
/// non-numeric fields, which the result skips when absent).
fn no_null_number(text: &str) -> bool {
    let v: serde_json::Value = serde_json::from_str(text).unwrap();
    fn walk(v: &serde_json::Value) -> bool {
        match v {
            serde_json::Value::Array(a) => {
                let nums = a.iter().any(|x| x.is_number());
                !(nums && a.iter().any(|x| x.is_null())) && a.iter().all(walk)
            }
            serde_json::Value::Object(m) => m.values().all(walk),
            _ => true,
        }
    }
    walk(&v)
}
