//! Values derived from an intensity table: luminous flux, downward flux, Imax, I at γ = 70/80/90°,
//! light output ratio and the throw direction (street side).

use super::model::{IntensityTable, Photometry, SourceFormat};

/// Derived photometric values. Fluxes in lm, intensities in cd, angles in degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct Derived {
    /// Total luminous flux of the table, lm (see [`flux_between`] for the rule).
    pub flux_lm: f64,
    /// Flux emitted below the horizontal (γ ≤ 90°), lm.
    pub downward_flux_lm: f64,
    /// Largest tabulated intensity, cd, and its direction (first occurrence, C-major order).
    pub imax_cd: f64,
    pub imax_c_deg: f64,
    pub imax_gamma_deg: f64,
    /// max over the C-planes of I(C, γ) at γ = 70°, 80°, 90° (EN 13201-2 G*-classes), cd.
    pub i70_cd: f64,
    pub i80_cd: f64,
    pub i90_cd: f64,
    /// Light output ratio = flux / rated lamp flux, when the lamp flux is known (relative
    /// photometry). `None` for absolute photometry.
    pub lor: Option<f64>,
    /// Flux-weighted azimuth of the light emitted at γ 50°–75°, degrees in [0, 360): the
    /// direction a road luminaire throws its light (towards the carriageway, STANDARDS.md §1.2).
    /// `None` when the distribution is (close to) rotationally symmetric.
    pub throw_c_deg: Option<f64>,
    /// Mean resultant length of that azimuth distribution, 0..1 (0 = no preferred direction).
    pub throw_strength: f64,
}

/// Below this resultant length no throw direction is reported (rotationally symmetric).
pub const THROW_NONE_BELOW: f64 = 0.02;
/// Below this resultant length the street side found from the throw is flagged as ambiguous.
pub const THROW_AMBIGUOUS_BELOW: f64 = 0.05;

/// ∫ I(γ) sin γ dγ over `[lo, hi]` (degrees) for one C-plane, in cd·sr per radian of C:
/// for each γ segment the mean of the two end intensities times the segment's solid-angle
/// factor cos γ₁ − cos γ₂ (plus interpolated end points when `lo`/`hi` fall between nodes).
/// Zero outside the measured γ range (STANDARDS.md §3.3).
fn plane_integral(gamma: &[f64], vals: &[f64], lo: f64, hi: f64) -> f64 {
    let n = gamma.len();
    if n < 2 {
        return 0.0;
    }
    let lo = lo.max(gamma[0]);
    let hi = hi.min(gamma[n - 1]);
    if hi <= lo {
        return 0.0;
    }
    let interp = |x: f64| -> f64 {
        let i = gamma.partition_point(|&g| g <= x).clamp(1, n - 1);
        let (g0, g1) = (gamma[i - 1], gamma[i]);
        let t = ((x - g0) / (g1 - g0)).clamp(0.0, 1.0);
        vals[i - 1] + (vals[i] - vals[i - 1]) * t
    };
    let mut sum = 0.0;
    let mut prev_cos = lo.to_radians().cos();
    let mut prev_i = interp(lo);
    for (j, &g) in gamma.iter().enumerate() {
        if g <= lo {
            continue;
        }
        if g >= hi {
            break;
        }
        let cos = g.to_radians().cos();
        sum += 0.5 * (prev_i + vals[j]) * (prev_cos - cos);
        prev_cos = cos;
        prev_i = vals[j];
    }
    sum += 0.5 * (prev_i + interp(hi)) * (prev_cos - hi.to_radians().cos());
    sum
}

/// Luminous flux emitted between γ = `lo` and `hi` (degrees), lm.
///
/// Rule — trapezoid over solid angle (TESTCASES.md T1.1 "plain linear trapezoid over (γ, C)";
/// reproduces the Photometric Toolbox fluxes 9 217.18 / 5 834.2 / 828.32 lm to the printed
/// digits): Φ = Σ_C-segments ΔC · ½ (F(C_i) + F(C_i+1)) with, per plane,
/// F = Σ_γ-segments ½ (I_j + I_j+1) (cos γ_j − cos γ_j+1), i.e. the mean intensity of each
/// (γ, C) cell times its solid angle, on the planes unfolded to 0°…360° (the closing plane
/// equals C = 0°, so the 359°→360° segment of a 0–359 file is included). Intensities as in the model (candela multiplier applied, ballast
/// factor not applied, TESTCASES.md T1.2).
pub fn flux_between(t: &IntensityTable, lo: f64, hi: f64) -> f64 {
    let c = t.c_angles();
    let g = t.gamma_angles();
    let ng = g.len();
    let v = t.values();
    let per_plane: Vec<f64> = (0..c.len())
        .map(|i| plane_integral(g, &v[i * ng..(i + 1) * ng], lo, hi))
        .collect();
    let mut sum = 0.0;
    for i in 0..c.len() - 1 {
        sum += 0.5 * (per_plane[i] + per_plane[i + 1]) * (c[i + 1] - c[i]).to_radians();
    }
    sum
}

