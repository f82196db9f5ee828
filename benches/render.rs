//! Picture and report benchmarks on the two-lane example (examples/two-lane-m-class.json):
//! plan SVG and PNG of the road luminance (worst observer), the observer view at 640 × 360 on
//! a one-thread pool, and the full PDF report (evaluation excluded, done once up front).
//!
//! Run: `cargo bench --bench render -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use roadlux::api::dto::scheme::SchemeRequest;
use roadlux::api::pictures::{self, Format};
use roadlux::api::service::{self, Catalog};
use roadlux::calc::Control;
use roadlux::config::Limits;
use roadlux::jobs::Ctl;
use roadlux::render::{ColorMap, PlanSpec, Quantity, plan, raster, view};

fn bench(c: &mut Criterion) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/two-lane-m-class.json"
    );
    let req: SchemeRequest = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let limits = Limits::default();
    let p = service::prepare(&req, &Catalog::new(&limits), &limits).unwrap();
    let parts = service::compute(&p, &Control::none()).unwrap_or_else(|_| panic!());
    let spec = PlanSpec {
        area: "road".into(),
        quantity: Quantity::Luminance,
        observer: None,
        colormap: ColorMap::Viridis,
    };
    c.bench_function("plan_svg", |b| {
        b.iter(|| black_box(plan::plan_svg(&p.scheme, &parts.ev, &spec).unwrap()))
    });
    let svg = plan::plan_svg(&p.scheme, &parts.ev, &spec).unwrap();
    c.bench_function("plan_png_from_svg", |b| {
        b.iter(|| black_box(raster::png(&svg, 1.5).unwrap()))
    });
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let vs = view::ViewSpec {
        area: "road".into(),
        ..view::ViewSpec::default()
    };
    c.bench_function("observer_view_640x360_one_thread", |b| {
        b.iter(|| {
            one.install(|| {
                black_box(view::observer_view(&p.scheme, &parts.ev, &vs, &Control::none()).unwrap())
            })
        })
    });
    let ctl = Ctl::new();
    c.bench_function("report_pdf", |b| {
        b.iter(|| black_box(pictures::report(&p, &parts, Format::Pdf, &ctl).unwrap()))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
