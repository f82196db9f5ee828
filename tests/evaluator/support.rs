//! Shared helpers of the evaluator tests: r-tables from the fixtures, analytic emitters,
//! scheme builders.
#![allow(dead_code)]

use std::sync::Arc;

use roadlux::photometry::Photometry;
use roadlux::scheme::{RowSpec, Rules, Scheme, SchemeSpec, StripKind, StripSpec};
use roadlux::surface::Surface;

/// A built-in CIE r-table (tables/*.csv embedded by `crate::surface`, STANDARDS.md §8.3).
pub fn table(name: &str) -> Surface {
    Surface::builtin(name).unwrap_or_else(|| panic!("no built-in table {name}"))
}

pub fn isotropic() -> Arc<Photometry> {
    Arc::new(Photometry::analytic("isotropic 1000 cd", |_, _| 1000.0))
}

/// I(γ) = 1000·cos γ for γ ≤ 90°, 0 above (TESTCASES B).
pub fn cosine() -> Arc<Photometry> {
    Arc::new(Photometry::analytic("cosine 1000 cd", |_, g| {
        if g <= 90.0 {
            1000.0 * g.to_radians().cos()
        } else {
            0.0
        }
    }))
}

/// 1000 cd for γ ≤ 90°, 0 above (T4.8).
pub fn uniform_lower() -> Arc<Photometry> {
    Arc::new(Photometry::analytic(
        "uniform 1000 cd lower hemisphere",
        |_, g| {
            if g <= 90.0 { 1000.0 } else { 0.0 }
        },
    ))
}

/// A single luminaire at (x, y, h).
pub fn single(p: Arc<Photometry>, x: f64, y: f64, h: f64) -> RowSpec {
    let mut r = RowSpec::new(p, y, 30.0, h);
    r.x_offset_m = x;
    r.k_range = Some((0, 0));
    r
}

/// A carriageway of `w` m with `lanes` lanes on `surface` and the given rows.
pub fn road(w: f64, lanes: usize, surface: Surface, rows: Vec<RowSpec>, rules: Rules) -> Scheme {
    Scheme::new(SchemeSpec {
        profile: vec![StripSpec::carriageway_with("c", w, lanes, "test", surface)],
        rows,
        arrangements: vec![],
        rules,
    })
    .unwrap()
}

/// A carriageway (7 m, 2 lanes) between two 2 m footways.
pub fn road_with_footways(surface: Surface, rows: Vec<RowSpec>, rules: Rules) -> Scheme {
    Scheme::new(SchemeSpec {
        profile: vec![
            StripSpec::other("fw-left", StripKind::Footway, 2.0),
            StripSpec::carriageway_with("c", 7.0, 2, "test", surface),
            StripSpec::other("fw-right", StripKind::Footway, 2.0),
        ],
        rows,
        arrangements: vec![],
        rules,
    })
    .unwrap()
}

pub fn rel(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        a.abs()
    } else {
        ((a - b) / b).abs()
    }
}
