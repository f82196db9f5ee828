//! The r-table model and its look-up.
//!
//! r(β, tan ε) is the reduced luminance coefficient in sr⁻¹ (r = q·cos³ε; tables print r × 10⁴),
//! observation angle α = 1° by convention (STANDARDS.md §1.3, §3.1, §8.1). A table may carry
//! several α planes (a 3-D table r(α, β, tan ε)); the *reference plane* is the one used for the
//! EN 13201 figures (α = 1° when present, else the plane nearest to 1°).
//!
//! Every look-up here is allocation-free and O(log n) in the axis lengths (binary search), so the
//! evaluator can call it per grid point × luminaire × observer.

use crate::axis::Bucket;
use std::sync::Arc;

/// The standard CIE tan ε axis: 0, 0.25 … 2 (step 0.25), 2.5 … 12 (step 0.5) — 29 rows
/// (STANDARDS.md §3.1).
pub const STANDARD_TAN_EPS: [f64; 29] = [
    0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5,
    7.0, 7.5, 8.0, 8.5, 9.0, 9.5, 10.0, 10.5, 11.0, 11.5, 12.0,
];

/// The standard CIE β axis in degrees — 20 columns (STANDARDS.md §3.1).
pub const STANDARD_BETA: [f64; 20] = [
    0.0, 2.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 60.0, 75.0, 90.0, 105.0, 120.0,
    135.0, 150.0, 165.0, 180.0,
];

/// Dry or wet surface condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    Dry,
    Wet,
}

impl Condition {
    /// `"dry"` / `"wet"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Condition::Dry => "dry",
            Condition::Wet => "wet",
        }
    }
}

/// The CIE classification system a table belongs to (STANDARDS.md §8.2): R (EN 13201 dry
/// classes), C (two-class system), N (Scandinavian), W (wet).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClassSystem {
    R,
    C,
    N,
    W,
}

impl ClassSystem {
    /// The letter, `"R"`, `"C"`, `"N"` or `"W"`.
    pub fn as_str(self) -> &'static str {
        match self {
            ClassSystem::R => "R",
            ClassSystem::C => "C",
            ClassSystem::N => "N",
            ClassSystem::W => "W",
        }
    }
}

/// How an r look-up interpolates (STANDARDS.md §3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RInterpolation {
    /// Bilinear in (β, tan ε) — the default (CIE 140:2019 accepts linear interpolation).
    #[default]
    Bilinear,
    /// Three-point Lagrange per axis; at the table edges the three nodes nearest inside the
    /// table are used (STANDARDS.md §3.2, option `interpolation = quadratic` [M]).
    Quadratic,
}

/// What a "not defined" cell means (STANDARDS.md §3.3 [M]). A cell is "not defined" when it and
/// every cell after it in its tan ε row (towards β = 180°) is 0 — the way the CIE tables leave
/// directions that the standard geometry never needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UndefinedCells {
    /// Treat as r = 0 (default).
    #[default]
    Zero,
    /// Use the last defined value of the same tan ε row (towards smaller β).
    ClampToLastDefined,
}

