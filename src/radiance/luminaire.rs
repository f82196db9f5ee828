//! Luminaires as Radiance light sources: the intensity table as a `brightdata` data file over
//! (C, γ) and a `.cal` mapping each ray into the luminaire's own, rotated and tilted frame.
//!
//! Why not ies2rad: it mirrors files whose horizontal angles run 90–270, scales by the IES units,
//! the candela multiplier and a lamp colour/efficacy table, and models the luminous opening
//! from the file's dimensions; every one of those would need undoing to reproduce the engine.
//! A data file over the engine's own unfolded table, interpolated linearly by Radiance in C and
//! γ, is the engine's bilinear look-up (STANDARDS.md §3.2) with nothing in between.
//!
//! Radiometric scale: a `light` sphere of radius R whose radiance is I/(179·π·R²) W/(sr·m²)
//! (179 lm/W is Radiance's white efficacy) has the intensity I in every direction (projected area
//! πR²), so `rtrace -I` × 179 is illuminance in lux and `rtrace` × 179 is luminance in cd/m²
//! (the scene is grey, so the (0.265, 0.670, 0.065) channel weights sum to the one value).

use super::rtable::num;
use crate::photometry::IntensityTable;
use std::fmt::Write as _;

/// Name of the shared luminaire `.cal` file inside an export.
pub const LUMINAIRE_CAL: &str = "luminaire.cal";

/// Radiance's luminous efficacy of white light, lm/W (the `WHTEFFICACY` constant of Radiance).
pub const WHITE_EFFICACY: f64 = 179.0;

/// The intensity table as a Radiance data file: first axis C (degrees, 0–360 with the closing
/// plane), second axis γ (degrees); values in cd, C-major with γ fastest — the layout of
/// [`IntensityTable::values`]. A table with a single γ angle is written as a 1-D file over C.
/// No comments: older Radiance data-file readers refuse them.
pub fn intensity_data_file(t: &IntensityTable) -> String {
    let mut s = String::new();
    let g = t.gamma_angles();
    let c = t.c_angles();
    let _ = writeln!(s, "{}", if g.len() > 1 { 2 } else { 1 });
    let axis = |s: &mut String, v: &[f64]| {
        let _ = write!(s, "0 0 {}", v.len());
        for (i, x) in v.iter().enumerate() {
            if i % 12 == 0 {
                s.push('\n');
            } else {
                s.push(' ');
            }
            s.push_str(&num(*x));
        }
        s.push('\n');
    };
    axis(&mut s, c);
    if g.len() > 1 {
        axis(&mut s, g);
    }
    for row in t.values().chunks(g.len()) {
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                s.push(if i % 10 == 0 { '\n' } else { ' ' });
            }
            s.push_str(&num(*v));
        }
        s.push('\n');
    }
    s
}

/// One placed luminaire, in the world frame of STANDARDS.md §1.1 (metres, degrees).
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedLuminaire {
    /// Light centre (x, y, z), m.
    pub position: [f64; 3],
    /// Orientation ψ: angle of the C0 direction from +x, degrees (STANDARDS.md §1.2 step 1).
    pub rotation_deg: f64,
    /// Tilt δ about the C0–C180 axis, degrees, positive raises the C90 end (§1.2 step 2).
    pub tilt_deg: f64,
    /// Multiplier on the table's candela values (flux factor × MF), dimensionless.
    pub multiplier: f64,
}

/// Which luminaires light a point, as the engine decides it (STANDARDS.md §4.4). The window is
/// evaluated by `luminaire.cal` from the lit point (the origin of Radiance's shadow ray), so one
/// scene reproduces the engine's per-point selection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Window {
    /// Every luminaire of the scene lights every point (renderings, physical runs).
    All,
    /// Luminance: x_lum − x_point within [lo, hi] m; optionally |y_point − y_lum| ≤ lateral m.
    Longitudinal {
        lo: f64,
        hi: f64,
        lateral: Option<f64>,
    },
    /// Illuminance: horizontal distance point → luminaire foot ≤ reach m.
    Radial { reach: f64 },
}

