//! The one intensity model that both readers (IES LM-63, EULUMDAT) produce.
//!
//! Conventions (STANDARDS.md §1.2): photometric type C; C is the azimuth of the half-plane,
//! counter-clockwise seen from above, in degrees, unfolded to the full circle [0°, 360°] with a
//! closing plane at 360° equal to the 0° plane; γ is the angle from the luminaire's downward axis
//! (nadir), in degrees, 0°..=180°. Intensities are in candela for the luminaire *as rated*
//! (EULUMDAT cd/klm already multiplied by the flux of lamp set 1 in klm; IES values already
//! multiplied by the candela multiplier, and by the TILT factor when a tilt angle was given).
//! The IES ballast factor is *not* in the table (TESTCASES.md T1.2); it is kept in
//! [`Metadata::ballast_factor`] for the scheme's flux factor f_Φ (STANDARDS.md §2).
//!
//! Interpolation: bilinear in (C, γ), exact at nodes, continuous across 360°/0° (closing plane)
//! and across γ gaps; zero outside the measured γ range (below the first or above the last
//! measured γ) — STANDARDS.md §3.2/§3.3.

use crate::axis::{inverse_gaps, uniform_step};

/// Largest luminous intensity a table may hold, cd (road luminaires reach 10⁵ cd; the bound
/// keeps Φ = ∫ I dΩ and every E = I·cos/d² finite even with the largest flux factor).
pub const MAX_INTENSITY_CD: f64 = 1.0e9;

/// A full C/γ intensity table, cd.
///
/// Invariants (enforced by [`IntensityTable::new`]):
/// * `c` strictly ascending, `c[0] == 0`, last == 360 (the closing plane is a copy of C = 0);
///   a table with a single C-plane (rotational symmetry) is stored as two planes 0 and 360.
/// * `gamma` strictly ascending inside [0, 180], at least one value.
/// * every intensity at most [`MAX_INTENSITY_CD`], so that the flux and every illuminance
///   formed from it stay finite;
/// * `cd` is C-major: `cd[ic * gamma.len() + ig]`, every value finite and ≥ 0.
#[derive(Debug, Clone, PartialEq)]
pub struct IntensityTable {
    c: Vec<f64>,
    gamma: Vec<f64>,
    cd: Vec<f64>,
    /// Some(step) when the C angles are equidistant (fast path: index by division).
    c_step: Option<f64>,
    /// Some(step) when the γ angles are equidistant and start at 0.
    gamma_step: Option<f64>,
    /// 1/(a[i+1] − a[i]) per cell of each axis, for the calculation's look-ups (built once
    /// here, not per evaluation).
    c_inv_gap: Vec<f64>,
    gamma_inv_gap: Vec<f64>,
}

/// Why a table could not be built.
#[derive(Debug, Clone, PartialEq)]
pub struct TableError(pub String);

impl std::fmt::Display for TableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for TableError {}

