//! Work of the standard case in instructions, for the CI gate of docs/PERFORMANCE.md (wall
//! clocks drift by 2× on a shared host; callgrind's instruction count does not).
//!
//! `instructions evaluate N` runs N full evaluations of the standard two-lane M-class case
//! (tests/optimise/support.rs: 2 × 3.5 m lanes, 2 m footways, S 30 m, H 10 m, AEC Italo 1 IES,
//! R3), `instructions optimise N` an optimisation over N fixed spacings of it (every layout
//! built, validated, scored grid-free and checked, the best re-verified). Run on one thread
//! (`RAYON_NUM_THREADS=1`) under `valgrind --tool=callgrind`, two runs with different N give
//! the instructions per evaluation or per layout as the difference over ΔN, set-up excluded
//! (`.ci/instructions.sh`).

use std::hint::black_box;

use roadlux::calc;
use roadlux::optimise::{Control, Request, Spacing, Values, optimise};
use roadlux::scheme::Scheme;
use roadlux::surface::Surface;

#[path = "../tests/optimise/support.rs"]
mod support;

/// The binary's allocator, as the other benchmarks.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // `cargo bench` passes `--bench`: nothing to measure then
    let (what, n) = match (args.first().map(String::as_str), args.get(1)) {
        (Some(w @ ("evaluate" | "optimise")), Some(n)) => (w.to_string(), n.parse().unwrap()),
        (Some("counts"), _) => {
            let spec = support::standard("M4");
            let s = Scheme::new_with(spec, Default::default(), &|n| Surface::builtin(n)).unwrap();
            println!("{:?}", calc::contribution_count(&s));
            return;
        }
        _ => {
            eprintln!(
                "usage: instructions evaluate|optimise N, or instructions counts (see .ci/instructions.sh)"
            );
            return;
        }
    };
    let n: usize = n;
    if what == "evaluate" {
        let spec = support::standard("M4");
        let scheme = Scheme::new_with(spec, Default::default(), &|n| Surface::builtin(n)).unwrap();
        for _ in 0..n {
            black_box(calc::evaluate(black_box(&scheme), &calc::Control::none()).unwrap());
        }
    } else {
        // spacings 28 m + 2 mm·i: the first layouts are the same whatever N
        let spacings: Vec<f64> = (0..n).map(|i| 28.0 + 0.002 * i as f64).collect();
        let req = Request {
            base: support::standard("M4"),
            spacing: Spacing::Values(Values::List(spacings)),
            ..Request::default()
        };
        let out = optimise(&req, &Control::none()).unwrap();
        black_box(out);
    }
}
