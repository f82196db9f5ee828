//! The r-table model and its look-up.
//!
//! r(β, tan ε) is the reduced luminance coefficient in sr⁻¹ (r = q·cos³ε; tables print r × 10⁴),
//! observation angle α = 1° by convention (STANDARDS.md §1.3, §3.1, §8.1). A table may carry
//! several α planes (a 3-D table r(α, β, tan ε)); the *reference plane* is the one used for the
//! EN 13201 figures (α = 1° when present, else the only/nearest plane).

/// Dry or wet surface condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    Dry,
    Wet,
}

/// How an r look-up interpolates (STANDARDS.md §3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RInterpolation {
    /// Bilinear in (β, tan ε) — the default (CIE 140:2019 accepts linear interpolation).
    #[default]
    Bilinear,
    /// Three-point Lagrange per axis.
    Quadratic,
}

/// What a "not defined" cell (stored as 0) means (STANDARDS.md §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UndefinedCells {
    /// Treat as r = 0 (default).
    #[default]
    Zero,
    /// Use the last defined value of the same tan ε row (towards smaller β).
    ClampToLastDefined,
}

/// One α plane: r in sr⁻¹, tan-ε-major (`r[it * n_beta + ib]`).
#[derive(Debug, Clone, PartialEq)]
pub struct AlphaPlane {
    /// Observation angle α, degrees.
    pub alpha_deg: f64,
    pub r: Vec<f64>,
}

/// An r-table, possibly with several α planes.
///
/// Invariants (enforced by [`RTable::new`]): `tan_eps` strictly ascending from ≥ 0; `beta`
/// strictly ascending inside [0°, 180°]; at least one plane; planes sorted by α, each with
/// `tan_eps.len() × beta.len()` finite, non-negative values in sr⁻¹.
#[derive(Debug, Clone, PartialEq)]
pub struct RTable {
    pub name: String,
    /// Nominal (class) Q0 of the table, sr⁻¹, if known. Scaling to a measured Q0 uses this.
    pub q0_nominal: Option<f64>,
    pub condition: Condition,
    /// Where the numbers come from (file, repository, commit).
    pub provenance: String,
    tan_eps: Vec<f64>,
    beta: Vec<f64>,
    planes: Vec<AlphaPlane>,
    reference: usize,
}

/// Why a table could not be built.
#[derive(Debug, Clone, PartialEq)]
pub struct RTableError(pub String);

impl std::fmt::Display for RTableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for RTableError {}

impl RTable {
    /// Build a table. Values are r in sr⁻¹ (not × 10⁴).
    pub fn new(
        name: impl Into<String>,
        tan_eps: Vec<f64>,
        beta: Vec<f64>,
        mut planes: Vec<AlphaPlane>,
    ) -> Result<Self, RTableError> {
        if tan_eps.len() < 2 || beta.is_empty() {
            return Err(RTableError(
                "an r-table needs at least 2 tan ε rows and 1 β column".into(),
            ));
        }
        if tan_eps[0] < 0.0 || tan_eps.windows(2).any(|w| !(w[1] > w[0])) {
            return Err(RTableError(
                "tan ε values must be ≥ 0 and strictly ascending".into(),
            ));
        }
        if beta[0] < 0.0 || *beta.last().unwrap() > 180.0 || beta.windows(2).any(|w| !(w[1] > w[0]))
        {
            return Err(RTableError(
                "β values must be strictly ascending within [0°, 180°]".into(),
            ));
        }
        if planes.is_empty() {
            return Err(RTableError("an r-table needs at least one α plane".into()));
        }
        let n = tan_eps.len() * beta.len();
        for p in &planes {
            if p.r.len() != n {
                return Err(RTableError(format!(
                    "α = {}° plane has {} values, expected {} × {} = {}",
                    p.alpha_deg,
                    p.r.len(),
                    tan_eps.len(),
                    beta.len(),
                    n
                )));
            }
            if p.r.iter().any(|v| !v.is_finite() || *v < 0.0) {
                return Err(RTableError(format!(
                    "α = {}° plane has a negative or non-finite value",
                    p.alpha_deg
                )));
            }
        }
        planes.sort_by(|a, b| a.alpha_deg.total_cmp(&b.alpha_deg));
        let reference = planes
            .iter()
            .enumerate()
            .min_by(|a, b| {
                (a.1.alpha_deg - 1.0)
                    .abs()
                    .total_cmp(&(b.1.alpha_deg - 1.0).abs())
            })
            .map(|(i, _)| i)
            .unwrap_or(0);
        Ok(Self {
            name: name.into(),
            q0_nominal: None,
            condition: Condition::Dry,
            provenance: String::new(),
            tan_eps,
            beta,
            planes,
            reference,
        })
    }

    /// tan ε axis.
    pub fn tan_eps(&self) -> &[f64] {
        &self.tan_eps
    }
    /// β axis, degrees.
    pub fn beta(&self) -> &[f64] {
        &self.beta
    }
    /// α planes, ascending α.
    pub fn planes(&self) -> &[AlphaPlane] {
        &self.planes
    }
    /// The plane used for EN 13201 figures (α nearest to 1°).
    pub fn reference_plane(&self) -> &AlphaPlane {
        &self.planes[self.reference]
    }
    /// Node value of the reference plane, sr⁻¹.
    pub fn node(&self, it: usize, ib: usize) -> f64 {
        self.reference_plane().r[it * self.beta.len() + ib]
    }
    /// Largest tabulated tan ε (12 for the standard tables).
    pub fn tan_max(&self) -> f64 {
        *self.tan_eps.last().unwrap()
    }

