//! I(C, γ) look-ups per second on a real 73 × 181 file (AEC ITALO 1, uniform 5° × 1° grid:
//! the O(1) fast path) and on the Interlab file (γ 0.5° steps with a 130.5° → 180° gap: binary
//! search in γ), plus parse time. Run:
//! `cargo bench --bench photometry -- --warm-up-time 1 --measurement-time 3`
use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use roadlux::photometry::{ParseOptions, Photometry, parse};

fn load(name: &str) -> (String, Photometry) {
    let path = format!(
        "{}/tests/fixtures/photometry/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).expect("fixture");
    let p = parse(&text, &ParseOptions::default())
        .expect("fixture parses")
        .photometry;
    (text, p)
}

/// Directions spread over the sphere (deterministic LCG), as an evaluator would ask for them.
fn directions(n: usize) -> Vec<(f64, f64)> {
    let mut s: u64 = 0x2545_F491_4F6C_DD1D;
    let mut next = || {
        s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n).map(|_| (next() * 360.0, next() * 90.0)).collect()
}

fn bench(c: &mut Criterion) {
    const N: usize = 4096;
    let dirs = directions(N);
    let mut g = c.benchmark_group("photometry_lookup");
    g.throughput(Throughput::Elements(N as u64));
    for name in [
        "aec_italo1_5p5_s05_3.140-3m.ies",
        "interlab_ipt_fotometria1_gamma_gap.ies",
    ] {
        let (_, p) = load(name);
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut sum = 0.0;
                for &(cc, gg) in &dirs {
                    sum += p.intensity(black_box(cc), black_box(gg));
                }
                sum
            })
        });
    }
    g.finish();
    let (text, _) = load("aec_italo1_5p5_s05_3.140-3m.ies");
    c.bench_function("parse_aec_ies", |b| {
        b.iter(|| parse(black_box(&text), &ParseOptions::default()).is_ok())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