impl IntensityTable {
    /// Build a table from C angles already unfolded to the full circle.
    ///
    /// `c` must start at 0 and be strictly ascending below 360; if it does not end at 360 the
    /// closing plane (copy of C = 0) is appended, so the seam 360°/0° is continuous; if it does,
    /// the given 360° plane is replaced by the C = 0 plane for the same reason. A single
    /// C-plane means rotational symmetry.
    pub fn new(c: Vec<f64>, gamma: Vec<f64>, cd: Vec<f64>) -> Result<Self, TableError> {
        let ng = gamma.len();
        if ng == 0 {
            return Err(TableError("no γ angles".into()));
        }
        if c.is_empty() {
            return Err(TableError("no C angles".into()));
        }
        if cd.len() != c.len() * ng {
            return Err(TableError(format!(
                "expected {} × {} = {} intensities, found {}",
                c.len(),
                ng,
                c.len() * ng,
                cd.len()
            )));
        }
        if gamma
            .iter()
            .any(|g| !g.is_finite() || *g < 0.0 || *g > 180.0)
        {
            return Err(TableError("γ angles must lie in [0°, 180°]".into()));
        }
        if gamma.windows(2).any(|w| w[1] <= w[0]) {
            return Err(TableError("γ angles must be strictly ascending".into()));
        }
        if c.iter().any(|x| !x.is_finite()) || c[0].abs() > 1e-9 {
            return Err(TableError("C angles must start at 0°".into()));
        }
        if c.windows(2).any(|w| w[1] <= w[0]) || *c.last().unwrap() > 360.0 + 1e-9 {
            return Err(TableError(
                "C angles must be strictly ascending within [0°, 360°]".into(),
            ));
        }
        if cd.iter().any(|v| !v.is_finite() || *v < 0.0) {
            return Err(TableError("intensities must be finite and ≥ 0".into()));
        }
        if let Some(v) = cd.iter().find(|v| **v > MAX_INTENSITY_CD) {
            return Err(TableError(format!(
                "an intensity of {v} cd exceeds {MAX_INTENSITY_CD} cd (after the multiplier): \
                 no road luminaire is that bright, and the flux and illuminance would not be finite"
            )));
        }
        let (mut c, mut cd) = (c, cd);
        if c.len() == 1 || (c[c.len() - 1] - 360.0).abs() > 1e-9 {
            c.push(360.0);
            let first: Vec<f64> = cd[..ng].to_vec();
            cd.extend_from_slice(&first);
        } else {
            // closing plane given: force it to be exactly 360 and equal to C = 0 for continuity
            // (measured files sometimes differ slightly between 0° and 360°; readers warn)
            let last = c.len() - 1;
            c[last] = 360.0;
            let (head, tail) = cd.split_at_mut(last * ng);
            tail.copy_from_slice(&head[..ng]);
        }
        let c_step = uniform_step(&c);
        let gamma_step = if gamma[0] == 0.0 {
            uniform_step(&gamma)
        } else {
            None
        };
        Ok(Self {
            c_inv_gap: inverse_gaps(&c),
            gamma_inv_gap: inverse_gaps(&gamma),
            c,
            gamma,
            cd,
            c_step,
            gamma_step,
        })
    }

    /// A table sampled from an analytic distribution `f(C°, γ°) -> cd` on a regular grid
    /// (steps in degrees). Used for analytic test emitters (isotropic, cosine, cone).
    pub fn from_fn(c_step: f64, gamma_step: f64, f: impl Fn(f64, f64) -> f64) -> Self {
        let nc = (360.0 / c_step).round() as usize;
        let ng = (180.0 / gamma_step).round() as usize + 1;
        let c: Vec<f64> = (0..=nc).map(|i| i as f64 * 360.0 / nc as f64).collect();
        let gamma: Vec<f64> = (0..ng)
            .map(|i| i as f64 * 180.0 / (ng - 1) as f64)
            .collect();
        let mut cd = Vec::with_capacity(c.len() * ng);
        for &cc in &c {
            for &g in &gamma {
                cd.push(f(cc % 360.0, g).max(0.0));
            }
        }
        Self::new(c, gamma, cd).expect("regular analytic table is valid")
    }

    /// C angles, degrees, 0..=360.
    pub fn c_angles(&self) -> &[f64] {
        &self.c
    }
    /// γ angles, degrees.
    pub fn gamma_angles(&self) -> &[f64] {
        &self.gamma
    }
    /// 1/(C[i+1] − C[i]) per C cell.
    pub(crate) fn c_inv_gaps(&self) -> &[f64] {
        &self.c_inv_gap
    }
    /// 1/(γ[i+1] − γ[i]) per γ cell.
    pub(crate) fn gamma_inv_gaps(&self) -> &[f64] {
        &self.gamma_inv_gap
    }
    /// All intensities, cd, C-major.
    pub fn values(&self) -> &[f64] {
        &self.cd
    }
    /// Intensity at the node (ic, ig), cd.
    #[inline]
    pub fn at(&self, ic: usize, ig: usize) -> f64 {
        self.cd[ic * self.gamma.len() + ig]
    }