/// The `brightdata` modifier, `light` material and source sphere for one luminaire.
/// `data_file` holds the luminaire's table; `gamma_range` its first and last γ (degrees):
/// outside them the intensity is 0, as in the engine (STANDARDS.md §3.3).
pub fn luminaire_primitives(
    id: &str,
    l: &PlacedLuminaire,
    data_file: &str,
    gamma_range: (f64, f64),
    one_d: bool,
    radius_m: f64,
    window: Window,
) -> String {
    let a1 = l.multiplier / (WHITE_EFFICACY * std::f64::consts::PI * radius_m * radius_m);
    let idx = if one_d { "l_c" } else { "l_c l_g" };
    let n_str = 3 + if one_d { 1 } else { 2 };
    let (mode, w1, w2, w3) = match window {
        Window::All => (0, 0.0, 0.0, 0.0),
        Window::Longitudinal { lo, hi, lateral } => (1, lo, hi, lateral.unwrap_or(-1.0)),
        Window::Radial { reach } => (2, reach, 0.0, 0.0),
    };
    format!(
        "# luminaire {id}: centre ({x}, {y}, {z}) m, rotation {psi} deg, tilt {del} deg, \
         multiplier {mult}\n\
         void brightdata {id}_dist\n{n_str} l_corr {data_file} {cal} {idx}\n0\n\
         11 {a1} {psi} {del} {g0} {g1} {mode} {x} {y} {w1} {w2} {w3}\n\n\
         {id}_dist light {id}_light\n0\n0\n3 1 1 1\n\n\
         {id}_light sphere {id}\n0\n0\n4 {x} {y} {z} {r}\n\n",
        x = num(l.position[0]),
        y = num(l.position[1]),
        z = num(l.position[2]),
        psi = num(l.rotation_deg),
        del = num(l.tilt_deg),
        mult = num(l.multiplier),
        cal = LUMINAIRE_CAL,
        a1 = num(a1),
        g0 = num(gamma_range.0),
        g1 = num(gamma_range.1),
        w1 = num(w1),
        w2 = num(w2),
        w3 = num(w3),
        r = num(radius_m),
    )
}

/// The shared luminaire `.cal` (frame recipe of STANDARDS.md §1.2, windows of §4.4).
pub fn luminaire_cal() -> String {
    r#"{ luminaire.cal — type C intensity tables as Radiance brightdata, written by roadlux.
  Usage:
      void brightdata lum_dist
      5 l_corr table.dat luminaire.cal l_c l_g
      0
      11 A1 PSI DELTA GMIN GMAX WMODE XL YL W1 W2 W3
  A1    = multiplier / (179 * PI * R^2): candela -> radiance of a light sphere of radius R
          (projected area PI R^2 in every direction; 179 lm/W = Radiance white efficacy)
  PSI   = rotation: angle of the C0 direction from +x, degrees  (STANDARDS.md 1.2 step 1)
  DELTA = tilt about the C0-C180 axis, degrees, positive raises the C90 end (step 2)
  GMIN, GMAX = measured gamma range; the intensity is 0 outside it (STANDARDS.md 3.3)
  WMODE = which points this luminaire lights (STANDARDS.md 4.4), tested at the lit point
          (the origin of the shadow ray, P - D*Ts); XL, YL = luminaire foot, m:
          0 = every point (physical scene, renderings);
          1 = luminance window: W1 <= XL - x_point <= W2, and |y_point - YL| <= W3 if W3 >= 0;
          2 = illuminance window: horizontal distance point -> foot <= W1.

  Frame (STANDARDS.md 1.2):  e_C0  = (cos psi, sin psi, 0)
                             e_C90 = (-sin psi cos delta, cos psi cos delta, sin delta)
                             n     = (-sin psi sin delta, cos psi sin delta, -cos delta)
  The ray arrives from the lit point, so the emitted direction is v = -(Dx, Dy, Dz);
  gamma = acos(v.n), C = atan2(v.e_C90, v.e_C0) mod 360, both in DEGREES (Acos/Atan2
  return radians).
}
l_psi = A2*DEGREE;
l_del = A3*DEGREE;
l_v0 = -(Dx*cos(l_psi) + Dy*sin(l_psi));
l_v90 = -(-Dx*sin(l_psi)*cos(l_del) + Dy*cos(l_psi)*cos(l_del) + Dz*sin(l_del));
l_vn = -(-Dx*sin(l_psi)*sin(l_del) + Dy*cos(l_psi)*sin(l_del) - Dz*cos(l_del));
l_gamma = Acos(l_vn)/DEGREE;
l_c = mod(Atan2(l_v90, l_v0)/DEGREE, 360);
l_g = bound(A4, l_gamma, A5);
l_dx = arg(7) - (Px - Dx*Ts);
l_dy = arg(8) - (Py - Dy*Ts);
l_lat = if(arg(11) + .5, if(abs(l_dy) - arg(11) - 1e-6, 0, 1), 1);
l_long = if(arg(9) - l_dx - 1e-6, 0, if(l_dx - arg(10) - 1e-6, 0, l_lat));
l_rad = if(l_dx*l_dx + l_dy*l_dy - arg(9)*arg(9) - 1e-6, 0, 1);
l_in = select(arg(6) + 1, 1, l_long, l_rad);
l_corr(v) = if(A4 - l_gamma - 1e-7, 0, if(l_gamma - A5 - 1e-7, 0, l_in*A1*v));
"#
    .to_string()
}
