//! r-tables as Radiance `plasdata` data files plus the angle `.cal` file.
//!
//! The road luminance of EN 13201-3 / CIE 140 is L = Σ I·r(β, tan ε)/H² (STANDARDS.md §2) with
//! r = q·cos³ε (§8.1). Radiance's `plasdata` material returns, for each light source,
//! L = spec · f · E⊥ where E⊥ is the illuminance the source gives on the surface and f is the
//! value of the material's function (measured against rtrace in `tests/radiance.rs`). With the
//! function returning f = q/spec = r/(spec·cos³ε) the road luminance is exactly q·E = I·r/H².
//!
//! The talk's files (2004 Radiance workshop; RoadRad's `r-table.cal` and `*-table.dat`) are
//! corrected here; each fix is stated in the header of [`rtable_cal`]:
//!
//! 1. `Acos`/`Asin` return radians; the talk compared them with axes in degrees.
//! 2. The talk's data-file slide declared the axes in the wrong order (20 β values first, then
//!    29 ε values) while the values run 29 rows × 20 columns; here the first axis is tan ε
//!    (29 values), the second β (20 values), values tan-ε-major, β fastest.
//! 3. The talk interpolated in ε degrees (axis = atan of the tan ε grid); EN 13201-3 and the
//!    engine interpolate linearly in tan ε (§3.2). Here the axis *is* tan ε, so Radiance's
//!    multilinear data interpolation is the engine's bilinear look-up.
//! 4. Beyond the last row (tan ε = 12) Radiance extrapolates a data file linearly for one
//!    division and then tapers harmonically; the table is not defined there and the engine
//!    uses r = 0 (§3.3). The `.cal` returns 0 beyond the last tan ε and clamps the index.
//! 5. α (observation angle): the talk stored three α planes {0°, 1°, 90°} with only 1°
//!    populated and indexed α at a constant 1°. Here a single-plane table is written as a
//!    2-D (tan ε, β) file; a multi-plane table is written as a 3-D (α, tan ε, β) file of its
//!    real planes (no all-zero padding planes, which would pull r towards 0 between 0° and 1°)
//!    and the α index is either the table's reference α (EN convention α = 1°, the default) or
//!    the real angle between the line of sight and the road, clamped to the planes' range and
//!    interpolated linearly in α — see [`AlphaMode`].

use crate::surface::{RTable, UndefinedCells};
use std::fmt::Write as _;

/// Which observation angle α the exported road material uses for a multi-plane r-table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AlphaMode {
    /// The table's reference plane (α nearest 1°): the EN 13201-3 convention that r is taken at
    /// α = 1° whatever the real geometry (STANDARDS.md §1.3). Default.
    #[default]
    Reference,
    /// The real angle between the line of sight and the road plane, asin(−Dz) of the viewing
    /// ray, clamped to [α_min, α_max] of the table, linear between planes.
    Real,
}

/// Name of the shared road `.cal` file inside an export.
pub const RTABLE_CAL: &str = "road_rtable.cal";

/// Format a number for a Radiance file: shortest round-trip form, no exponent surprises.
pub(crate) fn num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    // 12 significant digits: far beyond Radiance's float data values, and stable text.
    let s = format!("{:.12e}", v);
    let parsed: f64 = s.parse().unwrap_or(v);
    let plain = format!("{}", parsed);
    if plain.len() <= 24 { plain } else { s }
}

/// The r-table as a Radiance data file: values r × 10⁴ (the published unit), axes tan ε then
/// β in degrees (2-D), or α in degrees, tan ε, β (3-D, one block per α plane) when the table
/// has several planes. Interpolation by Radiance is then linear in tan ε and β (STANDARDS.md
/// §3.2, the engine's bilinear look-up) and, for 3-D, linear in α. No comments: older
/// Radiance data-file readers do not accept them (the material in the .rad file describes it).
pub fn rtable_data_file(t: &RTable) -> String {
    rtable_data_file_with(t, UndefinedCells::Zero)
}

/// Replace, in every tan ε row, the trailing run of 0 ("not defined") cells by the last
/// defined value of the row — the node fill of the `clamp` rule (STANDARDS.md §3.3), so that
/// Radiance's linear interpolation over the filled nodes is the engine's clamped look-up.
pub fn clamp_undefined(r: &[f64], n_beta: usize) -> Vec<f64> {
    let mut out = r.to_vec();
    for row in out.chunks_mut(n_beta) {
        if let Some(last) = row.iter().rposition(|&v| v != 0.0) {
            let v = row[last];
            for c in &mut row[last + 1..] {
                *c = v;
            }
        }
    }
    out
}