    /// The same table with every intensity multiplied by `k` (≥ 0).
    pub fn scaled(&self, k: f64) -> Self {
        let mut t = self.clone();
        for v in &mut t.cd {
            *v *= k;
        }
        t
    }

    /// Bilinear interpolation I(C, γ) in cd (STANDARDS.md §3.2: linear interpolation is
    /// accepted by CIE 140:2019 for I-tables).
    ///
    /// * Exact at nodes.
    /// * C is wrapped into [0°, 360°); the closing plane makes the seam continuous.
    /// * γ outside the measured range (below the first or beyond the last γ) gives 0
    ///   (STANDARDS.md §3.3); between measured γ values, however far apart (e.g. a gap
    ///   130.5° → 180°), the value is linear between the two neighbours.
    /// * No allocation; O(1) on equidistant axes, O(log n) otherwise.
    #[inline]
    pub fn intensity(&self, c_deg: f64, gamma_deg: f64) -> f64 {
        let ng = self.gamma.len();
        let g0 = self.gamma[0];
        let g_last = self.gamma[ng - 1];
        if !(gamma_deg >= g0 - 1e-9 && gamma_deg <= g_last + 1e-9) {
            return 0.0;
        }
        let gamma_deg = gamma_deg.clamp(g0, g_last);
        let mut c = c_deg;
        if !(0.0..360.0).contains(&c) {
            // rare path: wrap; a tiny negative C becomes 360.0, the closing plane (= C 0°)
            c = c.rem_euclid(360.0);
            if !c.is_finite() {
                return 0.0;
            }
        }
        let (ic, tc) = locate(&self.c, self.c_step, c);
        if ng == 1 {
            return lerp(self.cd[ic], self.cd[ic + 1], tc);
        }
        let (ig, tg) = locate(&self.gamma, self.gamma_step, gamma_deg);
        let base0 = ic * ng + ig;
        let base1 = base0 + ng;
        let i00 = self.cd[base0];
        let i01 = self.cd[base0 + 1];
        let i10 = self.cd[base1];
        let i11 = self.cd[base1 + 1];
        lerp(lerp(i00, i01, tg), lerp(i10, i11, tg), tc)
    }
}

/// Linear blend written so that t = 0 gives exactly `a` and t = 1 exactly `b` (node values are
/// returned bit-for-bit whichever neighbouring cell the look-up lands in).
#[inline(always)]
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a * (1.0 - t) + b * t
}

/// Find the cell `i` with `axis[i] <= x <= axis[i+1]` and the fraction `t` in it.
/// `axis` has at least 2 values and `x` lies in [axis[0], axis[last]].
#[inline]
fn locate(axis: &[f64], step: Option<f64>, x: f64) -> (usize, f64) {
    let n = axis.len();
    let i = match step {
        Some(s) => (((x - axis[0]) / s) as usize).min(n - 2),
        None => axis
            .partition_point(|&a| a <= x)
            .saturating_sub(1)
            .min(n - 2),
    };
    let (a, b) = (axis[i], axis[i + 1]);
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    (i, t)
}

/// File format a photometry was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SourceFormat {
    /// IES LM-63 (any edition; see `Metadata::ies_version`).
    Ies,
    /// EULUMDAT (.ldt).
    Eulumdat,
    /// Built in code (analytic test emitters).
    Analytic,
}

/// Symmetry found in (declared by) the source file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Symmetry {
    /// No symmetry: full 0–360 data.
    None,
    /// Rotational symmetry about the vertical axis (one C-plane).
    Rotational,
    /// Symmetric about the C0–C180 plane (data C 0–180).
    C0C180,
    /// Symmetric about the C90–C270 plane (data C 90–270).
    C90C270,
    /// Symmetric about both planes (data C 0–90).
    Quadrant,
}

