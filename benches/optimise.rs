//! Layouts scored per second for the standard two-lane M-class case (2 × 3.5 m lanes, 2 m
//! footways, S 30 m, H 10 m, AEC Italo 1 IES, R3, class M4): one layout = build and validate
//! the scheme, grid-free evaluation, compliance checks with margins, EN 13201-5 energy.
//!
//! The plain figures after the criterion runs include an A/B of early rejection
//! (docs/OPTIMISE.md) on max-spacing searches, interleaved: `on` (after the luminance pass and
//! after TI), `lum` (after the luminance pass only) and `off`. For callgrind,
//! `ROADLUX_OPTIMISE_BENCH="sweep|lumen|glare on|lum|off N"` runs one such search over N
//! heights (`lumen`: × 7 flux factors; `glare`: 5–7 m × tilts 15–30°, where TI binds) and exits
//! (instructions per layout = the difference of two N over the difference of their layouts,
//! docs/PERFORMANCE.md).

use std::time::Instant;

use criterion::{Criterion, Throughput, criterion_group};
use roadlux::calc;
use roadlux::optimise::fast::{Needs, evaluate_metrics};
use roadlux::optimise::{
    Control, Outcome, Request, Spacing, SpacingSearch, Values, Vary, optimise, plan,
};
use roadlux::scheme::Scheme;
use roadlux::surface::Surface;

#[path = "support/cpu_clock.rs"]
mod cpu_clock;
#[path = "../tests/optimise/support.rs"]
mod support;

/// The allocator of the `roadlux` binary (src/main.rs), so the figures are those of the CLI
/// and the service.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn request(n: usize) -> Request {
    // n fixed spacings around 30 m: every combination is one layout of the standard case
    let spacings: Vec<f64> = (0..n).map(|i| 28.0 + 4.0 * i as f64 / n as f64).collect();
    Request {
        base: support::standard("M4"),
        spacing: Spacing::Values(Values::List(spacings)),
        vary: Vary::default(),
        ..Request::default()
    }
}

/// A designer's search: the largest spacing 20–50 m in 2 m steps, refined to 0.5 m around each
/// change of verdict, for `heights` mounting heights 8 m + 4 m·i/`heights` × tilts 0, 5, 10
/// and 15°. Above ≈ 33 m at 10 m (M4) L̄ fails: those layouts are rejected early.
fn sweep_request(heights: usize) -> Request {
    Request {
        base: support::standard("M4"),
        vary: Vary {
            height_m: Values::List(
                (0..heights)
                    .map(|i| 8.0 + 4.0 * i as f64 / heights as f64)
                    .collect(),
            ),
            tilt_deg: Values::List(vec![0.0, 5.0, 10.0, 15.0]),
            ..Vary::default()
        },
        spacing: Spacing::Max(SpacingSearch {
            min_m: 20.0,
            max_m: 50.0,
            step_m: 2.0,
            refine_m: Some(0.5),
        }),
        ..Request::default()
    }
}

/// [`sweep_request`] at low mounting heights with high tilts: 5 m + 2 m·i/`heights` × tilts
/// 15, 20, 25 and 30°, 12–40 m. At 5 m fTI fails (M4, 15 %) at short spacings where L̄, Uo and
/// Ul still hold: those layouts are rejected after the TI pass.
fn glare_request(heights: usize) -> Request {
    let mut req = sweep_request(heights);
    req.vary.height_m = Values::List(
        (0..heights)
            .map(|i| 5.0 + 2.0 * i as f64 / heights as f64)
            .collect(),
    );
    req.vary.tilt_deg = Values::List(vec![15.0, 20.0, 25.0, 30.0]);
    req.spacing = Spacing::Max(SpacingSearch {
        min_m: 12.0,
        max_m: 40.0,
        step_m: 2.0,
        refine_m: Some(0.5),
    });
    req
}

/// [`sweep_request`] over lumen packages: flux factors 0.8, 1.0, …, 2.0 per height and tilt
/// (groups of 7 layouts sharing their geometry). L̄ binds the low factors; for the high ones a
/// ratio (Uo, Ul) binds, at the same spacing for each, so their refinement values coincide and
/// are scored once per geometry.
fn lumen_request(heights: usize) -> Request {
    let mut req = sweep_request(heights);
    req.vary.flux_factor = Values::List((4..=10).map(|i| 0.2 * i as f64).collect());
    req
}

/// Early rejection: `on` (both stages), `lum` (luminance stage only) or `off`.
fn run_sweep(req: &Request, gate: &str) -> Outcome {
    let p = plan(req)
        .unwrap()
        .with_early_rejection(gate != "off")
        .with_ti_rejection(gate == "on");
    roadlux::optimise::run(&p, &Control::none()).unwrap()
}

