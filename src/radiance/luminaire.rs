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
    /// Orientation ψ: angle of the file's C0 direction from +x, degrees (STANDARDS.md §1.2
    /// step 1).
    pub rotation_deg: f64,
    /// C of the street side in the file's frame, degrees: the tilt and roll axes follow it.
    pub street_side_c_deg: f64,
    /// Tilt δ about the horizontal axis at C = c_street − 90°, degrees, positive raises the
    /// street side (§1.2 step 2).
    pub tilt_deg: f64,
    /// Roll ρ about the street-side axis, degrees (§1.2 step 3).
    pub roll_deg: f64,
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
    /// Veiling luminance at an eye (STANDARDS.md §4.6, §5): the luminaire counts with weight
    /// k_age/θ² (θ in degrees between the line of sight and the direction to it) when it is
    /// ahead (0 < σ·(x_lum − x_eye) ≤ max_distance), not screened and θ_min ≤ θ ≤ θ_max. The
    /// line of sight is (σ cos s, 0, −sin s) with s = `sight_down_deg`. rtrace -I at the eye with
    /// that normal then returns L_v = Σ k_age·E_eye/θ².
    Veiling {
        sigma: f64,
        k_age: f64,
        theta_min_deg: f64,
        theta_max_deg: f64,
        tan_screen: f64,
        /// Screening by the true elevation angle instead of the transverse plane.
        true_elevation: bool,
        max_distance_m: f64,
        sight_down_deg: f64,
    },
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
    // reals after A5: mode, foot (x, y), then the window's own values, padded to 12 so that
    // every mode has the same argument count (the .cal never reads past arg(17))
    let mut w: Vec<f64> = match window {
        Window::All => vec![0.0],
        Window::Longitudinal { lo, hi, lateral } => vec![1.0, lo, hi, lateral.unwrap_or(-1.0)],
        Window::Radial { reach } => vec![2.0, reach],
        Window::Veiling {
            sigma,
            k_age,
            theta_min_deg,
            theta_max_deg,
            tan_screen,
            true_elevation,
            max_distance_m,
            sight_down_deg,
        } => vec![
            3.0,
            sigma,
            k_age,
            theta_min_deg,
            theta_max_deg,
            tan_screen,
            if true_elevation { 1.0 } else { 0.0 },
            max_distance_m,
            sight_down_deg,
        ],
    };
    w.insert(1, l.position[0]);
    w.insert(2, l.position[1]);
    w.resize(11, 0.0);
    w.push(l.position[2]);
    // the street-aligned frame of calc::frame: ψ' = ψ + (c_street − 90°), θ = c_street − 90°
    let theta = l.street_side_c_deg - 90.0;
    let psi_street = (l.rotation_deg + theta).rem_euclid(360.0);
    w.push(l.roll_deg);
    w.push(theta);
    let reals: Vec<String> = w.iter().map(|v| num(*v)).collect();
    format!(
        "# luminaire {id}: centre ({x}, {y}, {z}) m, rotation {psi} deg, street side C {cs} deg, \
         tilt {del} deg, roll {rho} deg, multiplier {mult}\n\
         void brightdata {id}_dist\n{n_str} l_corr {data_file} {cal} {idx}\n0\n\
         19 {a1} {psi_street} {del} {g0} {g1} {reals}\n\n\
         {id}_dist light {id}_light\n0\n0\n3 1 1 1\n\n\
         {id}_light sphere {id}\n0\n0\n4 {x} {y} {z} {r}\n\n",
        x = num(l.position[0]),
        y = num(l.position[1]),
        z = num(l.position[2]),
        psi = num(l.rotation_deg),
        psi_street = num(psi_street),
        del = num(l.tilt_deg),
        mult = num(l.multiplier),
        cs = num(l.street_side_c_deg),
        rho = num(l.roll_deg),
        cal = LUMINAIRE_CAL,
        a1 = num(a1),
        g0 = num(gamma_range.0),
        g1 = num(gamma_range.1),
        reals = reals.join(" "),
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
      19 A1 PSI DELTA GMIN GMAX WMODE XL YL W1 .. W8 ZL RHO THETA
  A1    = multiplier / (179 * PI * R^2): candela -> radiance of a light sphere of radius R
          (projected area PI R^2 in every direction; 179 lm/W = Radiance white efficacy)
  PSI   = azimuth from +x of the street-aligned C0, degrees: rotation + (street side C - 90),
          the frame in which the street side is C90  (STANDARDS.md 1.2 step 1)
  DELTA = tilt about that frame's C0-C180 axis, degrees, positive raises the street side
          (step 2)
  RHO   = roll about the street-side axis after the tilt, degrees, right-handed (step 3)
  THETA = street side C - 90: the file's C = the street-aligned C + THETA
  GMIN, GMAX = measured gamma range; the intensity is 0 outside it (STANDARDS.md 3.3)
  WMODE = which points this luminaire lights (STANDARDS.md 4.4), tested at the lit point
          (the origin of the shadow ray, P - D*Ts); XL, YL = luminaire foot, m:
          0 = every point (physical scene, renderings);
          1 = luminance window: W1 <= XL - x_point <= W2, and |y_point - YL| <= W3 if W3 >= 0;
          2 = illuminance window: horizontal distance point -> foot <= W1;
          3 = veiling luminance at the eye (STANDARDS.md 4.6, 5): weight W2/theta^2 with
              W1 = sigma (viewing direction +1/-1), W2 = age factor, theta (deg) between the
              line of sight (sigma cos W8, 0, -sin W8) and the direction to the luminaire,
              counted for W3 <= theta <= W4, 0 < sigma (XL - x_eye) <= W7 and not screened:
              ZL - z_eye > W5 * (sigma (XL - x_eye)), or W5 * horizontal distance if W6 = 1.
          ZL = light-centre height, m.

  Frame (STANDARDS.md 1.2, docs/FRAME.md), street-aligned, R' = Rz(psi) Rx(delta) Ry(rho):
     e_C0  = (cr cp - sr sd sp, cr sp + sr sd cp, -sr cd)
     e_C90 = (-sp cd, cp cd, sd)
     n     = (-sr cp - cr sd sp, -sr sp + cr sd cp, -cr cd)
  (cp = cos psi, sd = sin delta, sr = sin rho, ...). The ray arrives from the lit point, so
  the emitted direction is v = -(Dx, Dy, Dz); gamma = acos(v.n),
  C = atan2(v.e_C90, v.e_C0) + THETA mod 360, both in DEGREES (Acos/Atan2 return radians).
}
l_psi = A2*DEGREE;
l_del = A3*DEGREE;
l_rho = arg(18)*DEGREE;
l_cpsi = cos(l_psi); l_spsi = sin(l_psi);
l_cdel = cos(l_del); l_sdel = sin(l_del);
l_crho = cos(l_rho); l_srho = sin(l_rho);
l_v0 = -(Dx*(l_crho*l_cpsi - l_srho*l_sdel*l_spsi) + Dy*(l_crho*l_spsi + l_srho*l_sdel*l_cpsi) - Dz*l_srho*l_cdel);
l_v90 = -(-Dx*l_spsi*l_cdel + Dy*l_cpsi*l_cdel + Dz*l_sdel);
l_vn = -(Dx*(-l_srho*l_cpsi - l_crho*l_sdel*l_spsi) + Dy*(-l_srho*l_spsi + l_crho*l_sdel*l_cpsi) - Dz*l_crho*l_cdel);
l_gamma = Acos(l_vn)/DEGREE;
l_c = mod(Atan2(l_v90, l_v0)/DEGREE + arg(19), 360);
l_g = bound(A4, l_gamma, A5);
l_dx = arg(7) - (Px - Dx*Ts);
l_dy = arg(8) - (Py - Dy*Ts);
l_lat = if(arg(11) + .5, if(abs(l_dy) - arg(11) - 1e-6, 0, 1), 1);
l_long = if(arg(9) - l_dx - 1e-6, 0, if(l_dx - arg(10) - 1e-6, 0, l_lat));
l_rad = if(l_dx*l_dx + l_dy*l_dy - arg(9)*arg(9) - 1e-6, 0, 1);
l_ahead = arg(9)*l_dx;
l_screen = if(arg(14) - .5, arg(13)*sqrt(l_dx*l_dx + l_dy*l_dy), arg(13)*l_ahead);
l_hidden = arg(17) - (Pz - Dz*Ts) - l_screen;
l_sd = arg(16)*DEGREE;
l_theta = Acos(Dx*arg(9)*cos(l_sd) - Dz*sin(l_sd))/DEGREE;
l_trange = if(arg(11) - l_theta, 0, if(l_theta - arg(12), 0, arg(10)/(l_theta*l_theta)));
l_vl = if(l_ahead, if(l_ahead - arg(15) - 1e-6, 0, if(l_hidden, 0, l_trange)), 0);
l_in = select(arg(6) + 1, 1, l_long, l_rad, l_vl);
l_corr(v) = if(A4 - l_gamma - 1e-7, 0, if(l_gamma - A5 - 1e-7, 0, l_in*A1*v));
"#
    .to_string()
}