/// Options of [`RTable::r_with`]. The default (bilinear, undefined = 0) is what [`RTable::r`] does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LookupOptions {
    pub interpolation: RInterpolation,
    pub undefined: UndefinedCells,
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
/// strictly ascending inside [0°, 180°]; at least one plane; planes strictly ascending in α
/// (0° ≤ α ≤ 90°), each with `tan_eps.len() × beta.len()` finite, non-negative values in sr⁻¹.
#[derive(Debug, Clone, PartialEq)]
pub struct RTable {
    pub name: String,
    /// Nominal (class) Q0 of the table, sr⁻¹, if known. Scaling to a measured Q0 uses this
    /// (STANDARDS.md §8.1; TESTCASES T2: use the stored nominal, not a recomputed Q0).
    pub q0_nominal: Option<f64>,
    pub condition: Condition,
    /// Classification system; `None` means "from the condition": R when dry, W when wet.
    pub class_system: Option<ClassSystem>,
    /// Where the numbers come from (file, repository, commit).
    pub provenance: String,
    /// α (degrees) of the all-zero Radiance padding planes that the reader dropped.
    pub dropped_padding_alpha: Vec<f64>,
    /// What a reader changed or assumed (dropped planes, rounded axes, …), one sentence each.
    pub notes: Vec<String>,
    tan_eps: Vec<f64>,
    beta: Vec<f64>,
    planes: Vec<AlphaPlane>,
    /// Per plane: the values with "not defined" cells replaced by the row's last defined value.
    clamped: Vec<Vec<f64>>,
    reference: usize,
    /// Bucket indices of the tan ε and β axes for the calculation's look-ups (built once here;
    /// `None` for axes too irregular to bucket).
    axis_index: Option<(Bucket, Bucket)>,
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

/// Largest reduced luminance coefficient accepted, sr⁻¹ (r × 10⁴ = 100 000): 24 times the
/// largest value of the CIE tables delivered (W4, r × 10⁴ = 4 221 at tan ε = 0). With it,
/// photometry ≤ 1e9 cd, flux factor ≤ 100 and mounting heights > 1.5 m, every luminance the
/// calculation can form stays many orders of magnitude below the largest finite f64.
pub const MAX_R_SR: f64 = 10.0;

impl RTable {
    /// Bytes this table holds: the struct, its axes, every plane's values and their clamped
    /// copies, the axes' bucket indices (up to 100 001 entries each, however short the
    /// source text) and its text fields. What a store of parsed tables must count.
    pub fn heap_bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        let planes: usize = self
            .planes
            .iter()
            .map(|p| std::mem::size_of::<AlphaPlane>() + p.r.capacity() * f)
            .sum();
        let clamped: usize = self
            .clamped
            .iter()
            .map(|c| std::mem::size_of::<Vec<f64>>() + c.capacity() * f)
            .sum();
        let notes: usize = self
            .notes
            .iter()
            .map(|n| std::mem::size_of::<String>() + n.capacity())
            .sum();
        let index = self
            .axis_index
            .as_ref()
            .map_or(0, |(t, b)| t.heap_bytes() + b.heap_bytes());
        std::mem::size_of::<Self>()
            + (self.tan_eps.capacity()
                + self.beta.capacity()
                + self.dropped_padding_alpha.capacity())
                * f
            + planes
            + clamped
            + notes
            + index
            + self.name.capacity()
            + self.provenance.capacity()
    }