/// [`rtable_data_file`] with the given treatment of "not defined" cells (§3.3): `Zero` writes
/// them as 0, `ClampToLastDefined` writes the row's last defined value.
pub fn rtable_data_file_with(t: &RTable, undefined: UndefinedCells) -> String {
    let mut s = String::new();
    let planes = t.planes();
    let _ = writeln!(s, "{}", if planes.len() > 1 { 3 } else { 2 });
    let axis = |s: &mut String, v: &[f64]| {
        let _ = write!(s, "0 0 {}", v.len());
        for x in v {
            let _ = write!(s, " {}", num(*x));
        }
        s.push('\n');
    };
    if planes.len() > 1 {
        let alphas: Vec<f64> = planes.iter().map(|p| p.alpha_deg).collect();
        axis(&mut s, &alphas);
    }
    axis(&mut s, t.tan_eps());
    axis(&mut s, t.beta());
    let nb = t.beta().len();
    let write_plane = |s: &mut String, r: &[f64]| {
        let r = match undefined {
            UndefinedCells::Zero => r.to_vec(),
            UndefinedCells::ClampToLastDefined => clamp_undefined(r, nb),
        };
        for row in r.chunks(nb) {
            let line: Vec<String> = row.iter().map(|v| num(v * 1e4)).collect();
            let _ = writeln!(s, "{}", line.join(" "));
        }
    };
    if planes.len() > 1 {
        for p in planes {
            write_plane(&mut s, &p.r);
        }
    } else {
        write_plane(&mut s, &planes[0].r);
    }
    s
}

/// The `plasdata` material for a road strip over `data_file` (written by
/// [`rtable_data_file`]). `spec` is the specular fraction Radiance uses for indirect light
/// (the direct luminance does not depend on it, see the module doc); it is set to π·Q0 so a
/// run with ambient bounces treats the road as a reflector of about its real reflectance.
pub fn plasdata_material(
    name: &str,
    data_file: &str,
    t: &RTable,
    spec: f64,
    alpha: AlphaMode,
) -> String {
    let planes = t.planes();
    let (amin, amax) = (planes[0].alpha_deg, planes[planes.len() - 1].alpha_deg);
    let idx = if planes.len() > 1 {
        "r_alpha r_tane r_beta"
    } else {
        "r_tane r_beta"
    };
    let n_str = 3 + if planes.len() > 1 { 3 } else { 2 };
    format!(
        "# road surface {tname}: plasdata over {data_file}; reals: 0 0 0 spec | tan_eps_max | \
         alpha mode (0 reference, 1 real) | alpha_ref | alpha_min | alpha_max\n\
         # {data_file}: {dims}, values r x 1e4, beta fastest{prov}\n\
         void plasdata {name}\n{n_str} r_q {data_file} {cal} {idx}\n0\n9 0 0 0 {spec} {tmax} {mode} {aref} {amin} {amax}\n",
        tname = t.name.replace('\n', " "),
        dims = if planes.len() > 1 {
            format!(
                "axes alpha deg [{}], tan(eps) [{}], beta deg [{}]",
                planes.len(),
                t.tan_eps().len(),
                t.beta().len()
            )
        } else {
            format!(
                "axes tan(eps) [{}], beta deg [{}]",
                t.tan_eps().len(),
                t.beta().len()
            )
        },
        prov = if t.provenance.is_empty() {
            String::new()
        } else {
            format!("; source: {}", t.provenance.replace('\n', " "))
        },
        cal = RTABLE_CAL,
        spec = num(spec),
        tmax = num(t.tan_max()),
        mode = match alpha {
            AlphaMode::Reference => 0,
            AlphaMode::Real => 1,
        },
        aref = num(t.reference_plane().alpha_deg),
        amin = num(amin),
        amax = num(amax),
    )
}

