//! Road-surface (r-table) summaries and tables.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::surface::{self, RTable};

/// Descriptors of an r-table.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"name": "R3", "id": null, "source": "builtin", "class": "R3", "q0": 0.07, "q0_nominal": 0.07,
    "s1": 1.11, "s2": 1.73, "condition": "dry", "alpha_planes": [1.0]}))]
pub struct SurfaceSummary {
    /// Table name (built-ins: R1–R4, C1, C2, W3, W4; uploads: the name in the file).
    pub name: String,
    /// Content-derived id of an uploaded table (SHA-256 of the bytes); null for built-ins.
    pub id: Option<String>,
    /// `builtin` or `upload`.
    pub source: String,
    /// Class by S1 (R1–R4, C1–C2, N1–N4, W1–W4), when S1 falls in one.
    pub class: Option<String>,
    /// Average luminance coefficient Q0, sr⁻¹ (CIE weighting).
    pub q0: f64,
    /// Nominal Q0 the table is scaled from, sr⁻¹.
    pub q0_nominal: Option<f64>,
    /// Specular factors S1 = r(0, 2)/r(0, 0) and S2 = Q0/r(0, 0) (absent when r(0, 0) = 0).
    pub s1: Option<f64>,
    pub s2: Option<f64>,
    /// `dry` or `wet`.
    pub condition: String,
    /// Observation angles α of the table's planes, degrees.
    pub alpha_planes: Vec<f64>,
    /// What the reader changed or assumed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

/// An r-table with its values.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SurfaceTable {
    #[serde(flatten)]
    pub summary: SurfaceSummary,
    /// tan ε axis (rows).
    pub tan_eps: Vec<f64>,
    /// β axis (columns), degrees.
    pub beta: Vec<f64>,
    /// Reduced luminance coefficients r × 10⁴ (sr⁻¹ × 10⁴) of the reference plane (α ≈ 1°),
    /// `r[i][j]` at (tan_eps[i], beta[j]); 0 = not defined.
    pub r_x1e4: Vec<Vec<f64>>,
}

pub fn summary(t: &RTable, id: Option<String>) -> SurfaceSummary {
    let d = surface::descriptors(t);
    let opt = |v: f64| v.is_finite().then_some(v);
    SurfaceSummary {
        name: t.name.clone(),
        source: if id.is_some() { "upload" } else { "builtin" }.into(),
        id,
        class: d.class.map(str::to_string),
        q0: d.q0,
        q0_nominal: t.q0_nominal,
        s1: opt(d.s1),
        s2: opt(d.s2),
        condition: t.condition.as_str().into(),
        alpha_planes: t.alphas().collect(),
        notes: t.notes.clone(),
    }
}

pub fn table(t: &RTable, id: Option<String>) -> SurfaceTable {
    let nb = t.beta().len();
    let r = t
        .tan_eps()
        .iter()
        .enumerate()
        .map(|(i, _)| (0..nb).map(|j| round4(t.node(i, j) * 1e4)).collect())
        .collect();
    SurfaceTable {
        summary: summary(t, id),
        tan_eps: t.tan_eps().to_vec(),
        beta: t.beta().to_vec(),
        r_x1e4: r,
    }
}

// The tables are stored as r; ×10⁴ brings back the published integers up to float noise.
fn round4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}