    /// Build a table. Values are r in sr⁻¹ (not × 10⁴). Planes may come in any α order.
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
        if tan_eps.iter().any(|t| !t.is_finite())
            || tan_eps[0] < 0.0
            || tan_eps.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(RTableError(
                "tan ε values must be finite, ≥ 0 and strictly ascending".into(),
            ));
        }
        if beta.iter().any(|b| !b.is_finite())
            || beta[0] < 0.0
            || beta[beta.len() - 1] > 180.0
            || beta.windows(2).any(|w| w[1] <= w[0])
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
            if !(0.0..=90.0).contains(&p.alpha_deg) {
                return Err(RTableError(format!(
                    "observation angle α = {}° is outside [0°, 90°]",
                    p.alpha_deg
                )));
            }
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
            if let Some(v) = p.r.iter().find(|v| **v > MAX_R_SR) {
                return Err(RTableError(format!(
                    "α = {}° plane has r = {v} sr⁻¹ (r × 10⁴ = {}), above the largest accepted \
                     {MAX_R_SR} sr⁻¹ (r × 10⁴ = 100 000)",
                    p.alpha_deg,
                    v * 1e4
                )));
            }
        }
        planes.sort_by(|a, b| a.alpha_deg.total_cmp(&b.alpha_deg));
        if let Some(w) = planes.windows(2).find(|w| w[0].alpha_deg == w[1].alpha_deg) {
            return Err(RTableError(format!(
                "two planes have the same observation angle α = {}°",
                w[0].alpha_deg
            )));
        }
        // Nearest to the conventional α = 1°; on a tie the smaller α.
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
        let nb = beta.len();
        let clamped = planes.iter().map(|p| clamp_undefined(&p.r, nb)).collect();
        let axis_index = Bucket::new(&tan_eps).zip(Bucket::new(&beta));
        Ok(Self {
            axis_index,
            name: name.into(),
            q0_nominal: None,
            condition: Condition::Dry,
            class_system: None,
            provenance: String::new(),
            dropped_padding_alpha: Vec::new(),
            notes: Vec::new(),
            tan_eps,
            beta,
            planes,
            clamped,
            reference,
        })
    }

    /// A perfectly diffuse surface tabulated on the standard grid: r = q·cos³ε = q / (1 + tan²ε)^{3/2}
    /// (STANDARDS.md §2, definitions below the table). Its Q0 is q by definition, so `q0_nominal = q`.
    pub fn lambertian(q: f64) -> Result<Self, RTableError> {
        if !(q.is_finite() && (0.0..=MAX_R_SR).contains(&q)) {
            return Err(RTableError(format!(
                "Lambertian q must be finite, ≥ 0 and ≤ {MAX_R_SR}, got {q}"
            )));
        }
        let mut r = Vec::with_capacity(STANDARD_TAN_EPS.len() * STANDARD_BETA.len());
        for t in STANDARD_TAN_EPS {
            let v = q / (1.0 + t * t).powf(1.5);
            r.extend(std::iter::repeat_n(v, STANDARD_BETA.len()));
        }
        let mut t = Self::new(
            format!("Lambertian q = {q}"),
            STANDARD_TAN_EPS.to_vec(),
            STANDARD_BETA.to_vec(),
            vec![AlphaPlane { alpha_deg: 1.0, r }],
        )?;
        t.q0_nominal = Some(q);
        t.provenance = "closed form r = q·cos³ε".into();
        Ok(t)
    }

    /// Stack the reference planes of several 2-D tables into one 3-D table, the i-th at
    /// observation angle `parts[i].0` (degrees). All parts must share both axes. Metadata
    /// (Q0, condition, system, provenance) come from the first part.
    pub fn stack(name: impl Into<String>, parts: &[(f64, &RTable)]) -> Result<Self, RTableError> {
        let Some((_, first)) = parts.first() else {
            return Err(RTableError("nothing to stack: no planes given".into()));
        };
        for (alpha, t) in parts {
            if t.tan_eps != first.tan_eps || t.beta != first.beta {
                return Err(RTableError(format!(
                    "the table for α = {alpha}° (`{}`) has other axes than `{}`",
                    t.name, first.name
                )));
            }
        }
        let planes = parts
            .iter()
            .map(|(alpha, t)| AlphaPlane {
                alpha_deg: *alpha,
                r: t.reference_plane().r.clone(),
            })
            .collect();
        let mut out = Self::new(name, first.tan_eps.clone(), first.beta.clone(), planes)?;
        out.q0_nominal = first.q0_nominal;
        out.condition = first.condition;
        out.class_system = first.class_system;
        out.provenance = parts
            .iter()
            .map(|(a, t)| format!("α = {a}°: {}", t.provenance))
            .collect::<Vec<_>>()
            .join("; ");
        Ok(out)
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
    /// Observation angles of the planes, degrees, ascending.
    pub fn alphas(&self) -> impl Iterator<Item = f64> + '_ {
        self.planes.iter().map(|p| p.alpha_deg)
    }
    /// The plane used for EN 13201 figures (α nearest to 1°).
    pub fn reference_plane(&self) -> &AlphaPlane {
        &self.planes[self.reference]
    }
    /// Bucket indices of the (tan ε, β) axes, if they could be built.
    pub(crate) fn axis_index(&self) -> Option<&(Bucket, Bucket)> {
        self.axis_index.as_ref()
    }
    /// Index of [`Self::reference_plane`] in [`Self::planes`].
    pub fn reference_index(&self) -> usize {
        self.reference
    }
    /// Node value of the reference plane, sr⁻¹.
    pub fn node(&self, it: usize, ib: usize) -> f64 {
        self.reference_plane().r[it * self.beta.len() + ib]
    }
    /// Largest tabulated tan ε (12 for the standard tables).
    pub fn tan_max(&self) -> f64 {
        self.tan_eps[self.tan_eps.len() - 1]
    }
    /// True when the axes are the standard 29 × 20 CIE grid (STANDARDS.md §3.1).
    pub fn is_standard_grid(&self) -> bool {
        self.tan_eps == STANDARD_TAN_EPS && self.beta == STANDARD_BETA
    }
    /// The classification system in force: the explicit one, else R when dry and W when wet.
    pub fn system(&self) -> ClassSystem {
        self.class_system.unwrap_or(match self.condition {
            Condition::Dry => ClassSystem::R,
            Condition::Wet => ClassSystem::W,
        })
    }

    /// Multiply every value by `k` (e.g. Q0_actual / Q0_nominal, STANDARDS.md §8.1).
    /// `q0_nominal` is multiplied too, so the result stays self-consistent.
    pub fn scaled(&self, k: f64) -> Self {
        let mut t = self.clone();
        for p in &mut t.planes {
            for v in &mut p.r {
                *v *= k;
            }
        }
        for c in &mut t.clamped {
            for v in c.iter_mut() {
                *v *= k;
            }
        }
        t.q0_nominal = t.q0_nominal.map(|q| q * k);
        t
    }

    /// The table for a measured/declared Q0: r_used = r_table × Q0_actual / Q0_nominal
    /// (STANDARDS.md §8.1 [H]; TESTCASES T2). Every α plane is scaled by the same factor.
    pub fn scaled_to_q0(&self, q0_actual: f64) -> Result<Self, RTableError> {
        let Some(q0n) = self.q0_nominal else {
            return Err(RTableError(format!(
                "table `{}` has no nominal Q0, so it cannot be scaled to Q0 = {q0_actual}",
                self.name
            )));
        };
        if !(q0_actual.is_finite() && q0_actual > 0.0) {
            return Err(RTableError(format!(
                "Q0 must be a positive number (sr⁻¹), got {q0_actual}"
            )));
        }
        if !(q0n.is_finite() && q0n > 0.0) {
            return Err(RTableError(format!(
                "table `{}` has an unusable nominal Q0 = {q0n}",
                self.name
            )));
        }
        let k = q0_actual / q0n;
        let top = self
            .planes
            .iter()
            .flat_map(|p| &p.r)
            .fold(0.0f64, |a, &v| a.max(v));
        let scaled = top * k;
        if scaled.is_nan() || scaled > MAX_R_SR {
            return Err(RTableError(format!(
                "scaling table `{}` from Q0 = {q0n} to Q0 = {q0_actual} (× {k}) gives r = {} sr⁻¹, \
                 above the largest accepted {MAX_R_SR} sr⁻¹",
                self.name,
                top * k
            )));
        }
        let mut t = self.scaled(k);
        t.q0_nominal = Some(q0_actual);
        t.notes.push(format!(
            "scaled × {} from Q0 = {q0n} to Q0 = {q0_actual}",
            q0_actual / q0n
        ));
        Ok(t)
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

    /// r(β, tan ε) in sr⁻¹ on the reference plane with explicit options (STANDARDS.md §3.2, §3.3).
    #[inline]
    pub fn r_with(&self, beta_deg: f64, tan_eps: f64, opts: &LookupOptions) -> f64 {
        self.plane_r(self.reference, beta_deg, tan_eps, opts)
    }

    /// r(β, tan ε) in sr⁻¹ at observation angle α (degrees), bilinear, undefined cells = 0.
    /// See [`Self::r_alpha_with`].
    #[inline]
    pub fn r_alpha(&self, beta_deg: f64, tan_eps: f64, alpha_deg: f64) -> f64 {
        self.r_alpha_with(beta_deg, tan_eps, alpha_deg, &LookupOptions::default())
    }

    /// r at a real observation angle α: linear in α between the two planes that bracket it,
    /// the end plane's value outside them (clamped, never extrapolated — issue 3 §6). On a
    /// table with one plane this is exactly [`Self::r_with`]. Non-finite α → 0.
    #[inline]
    pub fn r_alpha_with(
        &self,
        beta_deg: f64,
        tan_eps: f64,
        alpha_deg: f64,
        opts: &LookupOptions,
    ) -> f64 {
        let n = self.planes.len();
        if n == 1 {
            return self.plane_r(0, beta_deg, tan_eps, opts);
        }
        if !alpha_deg.is_finite() {
            return 0.0;
        }
        if alpha_deg <= self.planes[0].alpha_deg {
            return self.plane_r(0, beta_deg, tan_eps, opts);
        }
        if alpha_deg >= self.planes[n - 1].alpha_deg {
            return self.plane_r(n - 1, beta_deg, tan_eps, opts);
        }
        // planes[k].α ≤ α < planes[k+1].α
        let k = self.planes.partition_point(|p| p.alpha_deg <= alpha_deg) - 1;
        let (a0, a1) = (self.planes[k].alpha_deg, self.planes[k + 1].alpha_deg);
        let v0 = self.plane_r(k, beta_deg, tan_eps, opts);
        if alpha_deg == a0 {
            return v0;
        }
        let v1 = self.plane_r(k + 1, beta_deg, tan_eps, opts);
        let f = (alpha_deg - a0) / (a1 - a0);
        v0 * (1.0 - f) + v1 * f
    }

    #[inline]
    fn plane_r(&self, k: usize, beta_deg: f64, tan_eps: f64, opts: &LookupOptions) -> f64 {
        let values: &[f64] = match opts.undefined {
            UndefinedCells::Zero => &self.planes[k].r,
            UndefinedCells::ClampToLastDefined => &self.clamped[k],
        };
        match opts.interpolation {
            RInterpolation::Bilinear => {
                bilinear(&self.tan_eps, &self.beta, values, beta_deg, tan_eps)
            }
            RInterpolation::Quadratic => {
                quadratic(&self.tan_eps, &self.beta, values, beta_deg, tan_eps)
            }
        }
    }
}

