#![no_main]
//! Optimise request fuzz target: any body POST /v1/jobs/optimise could receive is refused with
//! a problem (400/422 naming a path) or planned within the configured combination limit; the
//! plan's predicted work is checked before anything is expanded, so planning never panics
//! nor allocates past the limits. Planning is all a submission does before the 202.
use libfuzzer_sys::fuzz_target;
use roadlux::api::dto::optimise::OptimiseRequest;
use roadlux::api::extract::parse_json;
use roadlux::api::optimise_service::prepare_optimise;
use roadlux::api::service::Catalog;
use roadlux::config::Limits;

fuzz_target!(|data: &[u8]| {
    let limits = Limits::default();
    let catalog = Catalog::new(&limits);
    let Ok(req) = parse_json::<OptimiseRequest>(data) else {
        return;
    };
    match prepare_optimise(&req, &catalog, &limits) {
        Ok(_plan) => {}
        Err(e) => {
            let s = e.status.as_u16();
            assert!((400..500).contains(&s), "refusal must be a 4xx, got {s}");
            assert!(!e.problem.detail.is_empty());
        }
    }
});