/// `ROADLUX_OPTIMISE_BENCH="sweep on|lum|off N"`: one search (for callgrind), then exit.
fn callgrind_mode() -> bool {
    let Ok(mode) = std::env::var("ROADLUX_OPTIMISE_BENCH") else {
        return false;
    };
    let w: Vec<&str> = mode.split_whitespace().collect();
    let [what, on, n] = w[..] else {
        panic!("ROADLUX_OPTIMISE_BENCH=\"sweep|lumen|glare on|lum|off N\", got {mode:?}");
    };
    let n = n.parse().unwrap();
    let req = match what {
        "sweep" => sweep_request(n),
        "lumen" => lumen_request(n),
        "glare" => glare_request(n),
        _ => panic!("ROADLUX_OPTIMISE_BENCH: sweep, lumen or glare, got {what:?}"),
    };
    assert!(
        matches!(on, "on" | "lum" | "off"),
        "ROADLUX_OPTIMISE_BENCH: on, lum or off, got {on:?}"
    );
    let out = run_sweep(&req, on);
    println!(
        "{} layouts, {} re-verified",
        out.layouts_evaluated, out.layouts_verified
    );
    true
}

fn bench(c: &mut Criterion) {
    let spec = support::standard("M4");
    let scheme = Scheme::new_with(spec, Default::default(), &|n| Surface::builtin(n)).unwrap();

    let mut g = c.benchmark_group("optimise");
    g.throughput(Throughput::Elements(1));
    g.bench_function("full_evaluate_one_layout", |b| {
        b.iter(|| calc::evaluate(&scheme, &calc::Control::none()).unwrap())
    });
    g.bench_function("fast_metrics_one_layout", |b| {
        b.iter(|| {
            evaluate_metrics(
                &scheme,
                Needs {
                    vertical: false,
                    ti: true,
                    // the footways: no class, not lit areas of D_P
                    skip_strips: 0b101,
                },
            )
        })
    });
    let n = 2000;
    let req = request(n);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("optimise_2000_layouts", |b| {
        b.iter(|| optimise(&req, &Control::none()).unwrap())
    });
    g.finish();

    // plain figures as well: layouts per second over a longer run (all cores), by the wall
    // clock and by the on-CPU time of all threads of the process
    let run = |label: &str, req: &Request| {
        let p = plan(req).unwrap();
        let cpu0 = cpu_clock::process_ns();
        let t = Instant::now();
        let out = roadlux::optimise::run(&p, &Control::none()).unwrap();
        let dt = t.elapsed();
        let cpu = cpu_clock::process_ns()
            .zip(cpu0)
            .map(|(b, a)| (b - a) as f64 * 1e-9);
        let threads = rayon::current_num_threads();
        let n = out.layouts_evaluated as f64;
        println!(
            "standard case, {label}: {} layouts in {:.3} s = {:.0} layouts/s on {threads} threads \
             ({} re-verified in full){}",
            out.layouts_evaluated,
            dt.as_secs_f64(),
            n / dt.as_secs_f64(),
            out.layouts_verified,
            cpu.map(|c| format!(
                "; on-CPU {:.0} layouts per CPU-second = {:.0}/s on {threads} unpreempted threads",
                n / c,
                n / c * threads as f64
            ))
            .unwrap_or_default(),
        );
    };
    // every layout its own geometry (20 000 spacings)
    run("20 000 spacings", &request(20_000));
    // a designer's sweep: 4 000 spacings × 5 dimming levels (layouts of one spacing share
    // their geometry sums and differ only in f_Φ)
    let mut req = request(4_000);
    req.vary.flux_factor = Values::List(vec![0.6, 0.7, 0.8, 0.9, 1.0]);
    run("4 000 spacings × 5 flux factors", &req);

    // early rejection A/B, interleaved: the same searches with both stages of the gate, the
    // luminance stage only, and none; then where TI binds
    for (what, req) in [("", sweep_request(40)), (" at 5–7 m", glare_request(40))] {
        ab_rounds(what, &req);
    }
}

/// Three rounds of the searches `req` with early rejection `on`, `lum` and `off`, interleaved.
fn ab_rounds(what: &str, req: &Request) {
    for round in 1..=3 {
        for gate in ["on", "lum", "off"] {
            let cpu0 = cpu_clock::process_ns();
            let t = Instant::now();
            let out = run_sweep(req, gate);
            let dt = t.elapsed().as_secs_f64();
            let cpu = cpu_clock::process_ns()
                .zip(cpu0)
                .map(|(b, a)| (b - a) as f64 * 1e-9);
            let n = out.layouts_evaluated as f64;
            println!(
                "max-spacing searches{what} (160 combinations), round {round}, early \
                 rejection {gate:<3}: {} layouts in {dt:.3} s = {:.0} layouts/s{}",
                out.layouts_evaluated,
                n / dt,
                cpu.map(|c| format!(", {:.0} layouts per CPU-second", n / c))
                    .unwrap_or_default(),
            );
        }
    }
}

criterion_group!(benches, bench);

fn main() {
    if callgrind_mode() {
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