/// Descriptive data of a luminaire photometry.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Metadata {
    pub manufacturer: String,
    pub luminaire: String,
    /// Rated lamp flux in lm (sum over lamps), if the file states it (not for absolute photometry).
    pub lamp_flux_lm: Option<f64>,
    /// Input (system) power in W, if stated.
    pub input_watts: Option<f64>,
    /// Luminaire dimensions (length, width, height) in m, if stated.
    pub dimensions_m: Option<[f64; 3]>,
    /// Tilt of the luminaire during measurement, degrees (EULUMDAT header field; 0 for IES).
    pub tilt_during_measurement_deg: f64,
    /// Light output ratio declared by the file (EULUMDAT LORL), fraction 0..1.
    pub declared_lor: Option<f64>,
    /// Keywords / free header lines kept verbatim (IES keywords, LDT text fields).
    pub keywords: Vec<(String, String)>,
    /// IES edition found on the first line, e.g. `"LM-63-2002"`, `"LM-63-1986"` when the file
    /// has no version line. `None` for EULUMDAT.
    pub ies_version: Option<String>,
    /// Absolute photometry: IES lumens = −1, or EULUMDAT negative lamp count. The table is then
    /// the luminaire's own intensity and there is no lamp flux (no LOR).
    pub absolute_photometry: bool,
    /// Number of lamps (IES field 1; EULUMDAT set 1, sign removed).
    pub lamp_count: Option<u32>,
    /// IES candela multiplier (already applied to the table).
    pub candela_multiplier: Option<f64>,
    /// IES ballast factor, **not** applied to the table (TESTCASES.md T1.2); a scheme applies it
    /// as part of its flux factor f_Φ (STANDARDS.md §2).
    pub ballast_factor: Option<f64>,
    /// IES LM-63-1986/1991/1995 ballast-lamp photometric factor (field "future use" in 2002),
    /// not applied either.
    pub ballast_lamp_factor: Option<f64>,
    /// Every EULUMDAT lamp set as declared; set 1 scales the cd/klm table (see `eulumdat.rs`).
    pub lamp_sets: Vec<LampSet>,
    /// IES tilt table (TILT=INCLUDE or supplied TILT file), and the factor applied, if any.
    pub tilt: Option<TiltTable>,
    /// EULUMDAT downward flux fraction DFF as declared, fraction 0..1.
    pub declared_dff: Option<f64>,
    /// EULUMDAT type indicator Ityp (0..3).
    pub ldt_ityp: Option<u8>,
}

/// One EULUMDAT lamp set (fields 26a–26f).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LampSet {
    /// Number of lamps; negative means absolute photometry.
    pub count: i64,
    pub lamp_type: String,
    /// Total luminous flux of the set, lm.
    pub flux_lm: f64,
    pub colour_temperature: String,
    pub colour_rendering: String,
    /// Wattage including ballast, W.
    pub watts: f64,
}

/// IES tilt table: multiplying factors versus lamp tilt angle (LM-63-2002 §3.6).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TiltTable {
    /// Lamp-to-luminaire geometry code (1, 2 or 3).
    pub geometry: i64,
    /// Tilt angles, degrees, ascending.
    pub angles_deg: Vec<f64>,
    /// Multiplying factors at those angles.
    pub factors: Vec<f64>,
    /// The tilt angle the table was evaluated at and the factor applied to every intensity,
    /// if a tilt angle was given.
    pub applied: Option<(f64, f64)>,
}

