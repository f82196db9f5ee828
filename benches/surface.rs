//! r-table look-ups per second (issue 3): bilinear (default), quadratic, clamp, α-interpolated,
//! through the `Surface` enum, and the parse of a built-in CSV.
use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use roadlux::surface::{self, LookupOptions, RInterpolation, RTable, Surface, UndefinedCells};

const N: usize = 4096;

/// Deterministic pseudo-random (β, tan ε) pairs covering the whole table (β −360…360°, tan ε 0…13).
fn queries() -> Vec<(f64, f64)> {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..N)
        .map(|_| (720.0 * next() - 360.0, 13.0 * next()))
        .collect()
}

fn bench(c: &mut Criterion) {
    let r3 = surface::builtin("R3").unwrap();
    let q = queries();
    let mut g = c.benchmark_group("surface_r");
    g.throughput(Throughput::Elements(N as u64));

    g.bench_function("bilinear", |b| {
        b.iter(|| {
            q.iter()
                .map(|&(be, t)| r3.r(black_box(be), black_box(t)))
                .sum::<f64>()
        })
    });
    let quad = LookupOptions {
        interpolation: RInterpolation::Quadratic,
        undefined: UndefinedCells::Zero,
    };
    g.bench_function("quadratic", |b| {
        b.iter(|| {
            q.iter()
                .map(|&(be, t)| r3.r_with(black_box(be), black_box(t), &quad))
                .sum::<f64>()
        })
    });
    let clamp = LookupOptions {
        interpolation: RInterpolation::Bilinear,
        undefined: UndefinedCells::ClampToLastDefined,
    };
    g.bench_function("bilinear_clamp", |b| {
        b.iter(|| {
            q.iter()
                .map(|&(be, t)| r3.r_with(black_box(be), black_box(t), &clamp))
                .sum::<f64>()
        })
    });
    let three = RTable::stack(
        "R3 ×3",
        &[(1.0, &r3), (3.0, &r3.scaled(0.9)), (4.5, &r3.scaled(0.8))],
    )
    .unwrap();
    g.bench_function("alpha_3_planes", |b| {
        b.iter(|| {
            q.iter()
                .enumerate()
                .map(|(i, &(be, t))| {
                    three.r_alpha(black_box(be), black_box(t), 0.5 + (i % 8) as f64 * 0.5)
                })
                .sum::<f64>()
        })
    });
    let s = Surface::Table(r3.clone());
    g.bench_function("surface_enum", |b| {
        b.iter(|| {
            q.iter()
                .map(|&(be, t)| s.r(black_box(be), black_box(t)))
                .sum::<f64>()
        })
    });
    g.finish();

    let csv = include_str!("../tables/R3.csv");
    c.bench_function("parse_r3_csv", |b| {
        b.iter(|| surface::parse(black_box(csv)).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
