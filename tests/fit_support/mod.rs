//! The scene of the image closed loop (docs/SURFACE-FIT.md § Closed loop): shared by the
//! Radiance test (tests/radiance.rs renders it with rpict) and the fixture test
//! (tests/surface_fit.rs reads the committed rpict picture of it).
//!
//! Footway 2 m | carriageway 7 m | footway 2 m, one row of an IES luminaire at y = 2 m,
//! 10 m high, every 30 m; the carriageway's surface is the measured brdf1345 table at
//! α = 1° and 3° (tables/alpha, tables/SOURCES.md § alpha/). Luminance windows 30 H both
//! ways: the engine sums every luminaire the exported (window-free) Radiance scene has
//! within the table's reach (tan ε ≤ 12).

#![allow(dead_code)] // each test file uses its part

use std::sync::Arc;

use roadlux::photometry::{ParseOptions, Photometry, parse};
use roadlux::scheme::{RowSpec, Rules, Scheme, SchemeSpec, StripKind, StripSpec};
use roadlux::surface::rtable::RTable;
use roadlux::surface::{Surface, read_csv};

pub fn repo(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn luminaire() -> Arc<Photometry> {
    let text = std::fs::read_to_string(repo(
        "tests/fixtures/photometry/aec_italo1_5p5_s05_3.140-3m.ies",
    ))
    .unwrap();
    Arc::new(parse(&text, &ParseOptions::default()).unwrap().photometry)
}

/// The measured surface at α = 1° and 3° (the 4.5° plane is left out: SOURCES.md calls it
/// implausible).
pub fn brdf1345() -> RTable {
    let p = |a: &str| {
        read_csv(
            &std::fs::read_to_string(repo(&format!("tables/alpha/brdf1345_alpha{a}.csv"))).unwrap(),
        )
        .unwrap()
    };
    let (a1, a3) = (p("1"), p("3"));
    let mut t = RTable::stack("brdf1345", &[(1.0, &a1), (3.0, &a3)]).unwrap();
    t.q0_nominal = None;
    t
}

/// One plane of a table as a single-plane table (the EN evaluation then uses it as is).
pub fn plane_table(t: &RTable, k: usize) -> RTable {
    let p = t.planes()[k].clone();
    let mut one = RTable::new(
        format!("{} α = {}°", t.name, p.alpha_deg),
        t.tan_eps().to_vec(),
        t.beta().to_vec(),
        vec![roadlux::surface::rtable::AlphaPlane {
            alpha_deg: 1.0,
            r: p.r,
        }],
    )
    .unwrap();
    one.q0_nominal = None;
    one
}

pub fn scheme(surface: RTable) -> Scheme {
    let mut row = RowSpec::new(luminaire(), 2.0, 30.0, 10.0);
    row.maintenance_factor = 0.8;
    let rules = Rules {
        window_towards_h: 30.0,
        window_beyond_h: 30.0,
        ..Rules::default()
    };
    Scheme::new(SchemeSpec {
        profile: vec![
            StripSpec::other("fw-l", StripKind::Footway, 2.0),
            StripSpec::carriageway_with("c", 7.0, 2, "brdf1345", Surface::Table(Arc::new(surface))),
            StripSpec::other("fw-r", StripKind::Footway, 2.0),
        ],
        rows: vec![row],
        arrangements: vec![],
        rules,
    })
    .unwrap()
}

/// Picture size of every view.
pub const WIDTH: usize = 200;
pub const HEIGHT: usize = 120;

/// The camera views, as Radiance view strings (eye height, lane):
/// - 1.5 m eyes 100 m before the field, one per lane, seeing the road 88–130 m ahead:
///   α ≤ 0.98°, where the real-α material is the 1° plane (clamped below it);
/// - 2.5 m eyes 30 m before the field, seeing the road 15–45 m ahead: α ≥ 3.2°, the 3°
///   plane (clamped above it).
pub fn views() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for (lane, y) in [("lane1", 3.75), ("lane2", 7.25)] {
        out.push((
            format!("eye1.5-{lane}"),
            view(-100.0, y, 1.5, 88.0, 130.0, 5.0),
        ));
        out.push((
            format!("eye2.5-{lane}"),
            view(-30.0, y, 2.5, 15.0, 45.0, 30.0),
        ));
    }
    out
}

/// A -vtv view from (x, y, z) looking along +x, its vertical angle spanning the road from
/// `near` to `far` m ahead, `vh` degrees wide.
pub fn view(x: f64, y: f64, z: f64, near: f64, far: f64, vh: f64) -> String {
    let (lo, hi) = ((z / near).atan(), (z / far).atan());
    let mid = (lo + hi) / 2.0;
    format!(
        "-vtv -vp {x} {y} {z} -vd {} 0 {} -vu 0 0 1 -vh {vh} -vv {} -vs 0 -vl 0",
        mid.cos(),
        -mid.sin(),
        // the edge rays of a view centred at `mid` are ±vv/2 from it
        (lo - hi).to_degrees()
    )
}

/// A deterministic sequence in [0, 1).
pub fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}
