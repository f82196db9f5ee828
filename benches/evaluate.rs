//! Evaluation benchmarks (issue 4 §7).
//!
//! * standard case: 2 × 3.5 m lanes (R3) between 2 m footways, single-sided row at the kerb,
//!   S = 30 m, H = 10 m, real luminaire (aec_italo1 IES), 2 observers, TI, illuminance grids of
//!   every strip, EIR — single-threaded (1-thread rayon pool) and on the default pool;
//! * long road: 1 km field at a 0.5 m grid (longitudinal and transverse), same cross-section.
//!
//! Run: `cargo bench --bench evaluate -- --warm-up-time 1 --measurement-time 3`.
//! The contribution counts are printed once so that ns per luminaire·point can be derived.

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use roadlux::calc::{Control, Isa, contribution_count, evaluate, evaluate_on};
use roadlux::photometry::{ParseOptions, Photometry, parse};
use roadlux::scheme::{RowSpec, Rules, Scheme, SchemeSpec, StripKind, StripSpec};

#[path = "support/cpu_clock.rs"]
mod cpu_clock;

/// The binary's allocator (src/main.rs), as the other benchmarks (an evaluation allocates its
/// grids and results; alternated with glibc's malloc on the ninth session's host, the same
/// time within the noise).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn luminaire() -> Arc<Photometry> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/photometry/aec_italo1_5p5_s05_3.140-3m.ies"
    );
    let text = std::fs::read_to_string(path).expect("fixture");
    Arc::new(
        parse(&text, &ParseOptions::default())
            .expect("parses")
            .photometry,
    )
}

fn scheme(rules: Rules) -> Scheme {
    let mut row = RowSpec::new(luminaire(), 2.0, 30.0, 10.0);
    row.maintenance_factor = 0.8;
    Scheme::new(SchemeSpec {
        profile: vec![
            StripSpec::other("fw-l", StripKind::Footway, 2.0),
            StripSpec::carriageway("c", 7.0, 2, "R3"),
            StripSpec::other("fw-r", StripKind::Footway, 2.0),
        ],
        rows: vec![row],
        arrangements: vec![],
        rules,
    })
    .expect("valid scheme")
}

fn long_rules() -> Rules {
    Rules {
        field_length_m: Some(1000.0),
        d_m: Some(0.5),
        points_per_lane: 7,
        illum_d_max_m: 0.5,
        ..Rules::default()
    }
}

/// Mean on-CPU time per evaluation on a 1-thread pool, µs, with the kernels built for `isa`.
fn cpu_time_per_eval(pool: &rayon::ThreadPool, isa: Isa, s: &Scheme, n: usize) -> Option<f64> {
    pool.install(|| {
        let t0 = cpu_clock::thread_ns()?;
        for _ in 0..n {
            black_box(evaluate_on(isa, black_box(s), &Control::none()).unwrap());
        }
        Some((cpu_clock::thread_ns()? - t0) as f64 / n as f64 / 1000.0)
    })
}

fn bench(c: &mut Criterion) {
    let standard = scheme(Rules::default());
    let long = scheme(long_rules());
    let cs = contribution_count(&standard);
    let cl = contribution_count(&long);
    eprintln!(
        "standard: {} contributions (L {}, E {}, EIR {} of which {} shared with L, TI {}); \
         long road: {} (L {}, E {}, EIR {} of which {} shared, TI {})",
        cs.total(),
        cs.luminance,
        cs.illuminance,
        cs.eir,
        cs.eir_shared,
        cs.ti,
        cl.total(),
        cl.luminance,
        cl.illuminance,
        cl.eir,
        cl.eir_shared,
        cl.ti
    );
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    // best of 5 batches: the least disturbed by the other processes on the machine
    let best_on = |isa: Isa, s: &Scheme, n: usize| {
        (0..5)
            .filter_map(|_| cpu_time_per_eval(&one, isa, s, n))
            .fold(None, |m: Option<f64>, v| {
                Some(m.map_or(v, |m: f64| m.min(v)))
            })
    };
    let best = |s: &Scheme, n: usize| best_on(Isa::detect(), s, n);
    // A/B in one run: the kernels' baseline (SSE2) build against the AVX2 build, batches
    // interleaved so that both see the same load
    if Isa::has_avx2() {
        let (mut base, mut avx2) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..5 {
            base = base.min(best_on(Isa::Baseline, &standard, 200).unwrap_or(f64::NAN));
            avx2 = avx2.min(best_on(Isa::Avx2, &standard, 200).unwrap_or(f64::NAN));
        }
        eprintln!(
            "on-CPU, 1 thread, A/B interleaved: standard, baseline build of the kernels \
             {base:.1} µs/evaluation, AVX2 build {avx2:.1} µs/evaluation"
        );
    }
    if let (Some(a), Some(b)) = (best(&standard, 500), best(&long, 1)) {
        eprintln!(
            "on-CPU, 1 thread: standard {a:.1} µs/evaluation = {:.1} ns/contribution \
             ({:.1} ns per one computed); long road {:.1} ms = {:.1} ns/contribution",
            a * 1000.0 / cs.total() as f64,
            a * 1000.0 / (cs.total() - cs.eir_shared) as f64,
            b / 1000.0,
            b * 1000.0 / cl.total() as f64
        );
    }
    c.bench_function("standard/1 thread", |b| {
        one.install(|| b.iter(|| evaluate(black_box(&standard), &Control::none()).unwrap()))
    });
    c.bench_function("standard/default pool", |b| {
        b.iter(|| evaluate(black_box(&standard), &Control::none()).unwrap())
    });
    let mut g = c.benchmark_group("long road 1 km 0.5 m");
    g.sample_size(10);
    g.bench_function("1 thread", |b| {
        one.install(|| b.iter(|| evaluate(black_box(&long), &Control::none()).unwrap()))
    });
    g.bench_function("default pool", |b| {
        b.iter(|| evaluate(black_box(&long), &Control::none()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
