//! Unfolding stored half/quarter distributions to the full circle, and folding back.
//!
//! Mirror rules (STANDARDS.md §3.3 "expand EULUMDAT symmetry before interpolating"; LM-63-2002 §3
//! for the IES horizontal-angle sets):
//! * [`Symmetry::C0C180`] (data C 0–180, IES H 0–180, LDT Isym 2): I(C) = I(360° − C).
//! * [`Symmetry::C90C270`] (data C 90–270, IES H 90–270, LDT Isym 3): I(C) = I(180° − C mod 360°).
//! * [`Symmetry::Quadrant`] (data C 0–90, IES H 0–90, LDT Isym 4): both of the above.
//! * [`Symmetry::Rotational`]: one plane, used for every C.
//!
//! The full table holds every mirror image of every stored plane (so each stored node stays a
//! node, exactly), plus planes 0° and 360°. A target plane whose folded angle is not a stored
//! node (only possible for 0°/360° when a 90–270 set lacks 180°) is linearly interpolated between
//! the two neighbouring stored planes.

use super::model::{IntensityTable, Symmetry, TableError};

const EPS: f64 = 1e-6;

/// The stored C-range of a symmetry, degrees.
pub fn domain(sym: Symmetry) -> (f64, f64) {
    match sym {
        Symmetry::None => (0.0, 360.0),
        Symmetry::Rotational => (0.0, 0.0),
        Symmetry::C0C180 => (0.0, 180.0),
        Symmetry::C90C270 => (90.0, 270.0),
        Symmetry::Quadrant => (0.0, 90.0),
    }
}

/// Map a full-circle C (degrees, 0..=360) into the stored range of `sym`.
pub fn fold_angle(sym: Symmetry, c: f64) -> f64 {
    match sym {
        Symmetry::None => c,
        Symmetry::Rotational => 0.0,
        Symmetry::C0C180 => {
            if c <= 180.0 {
                c
            } else {
                360.0 - c
            }
        }
        Symmetry::C90C270 => {
            if c < 90.0 {
                180.0 - c
            } else if c > 270.0 {
                540.0 - c
            } else {
                c
            }
        }
        Symmetry::Quadrant => {
            let h = fold_angle(Symmetry::C0C180, c);
            if h <= 90.0 { h } else { 180.0 - h }
        }
    }
}

fn images(sym: Symmetry, s: f64) -> Vec<f64> {
    match sym {
        Symmetry::None | Symmetry::Rotational => vec![s],
        Symmetry::C0C180 => vec![s, 360.0 - s],
        Symmetry::C90C270 => vec![s, (180.0 - s).rem_euclid(360.0)],
        Symmetry::Quadrant => vec![s, 180.0 - s, 180.0 + s, 360.0 - s],
    }
}

/// Unfold stored planes to a full table.
///
/// `c` are the stored C angles (ascending, inside [`domain`]), `cd` is C-major
/// (`cd[i * gamma.len() + j]`). For `Symmetry::None` the planes are used as they are and the
/// closing 360° plane is added by [`IntensityTable::new`] when missing.
pub fn unfold(
    sym: Symmetry,
    c: &[f64],
    gamma: Vec<f64>,
    cd: &[f64],
) -> Result<IntensityTable, TableError> {
    let ng = gamma.len();
    if c.is_empty() || cd.len() != c.len() * ng {
        return Err(TableError(
            "stored planes and intensities do not match".into(),
        ));
    }
    if matches!(sym, Symmetry::None) {
        return IntensityTable::new(c.to_vec(), gamma, cd.to_vec());
    }
    if matches!(sym, Symmetry::Rotational) || c.len() == 1 {
        return IntensityTable::new(vec![0.0], gamma, cd[..ng].to_vec());
    }
    let mut targets: Vec<f64> = vec![0.0, 360.0];
    for &s in c {
        for t in images(sym, s) {
            if (-EPS..=360.0 + EPS).contains(&t) {
                targets.push(t.clamp(0.0, 360.0));
            }
        }
    }
    targets.sort_by(f64::total_cmp);
    targets.dedup_by(|a, b| (*a - *b).abs() < EPS);
    let mut out = Vec::with_capacity(targets.len() * ng);
    for &t in &targets {
        let f = fold_angle(sym, t);
        let i = c.partition_point(|&x| x < f - EPS);
        if i < c.len() && (c[i] - f).abs() < EPS {
            out.extend_from_slice(&cd[i * ng..(i + 1) * ng]);
        } else {
            // between stored planes i-1 and i (clamped at the ends of the stored range)
            let (a, b) = if i == 0 {
                (0, 0)
            } else if i >= c.len() {
                (c.len() - 1, c.len() - 1)
            } else {
                (i - 1, i)
            };
            let w = if a == b {
                0.0
            } else {
                ((f - c[a]) / (c[b] - c[a])).clamp(0.0, 1.0)
            };
            for j in 0..ng {
                let va = cd[a * ng + j];
                let vb = cd[b * ng + j];
                out.push(va + (vb - va) * w);
            }
        }
    }
    IntensityTable::new(targets, gamma, out)
}

/// Fold a full table back to the planes inside the stored range of `sym`
/// (returns C angles and C-major intensities). Inverse of [`unfold`] on the stored nodes.
pub fn fold(table: &IntensityTable, sym: Symmetry) -> (Vec<f64>, Vec<f64>) {
    let ng = table.gamma_angles().len();
    let (lo, hi) = domain(sym);
    let mut c = Vec::new();
    let mut cd = Vec::new();
    for (i, &ci) in table.c_angles().iter().enumerate() {
        let inside = if matches!(sym, Symmetry::None) {
            ci < 360.0 - EPS
        } else {
            ci >= lo - EPS && ci <= hi + EPS
        };
        if inside {
            c.push(ci);
            cd.extend_from_slice(&table.values()[i * ng..(i + 1) * ng]);
        }
    }
    (c, cd)
}