/// Replace, in every tan ε row, the trailing run of 0 cells ("not defined", STANDARDS.md §3.3)
/// by the last non-zero value of the row. A row that is 0 everywhere stays 0.
fn clamp_undefined(r: &[f64], nb: usize) -> Vec<f64> {
    let mut out = r.to_vec();
    for row in out.chunks_mut(nb) {
        if let Some(last) = row.iter().rposition(|&v| v != 0.0) {
            let v = row[last];
            for c in &mut row[last + 1..] {
                *c = v;
            }
        }
    }
    out
}

/// Fold β (degrees, any value) into [0°, 180°] using r(β) = r(−β) = r(360° − β)
/// (STANDARDS.md §1.3, §3.3).
#[inline]
pub fn fold_beta(beta_deg: f64) -> f64 {
    let mut b = beta_deg.abs();
    if b >= 360.0 {
        // fmod is slow; callers mostly pass β already within one turn.
        b %= 360.0;
    }
    if b > 180.0 {
        b = 360.0 - b;
    }
    b
}

/// Interval index `i` (axis[i] ≤ x ≤ axis[i+1]) and the fraction within it, x clamped to the axis.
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
    (i, ((x - a) / (b - a)).clamp(0.0, 1.0))
}

/// Common input handling of both interpolators: `None` when the contribution is 0 (tan ε
/// beyond the table or not a number, STANDARDS.md §3.3), else (β folded and clamped, tan ε clamped).
#[inline]
fn prepare(tan_axis: &[f64], beta_axis: &[f64], beta_deg: f64, tan_eps: f64) -> Option<(f64, f64)> {
    if tan_eps.is_nan()
        || tan_eps < 0.0
        || tan_eps > tan_axis[tan_axis.len() - 1] + 1e-12
        || !beta_deg.is_finite()
    {
        return None;
    }
    let b = fold_beta(beta_deg).clamp(beta_axis[0], beta_axis[beta_axis.len() - 1]);
    Some((b, tan_eps.max(tan_axis[0])))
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
    let Some((b, t)) = prepare(tan_axis, beta_axis, beta_deg, tan_eps) else {
        return 0.0;
    };
    let nb = beta_axis.len();
    let (it, ft) = locate(tan_axis, t);
    let (ib, fb) = locate(beta_axis, b);
    let ib1 = (ib + 1).min(nb - 1);
    let r00 = r[it * nb + ib];
    let r01 = r[it * nb + ib1];
    let r10 = r[(it + 1) * nb + ib];
    let r11 = r[(it + 1) * nb + ib1];
    // Weighted form: exact at both ends of a cell (f = 0 and f = 1), so nodes come back bit for bit.
    let a = r00 * (1.0 - fb) + r01 * fb;
    let c = r10 * (1.0 - fb) + r11 * fb;
    a * (1.0 - ft) + c * ft
}