/// Throw direction: resultant of the unit azimuth vectors of the distinct C-planes, each
/// weighted by the flux it carries at γ 50°–75° (plane integral × its share of the circle).
/// Returns (azimuth in degrees [0, 360) or None, resultant length 0..1).
pub fn throw_direction(t: &IntensityTable) -> (Option<f64>, f64) {
    let c = t.c_angles();
    let g = t.gamma_angles();
    let ng = g.len();
    let v = t.values();
    let m = c.len() - 1; // distinct planes (the last is the 360° copy of 0°)
    if m < 2 {
        return (None, 0.0);
    }
    let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
    for i in 0..m {
        let prev = if i == 0 { c[m - 1] - 360.0 } else { c[i - 1] };
        let next = c[i + 1];
        let share = 0.5 * (next - prev);
        let w = plane_integral(g, &v[i * ng..(i + 1) * ng], 50.0, 75.0) * share;
        let a = c[i].to_radians();
        sx += w * a.cos();
        sy += w * a.sin();
        sw += w;
    }
    if sw <= 0.0 {
        return (None, 0.0);
    }
    let r = (sx * sx + sy * sy).sqrt() / sw;
    if r < THROW_NONE_BELOW {
        return (None, r);
    }
    let az = sy.atan2(sx).to_degrees().rem_euclid(360.0);
    // snap tiny round-off so a throw exactly along C90 reads 90, not 89.9999999
    let snapped = if (az - az.round()).abs() < 1e-9 {
        az.round() % 360.0
    } else {
        az
    };
    (Some(snapped), r)
}

impl Photometry {
    /// Derived values (flux by trapezoid over solid angle, Imax, I70/80/90, LOR, throw).
    pub fn derived(&self) -> Derived {
        let t = &self.table;
        let flux = flux_between(t, 0.0, 180.0);
        let down = flux_between(t, 0.0, 90.0);
        let ng = t.gamma_angles().len();
        let (mut imax, mut ic, mut ig) = (0.0, 0usize, 0usize);
        for (k, &val) in t.values().iter().enumerate() {
            if val > imax {
                imax = val;
                ic = k / ng;
                ig = k % ng;
            }
        }
        let max_at = |gamma: f64| {
            t.c_angles()
                .iter()
                .map(|&c| t.intensity(c, gamma))
                .fold(0.0, f64::max)
        };
        let lor = match self.meta.lamp_flux_lm {
            Some(l) if l > 0.0 && !self.meta.absolute_photometry => Some(flux / l),
            _ => None,
        };
        let (throw_c_deg, throw_strength) = throw_direction(t);
        Derived {
            flux_lm: flux,
            downward_flux_lm: down,
            imax_cd: imax,
            imax_c_deg: t.c_angles()[ic],
            imax_gamma_deg: t.gamma_angles()[ig],
            i70_cd: max_at(70.0),
            i80_cd: max_at(80.0),
            i90_cd: max_at(90.0),
            lor,
            throw_c_deg,
            throw_strength,
        }
    }

    /// The C angle (degrees) of the street side (carriageway side) of this luminaire, and
    /// whether that choice is ambiguous (STANDARDS.md §1.2).
    ///
    /// * EULUMDAT (and analytic emitters, which follow the same convention): C90 by definition
    ///   of the format ⇒ `(90, false)`.
    /// * IES: the file does not say (US practice puts the street side at H = 0°, files
    ///   converted from LDT keep H = C, street side at 90°). We take the throw direction
    ///   ([`Derived::throw_c_deg`]) snapped to the nearest multiple of 90° (a luminaire's
    ///   axes), and flag it ambiguous when the throw is weak (resultant length <
    ///   [`THROW_AMBIGUOUS_BELOW`]), absent (rotational symmetry; then 90° is returned), or more
    ///   than 30° away from the axis it was snapped to.
    pub fn default_street_side_c(&self) -> (f64, bool) {
        match self.format {
            SourceFormat::Eulumdat | SourceFormat::Analytic => (90.0, false),
            SourceFormat::Ies => {
                let (az, r) = throw_direction(&self.table);
                match az {
                    None => (90.0, true),
                    Some(a) => {
                        let snapped = ((a / 90.0).round() * 90.0).rem_euclid(360.0);
                        let off = ((a - snapped + 180.0).rem_euclid(360.0) - 180.0).abs();
                        (snapped, r < THROW_AMBIGUOUS_BELOW || off > 30.0)
                    }
                }
            }
        }
    }
}