impl TiltTable {
    /// Multiplying factor at `angle_deg`, linear between the tabulated angles, clamped at the ends.
    pub fn factor_at(&self, angle_deg: f64) -> f64 {
        let a = &self.angles_deg;
        let f = &self.factors;
        if a.is_empty() {
            return 1.0;
        }
        if angle_deg <= a[0] {
            return f[0];
        }
        if angle_deg >= a[a.len() - 1] {
            return f[a.len() - 1];
        }
        let i = a.partition_point(|&x| x <= angle_deg).clamp(1, a.len() - 1);
        let t = (angle_deg - a[i - 1]) / (a[i] - a[i - 1]);
        f[i - 1] + (f[i] - f[i - 1]) * t
    }
}

/// A luminaire photometry: intensity table plus metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Photometry {
    pub table: IntensityTable,
    pub format: SourceFormat,
    pub symmetry: Symmetry,
    pub meta: Metadata,
}

impl IntensityTable {
    /// Bytes the table holds on the heap: its axes, values and look-up reciprocals (what a
    /// store of parsed files must count, not the size of the source text).
    pub fn heap_bytes(&self) -> usize {
        let floats = self.c.capacity()
            + self.gamma.capacity()
            + self.cd.capacity()
            + self.c_inv_gap.capacity()
            + self.gamma_inv_gap.capacity();
        floats * std::mem::size_of::<f64>()
    }
}

impl Photometry {
    /// Bytes held by this photometry: the struct, its table and its metadata text.
    pub fn heap_bytes(&self) -> usize {
        let m = &self.meta;
        let keywords: usize = m
            .keywords
            .iter()
            .map(|(k, v)| k.capacity() + v.capacity() + std::mem::size_of::<(String, String)>())
            .sum();
        std::mem::size_of::<Self>()
            + self.table.heap_bytes()
            + m.manufacturer.capacity()
            + m.luminaire.capacity()
            + keywords
    }

    /// An analytic photometry (no file): `f(C°, γ°) -> cd` sampled on a 1° × 0.5° grid.
    pub fn analytic(name: &str, f: impl Fn(f64, f64) -> f64) -> Self {
        Self {
            table: IntensityTable::from_fn(1.0, 0.5, f),
            format: SourceFormat::Analytic,
            symmetry: Symmetry::None,
            meta: Metadata {
                luminaire: name.to_string(),
                ..Metadata::default()
            },
        }
    }

    /// I(C, γ) in cd for the luminaire as rated. See [`IntensityTable::intensity`].
    #[inline]
    pub fn intensity(&self, c_deg: f64, gamma_deg: f64) -> f64 {
        self.table.intensity(c_deg, gamma_deg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodes_are_exact_and_seam_is_continuous() {
        let c = vec![0.0, 90.0, 180.0, 270.0];
        let g = vec![0.0, 45.0, 90.0];
        let cd: Vec<f64> = (0..12).map(|i| i as f64 * 10.0).collect();
        let t = IntensityTable::new(c, g, cd).unwrap();
        assert_eq!(t.intensity(90.0, 45.0), 40.0);
        assert_eq!(t.intensity(270.0, 90.0), 110.0);
        // 360 == 0
        assert_eq!(t.intensity(360.0, 45.0), t.intensity(0.0, 45.0));
        assert!((t.intensity(359.999, 0.0) - t.intensity(0.0, 0.0)).abs() < 0.01);
        assert_eq!(t.intensity(0.0, 90.5), 0.0);
    }

    #[test]
    fn gamma_gap_is_linear() {
        let t = IntensityTable::new(vec![0.0], vec![0.0, 130.5, 180.0], vec![100.0, 50.0, 0.0])
            .unwrap();
        assert!((t.intensity(10.0, 155.25) - 25.0).abs() < 1e-12);
    }

    #[test]
    fn bad_tables_are_refused() {
        assert!(IntensityTable::new(vec![0.0, 10.0], vec![0.0], vec![1.0]).is_err());
        assert!(IntensityTable::new(vec![0.0], vec![10.0, 5.0], vec![1.0, 1.0]).is_err());
        assert!(IntensityTable::new(vec![0.0], vec![0.0], vec![f64::NAN]).is_err());
    }
}