/// The bilinear look-up of [`bilinear`] as weights: the four (cell index into a tan-ε-major
/// plane, weight) pairs whose weighted sum is r(β, tan ε), `None` where r is 0 (beyond the
/// table). r is linear in the table's values; the r-table fit (`crate::fit`) builds its design
/// matrix from these.
pub fn bilinear_weights(
    tan_axis: &[f64],
    beta_axis: &[f64],
    beta_deg: f64,
    tan_eps: f64,
) -> Option<[(usize, f64); 4]> {
    let (b, t) = prepare(tan_axis, beta_axis, beta_deg, tan_eps)?;
    let nb = beta_axis.len();
    let (it, ft) = locate(tan_axis, t);
    let (ib, fb) = locate(beta_axis, b);
    let ib1 = (ib + 1).min(nb - 1);
    Some([
        (it * nb + ib, (1.0 - fb) * (1.0 - ft)),
        (it * nb + ib1, fb * (1.0 - ft)),
        ((it + 1) * nb + ib, (1.0 - fb) * ft),
        ((it + 1) * nb + ib1, fb * ft),
    ])
}

/// Three-point Lagrange weights on `axis` around x: the three consecutive nodes centred on the
/// node nearest to x, shifted inwards at the ends (STANDARDS.md §3.2). Returns (first index,
/// weights, node count); axes with fewer than 3 nodes fall back to linear / constant.
/// At a node the weights are exactly (…, 1, …) so node values come back bit for bit.
#[inline]
fn lagrange3(axis: &[f64], x: f64) -> (usize, [f64; 3], usize) {
    let n = axis.len();
    match n {
        1 => (0, [1.0, 0.0, 0.0], 1),
        2 => {
            let (_, f) = locate(axis, x);
            (0, [1.0 - f, f, 0.0], 2)
        }
        _ => {
            let (i, f) = locate(axis, x);
            let nearest = if f < 0.5 { i } else { i + 1 };
            let i0 = nearest.saturating_sub(1).min(n - 3);
            let (x0, x1, x2) = (axis[i0], axis[i0 + 1], axis[i0 + 2]);
            let x = x.clamp(axis[0], axis[n - 1]);
            let w0 = (x - x1) * (x - x2) / ((x0 - x1) * (x0 - x2));
            let w1 = (x - x0) * (x - x2) / ((x1 - x0) * (x1 - x2));
            let w2 = (x - x0) * (x - x1) / ((x2 - x0) * (x2 - x1));
            (i0, [w0, w1, w2], 3)
        }
    }
}