/// The corrected angle file for `plasdata` r-table roads (shared by every road material).
pub fn rtable_cal() -> String {
    r#"{ road_rtable.cal — CIE r-table road surfaces for Radiance's plasdata material.
  Written by roadlux. Reproduces the EN 13201-3 / CIE 140 road luminance
      L = sum_k I_k * r(beta, tan eps) / H_k^2        (STANDARDS.md section 2)
  with r = q cos^3(eps) taken from the data file (r x 1e4) by linear interpolation in
  tan(eps) and beta (STANDARDS.md 3.2).

  Usage (one material per surface; see the .rad file):
      void plasdata road
      5 r_q table.dat road_rtable.cal r_tane r_beta              (2-D table)
      6 r_q table.dat road_rtable.cal r_alpha r_tane r_beta      (3-D table, alpha planes)
      0
      9 0 0 0 SPEC TANMAX AMODE AREF AMIN AMAX
  A4 = SPEC: specular fraction (only affects indirect light; the direct luminance is
       spec * r_q * E = q * E exactly); A5 = TANMAX: last tan(eps) row of the table;
  A6 = AMODE: 0 = r at the reference plane AREF (EN convention, alpha = 1 deg),
       1 = r at the real observation angle asin(-Dz), clamped to [AMIN, AMAX].
  The colour is 0 0 0: no Lambertian part, all reflection comes from the table.

  Index and value functions are called by Radiance with the unit vector (x, y, z)
  towards the light source; (Dx, Dy, Dz) is the viewing ray (observer -> point).

  Corrections to the 2004 workshop talk's r-table.cal / data file:
   1. Acos/Asin return RADIANS; every angle below is converted with /DEGREE before it
      is compared with an axis in degrees (the talk compared radians with degrees).
   2. Axis order: the talk's data-file slide declared 20 beta values first and 29
      epsilon values second while the numbers run 29 rows x 20 columns. Here the first
      axis is tan(eps) (29 values) and the second beta (20 values), beta fastest.
   3. Interpolation variable: the talk's axis was eps in degrees (atan of the tan grid)
      so Radiance interpolated linearly in eps; EN 13201-3 interpolates in tan(eps).
      Here the axis holds the tan(eps) values themselves.
   4. Cut-off: beyond the last row (tan eps = 12) Radiance would extrapolate the data
      linearly for one division and then taper; the table is not defined there and the
      standard uses r = 0. r_q returns 0 beyond TANMAX; the index is clamped.
   5. beta: the plan angle between observer -> point and point -> luminaire foot, folded
      into [0, 180] (r(beta) = r(360 - beta)); undefined (set to 0) right under a
      luminaire, where every table row is constant in beta.
   6. alpha: the talk carried three alpha planes {0, 1, 90} with only 1 deg populated;
      interpolating towards the all-zero padding planes would pull r to 0 below 1 deg.
      Only the table's real planes are written; see A6 for the two alpha modes.
}
r_hyp(a, b) : sqrt(a*a + b*b);
r_tan(x, y, z) = if(z - 1e-9, r_hyp(x, y)/z, 1e9);
r_tane(x, y, z) = bound(0, r_tan(x, y, z), A5);
r_cosb(x, y) = (Dx*x + Dy*y) / (r_hyp(Dx, Dy)*r_hyp(x, y));
r_beta(x, y, z) = if(r_hyp(x, y) - 1e-9, if(r_hyp(Dx, Dy) - 1e-9, Acos(r_cosb(x, y))/DEGREE, 0), 0);
r_alpha(x, y, z) = if(A6 - .5, bound(A8, Asin(-Dz)/DEGREE, A9), A7);
r_q(v, x, y, z) = if(r_tan(x, y, z) - A5 - 1e-9, 0, v / (10000 * A4 * z*z*z));
"#
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::AlphaPlane;

    /// The counts Radiance reads before each argument list must match the arguments given.
    fn check_counts(prim: &str) {
        let body: Vec<&str> = prim.lines().filter(|l| !l.starts_with('#')).collect();
        for l in &body[1..4] {
            let mut it = l.split_whitespace();
            let n: usize = it.next().unwrap().parse().unwrap();
            assert_eq!(it.count(), n, "argument count in `{l}`");
        }
    }

    #[test]
    fn numbers_are_short_and_exact_enough() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(294.00000000000006), "294");
        assert_eq!(num(-1.5), "-1.5");
        assert_eq!(num(0.1 + 0.2), "0.3");
        let tiny: f64 = num(1e-20).parse().unwrap();
        assert!((tiny - 1e-20).abs() < 1e-31);
        let third: f64 = num(1.0 / 3.0).parse().unwrap();
        assert!((third - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn plasdata_argument_counts_match() {
        let two = RTable::new(
            "t",
            vec![0.0, 1.0],
            vec![0.0, 180.0],
            vec![
                AlphaPlane {
                    alpha_deg: 1.0,
                    r: vec![0.01; 4],
                },
                AlphaPlane {
                    alpha_deg: 3.0,
                    r: vec![0.02; 4],
                },
            ],
        )
        .unwrap();
        let m = plasdata_material("m", "t.dat", &two, 0.2, AlphaMode::Real);
        check_counts(&m);
        assert!(m.contains("r_alpha r_tane r_beta"));
        assert!(
            m.contains(" 1 1 1 3\n"),
            "mode real, α ref 1, range 1–3: {m}"
        );
    }

    #[test]
    fn clamp_fills_only_trailing_undefined_cells() {
        let r = vec![3.0, 0.0, 2.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(
            clamp_undefined(&r, 5),
            vec![3.0, 0.0, 2.0, 2.0, 2.0, 5.0, 5.0, 5.0, 5.0, 5.0]
        );
    }

    #[test]
    fn luminaire_argument_counts_match() {
        use crate::radiance::luminaire::{PlacedLuminaire, Window, luminaire_primitives};
        let l = PlacedLuminaire {
            position: [1.0, 2.0, 8.0],
            rotation_deg: 90.0,
            street_side_c_deg: 0.0,
            tilt_deg: 5.0,
            roll_deg: 2.0,
            multiplier: 0.8,
        };
        for w in [
            Window::All,
            Window::Radial { reach: 40.0 },
            Window::Longitudinal {
                lo: -40.0,
                hi: 96.0,
                lateral: None,
            },
            Window::Veiling {
                sigma: -1.0,
                k_age: 10.0,
                theta_min_deg: 1.5,
                theta_max_deg: 60.0,
                tan_screen: 0.36,
                true_elevation: true,
                max_distance_m: 500.0,
                sight_down_deg: 1.0,
            },
        ] {
            let p = luminaire_primitives("lum0", &l, "p.dat", (0.0, 180.0), false, 0.01, w);
            for block in p.split("\n\n").filter(|b| !b.trim().is_empty()) {
                check_counts(block);
            }
        }
    }
}