    /// Multiply every value by `k` (e.g. Q0_actual / Q0_nominal, STANDARDS.md §8.1).
    pub fn scaled(&self, k: f64) -> Self {
        let mut t = self.clone();
        for p in &mut t.planes {
            for v in &mut p.r {
                *v *= k;
            }
        }
        t
    }

    /// r(β, tan ε) in sr⁻¹ on the reference plane, bilinear (STANDARDS.md §3.2–§3.3):
    /// β folded into [0°, 180°] (r(β) = r(360° − β)); tan ε beyond the table → 0; "not
    /// defined" cells are 0. No allocation; O(log n).
    #[inline]
    pub fn r(&self, beta_deg: f64, tan_eps: f64) -> f64 {
        bilinear(
            &self.tan_eps,
            &self.beta,
            &self.reference_plane().r,
            beta_deg,
            tan_eps,
        )
    }
}

/// Fold β (degrees, any value) into [0°, 180°].
#[inline]
pub fn fold_beta(beta_deg: f64) -> f64 {
    let mut b = beta_deg.abs() % 360.0;
    if b > 180.0 {
        b = 360.0 - b;
    }
    b
}

#[inline]
pub(crate) fn locate(axis: &[f64], x: f64) -> (usize, f64) {
    let n = axis.len();
    if n == 1 {
        return (0, 0.0);
    }
    let i = axis
        .partition_point(|&a| a <= x)
        .saturating_sub(1)
        .min(n - 2);
    let (a, b) = (axis[i], axis[i + 1]);
    ((i), ((x - a) / (b - a)).clamp(0.0, 1.0))
}

/// Bilinear look-up on one plane (`r` tan-ε-major).
#[inline]
pub(crate) fn bilinear(
    tan_axis: &[f64],
    beta_axis: &[f64],
    r: &[f64],
    beta_deg: f64,
    tan_eps: f64,
) -> f64 {
    if !(tan_eps >= 0.0) || tan_eps > tan_axis[tan_axis.len() - 1] + 1e-12 || !beta_deg.is_finite()
    {
        return 0.0;
    }
    let b = fold_beta(beta_deg).clamp(beta_axis[0], beta_axis[beta_axis.len() - 1]);
    let t = tan_eps.max(tan_axis[0]);
    let nb = beta_axis.len();
    let (it, ft) = locate(tan_axis, t);
    let (ib, fb) = locate(beta_axis, b);
    let ib1 = (ib + 1).min(nb - 1);
    let r00 = r[it * nb + ib];
    let r01 = r[it * nb + ib1];
    let r10 = r[(it + 1) * nb + ib];
    let r11 = r[(it + 1) * nb + ib1];
    let a = r00 + (r01 - r00) * fb;
    let c = r10 + (r11 - r10) * fb;
    a + (c - a) * ft
}

/// A road surface as the evaluator sees it.
#[derive(Debug, Clone, PartialEq)]
pub enum Surface {
    /// A tabulated surface (already scaled to the Q0 in use).
    Table(std::sync::Arc<RTable>),
    /// A perfectly diffuse surface with luminance coefficient `q` (sr⁻¹): r = q·cos³ε
    /// (STANDARDS.md §2, TESTCASES A3). A 20 % grey road has q = 0.2/π.
    Lambertian { q: f64 },
}

impl Surface {
    /// r(β, tan ε), sr⁻¹, at the reference observation angle (α = 1°).
    #[inline]
    pub fn r(&self, beta_deg: f64, tan_eps: f64) -> f64 {
        match self {
            Surface::Table(t) => t.r(beta_deg, tan_eps),
            Surface::Lambertian { q } => {
                if !(tan_eps >= 0.0) || !tan_eps.is_finite() {
                    return 0.0;
                }
                q / (1.0 + tan_eps * tan_eps).powf(1.5)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> RTable {
        RTable::new(
            "tiny",
            vec![0.0, 1.0, 2.0],
            vec![0.0, 90.0, 180.0],
            vec![AlphaPlane {
                alpha_deg: 1.0,
                r: vec![0.03, 0.03, 0.03, 0.04, 0.02, 0.01, 0.03, 0.01, 0.0],
            }],
        )
        .unwrap()
    }

    #[test]
    fn lookup_nodes_fold_and_cutoff() {
        let t = tiny();
        assert_eq!(t.r(90.0, 1.0), 0.02);
        assert_eq!(t.r(270.0, 1.0), 0.02);
        assert_eq!(t.r(-90.0, 1.0), 0.02);
        assert_eq!(t.r(0.0, 2.5), 0.0);
        // row 0 at β 45: 0.03; row 1 at β 45: (0.04 + 0.02)/2 = 0.03
        assert!((t.r(45.0, 0.5) - 0.03).abs() < 1e-15);
        assert!((t.r(135.0, 1.5) - (0.015 + 0.005) / 2.0).abs() < 1e-15);
    }

    #[test]
    fn lambertian_is_q_cos3() {
        let s = Surface::Lambertian { q: 0.07 };
        assert!((s.r(33.0, 1.0) - 0.07 / 2f64.powf(1.5)).abs() < 1e-15);
    }
}