/// Quadratic (three-point Lagrange per axis) look-up on one plane. The parabola may dip below 0
/// next to "not defined" cells; r is a non-negative quantity, so the result is floored at 0.
#[inline]
pub(crate) fn quadratic(
    tan_axis: &[f64],
    beta_axis: &[f64],
    r: &[f64],
    beta_deg: f64,
    tan_eps: f64,
) -> f64 {
    let Some((b, t)) = prepare(tan_axis, beta_axis, beta_deg, tan_eps) else {
        return 0.0;
    };
    let nb = beta_axis.len();
    let (it0, wt, kt) = lagrange3(tan_axis, t);
    let (ib0, wb, kb) = lagrange3(beta_axis, b);
    let mut sum = 0.0;
    for (a, &w_t) in wt.iter().enumerate().take(kt) {
        if w_t == 0.0 {
            continue;
        }
        let row = &r[(it0 + a) * nb..(it0 + a + 1) * nb];
        let mut s = 0.0;
        for (c, &w_b) in wb.iter().enumerate().take(kb) {
            if w_b != 0.0 {
                s += w_b * row[ib0 + c];
            }
        }
        sum += w_t * s;
    }
    sum.max(0.0)
}

/// A road surface as the evaluator sees it.
#[derive(Debug, Clone, PartialEq)]
pub enum Surface {
    /// A tabulated surface (already scaled to the Q0 in use).
    Table(Arc<RTable>),
    /// A perfectly diffuse surface with luminance coefficient `q` (sr⁻¹): r = q·cos³ε
    /// (STANDARDS.md §2, TESTCASES A3). A 20 % grey road has q = 0.2/π.
    Lambertian { q: f64 },
}

impl Surface {
    /// A built-in CIE table by name (see [`crate::surface::builtin`]).
    pub fn builtin(name: &str) -> Option<Self> {
        crate::surface::builtin(name).map(Surface::Table)
    }

    /// A Lambertian road of reflectance ρ (0…1): q = ρ/π (Lambert's law, L = ρE/π).
    pub fn lambertian_reflectance(rho: f64) -> Self {
        Surface::Lambertian {
            q: rho / std::f64::consts::PI,
        }
    }

    /// r(β, tan ε), sr⁻¹, at the reference observation angle (α = 1°).
    #[inline]
    pub fn r(&self, beta_deg: f64, tan_eps: f64) -> f64 {
        match self {
            Surface::Table(t) => t.r(beta_deg, tan_eps),
            Surface::Lambertian { q } => lambert_r(*q, tan_eps),
        }
    }

    /// r(β, tan ε), sr⁻¹, with look-up options (a Lambertian surface has nothing to interpolate).
    #[inline]
    pub fn r_with(&self, beta_deg: f64, tan_eps: f64, opts: &LookupOptions) -> f64 {
        match self {
            Surface::Table(t) => t.r_with(beta_deg, tan_eps, opts),
            Surface::Lambertian { q } => lambert_r(*q, tan_eps),
        }
    }

    /// r(β, tan ε) at observation angle α (degrees); see [`RTable::r_alpha_with`]. A Lambertian
    /// surface does not depend on α.
    #[inline]
    pub fn r_alpha(&self, beta_deg: f64, tan_eps: f64, alpha_deg: f64) -> f64 {
        match self {
            Surface::Table(t) => t.r_alpha(beta_deg, tan_eps, alpha_deg),
            Surface::Lambertian { q } => lambert_r(*q, tan_eps),
        }
    }

    /// [`Self::r_alpha`] with look-up options.
    #[inline]
    pub fn r_alpha_with(
        &self,
        beta_deg: f64,
        tan_eps: f64,
        alpha_deg: f64,
        opts: &LookupOptions,
    ) -> f64 {
        match self {
            Surface::Table(t) => t.r_alpha_with(beta_deg, tan_eps, alpha_deg, opts),
            Surface::Lambertian { q } => lambert_r(*q, tan_eps),
        }
    }
}

/// r = q·cos³ε = q / (1 + tan²ε)^{3/2} (STANDARDS.md §2).
#[inline]
fn lambert_r(q: f64, tan_eps: f64) -> f64 {
    if !tan_eps.is_finite() || tan_eps < 0.0 {
        return 0.0;
    }
    q / (1.0 + tan_eps * tan_eps).powf(1.5)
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
    fn clamp_fills_only_the_trailing_zero_run() {
        let t = tiny();
        let c = LookupOptions {
            undefined: UndefinedCells::ClampToLastDefined,
            ..Default::default()
        };
        // (tan 2, β 180) is "not defined": 0 by default, the row's last defined 0.01 when clamped.
        assert_eq!(t.r(180.0, 2.0), 0.0);
        assert_eq!(t.r_with(180.0, 2.0, &c), 0.01);
        assert_eq!(t.r_with(90.0, 2.0, &c), 0.01);
        // halfway between the (1, 180) node 0.01 and the clamped (2, 180) 0.01
        assert!((t.r_with(180.0, 1.5, &c) - 0.01).abs() < 1e-15);
    }

    #[test]
    fn quadratic_reproduces_a_parabola() {
        // r = a + b·t² along tan ε (constant in β): a 3-point Lagrange rule is exact for it.
        let tan = vec![0.0, 1.0, 2.0, 3.0];
        let beta = vec![0.0, 180.0];
        let f = |t: f64| 0.01 + 0.002 * t * t;
        let r = tan.iter().flat_map(|&t| [f(t), f(t)]).collect();
        let t = RTable::new("p", tan, beta, vec![AlphaPlane { alpha_deg: 1.0, r }]).unwrap();
        let q = LookupOptions {
            interpolation: RInterpolation::Quadratic,
            ..Default::default()
        };
        for x in [0.1, 0.5, 1.3, 2.49, 2.51, 2.9] {
            assert!((t.r_with(77.0, x, &q) - f(x)).abs() < 1e-15, "tan {x}");
        }
    }

    #[test]
    fn lambertian_is_q_cos3() {
        let s = Surface::Lambertian { q: 0.07 };
        assert!((s.r(33.0, 1.0) - 0.07 / 2f64.powf(1.5)).abs() < 1e-15);
        let g = Surface::lambertian_reflectance(0.2);
        assert!((g.r(0.0, 0.0) - 0.2 / std::f64::consts::PI).abs() < 1e-15);
    }

    #[test]
    fn alpha_is_linear_between_planes_and_clamped_outside() {
        let tan = vec![0.0, 1.0];
        let beta = vec![0.0];
        let t = RTable::new(
            "a",
            tan,
            beta,
            vec![
                AlphaPlane {
                    alpha_deg: 3.0,
                    r: vec![0.03, 0.03],
                },
                AlphaPlane {
                    alpha_deg: 1.0,
                    r: vec![0.01, 0.01],
                },
            ],
        )
        .unwrap();
        assert_eq!(t.reference_plane().alpha_deg, 1.0);
        assert_eq!(t.r_alpha(0.0, 0.0, 0.5), 0.01);
        assert_eq!(t.r_alpha(0.0, 0.0, 1.0), 0.01);
        assert!((t.r_alpha(0.0, 0.0, 2.0) - 0.02).abs() < 1e-15);
        assert_eq!(t.r_alpha(0.0, 0.0, 3.0), 0.03);
        assert_eq!(t.r_alpha(0.0, 0.0, 10.0), 0.03);
    }

    #[test]
    fn new_rejects_bad_axes_and_duplicate_planes() {
        let p = |a| AlphaPlane {
            alpha_deg: a,
            r: vec![0.0; 2],
        };
        assert!(RTable::new("x", vec![0.0, 0.0], vec![0.0], vec![p(1.0)]).is_err());
        assert!(RTable::new("x", vec![0.0, 1.0], vec![181.0], vec![p(1.0)]).is_err());
        assert!(RTable::new("x", vec![0.0, 1.0], vec![0.0], vec![p(1.0), p(1.0)]).is_err());
        assert!(RTable::new("x", vec![0.0, 1.0], vec![0.0], vec![p(91.0)]).is_err());
    }
}
