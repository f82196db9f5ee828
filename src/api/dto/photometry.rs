//! Photometry upload summary and validation report.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::error::FieldError;
use crate::photometry::{Issue, Photometry, SourceFormat, Symmetry, ValidationReport};

/// One finding of the validation report.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"line": 11, "field": "lamp flux", "message": "lamp flux is 0 lm with relative photometry"}))]
pub struct IssueDto {
    /// 1-based line in the file, when known.
    pub line: Option<usize>,
    /// Field or keyword concerned.
    pub field: String,
    pub message: String,
}

impl From<&Issue> for IssueDto {
    fn from(i: &Issue) -> Self {
        IssueDto {
            line: i.line,
            field: i.field.clone(),
            message: i.message.clone(),
        }
    }
}

/// Summary of a stored photometry file.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "id": "9f2c6b0c1c8d4f7e0a3b5d6e7f8091a2b3c4d5e6f708192a3b4c5d6e7f809112",
    "format": "eulumdat", "luminaire": "Street lantern 40 W", "manufacturer": "ACME",
    "flux_lm": 4420.5, "lamp_flux_lm": 5000.0, "max_intensity_cd": 1532.0,
    "max_intensity_at": {"c": 75.0, "gamma": 65.0}, "symmetry": "c0_c180",
    "c_planes": [0.0, 15.0, 30.0], "gamma_angles": [0.0, 5.0, 10.0], "input_watts": 40.0,
    "warnings": []
}))]
pub struct PhotometrySummary {
    /// Content-derived id (SHA-256 of the uploaded bytes, lower-case hex).
    pub id: String,
    /// `ies` or `eulumdat`.
    pub format: String,
    pub luminaire: String,
    pub manufacturer: String,
    /// Luminous flux of the luminaire integrated from the intensity table, lm.
    pub flux_lm: f64,
    /// Rated lamp flux from the file, lm (absent for absolute photometry).
    pub lamp_flux_lm: Option<f64>,
    /// Largest intensity, cd, and where it occurs (C, γ in degrees).
    pub max_intensity_cd: f64,
    pub max_intensity_at: CGamma,
    /// Light output ratio (flux / lamp flux), when the lamp flux is known.
    pub lor: Option<f64>,
    /// Symmetry of the data: `none`, `rotational`, `c0_c180`, `c90_c270`, `quadrant`.
    pub symmetry: String,
    /// C-plane angles of the full (symmetry-expanded) table, degrees.
    pub c_planes: Vec<f64>,
    /// γ angles of the table, degrees from nadir.
    pub gamma_angles: Vec<f64>,
    /// Input power from the file, W.
    pub input_watts: Option<f64>,
    /// Throw direction (C angle of the main beam, degrees), when clear.
    pub throw_c: Option<f64>,
    /// Non-fatal findings of the validation report.
    pub warnings: Vec<IssueDto>,
}

/// A direction of the photometric frame, degrees.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
pub struct CGamma {
    pub c: f64,
    pub gamma: f64,
}

pub fn format_key(f: SourceFormat) -> &'static str {
    match f {
        SourceFormat::Ies => "ies",
        SourceFormat::Eulumdat => "eulumdat",
        _ => "analytic",
    }
}

pub fn symmetry_key(s: Symmetry) -> &'static str {
    match s {
        Symmetry::None => "none",
        Symmetry::Rotational => "rotational",
        Symmetry::C0C180 => "c0_c180",
        Symmetry::C90C270 => "c90_c270",
        Symmetry::Quadrant => "quadrant",
    }
}

pub fn summary(id: String, p: &Photometry, report: &ValidationReport) -> PhotometrySummary {
    let d = p.derived();
    PhotometrySummary {
        id,
        format: format_key(p.format).into(),
        luminaire: p.meta.luminaire.clone(),
        manufacturer: p.meta.manufacturer.clone(),
        flux_lm: d.flux_lm,
        lamp_flux_lm: p.meta.lamp_flux_lm,
        max_intensity_cd: d.imax_cd,
        max_intensity_at: CGamma {
            c: d.imax_c_deg,
            gamma: d.imax_gamma_deg,
        },
        lor: d.lor,
        symmetry: symmetry_key(p.symmetry).into(),
        c_planes: p.table.c_angles().to_vec(),
        gamma_angles: p.table.gamma_angles().to_vec(),
        input_watts: p.meta.input_watts,
        throw_c: d.throw_c_deg,
        warnings: report.warnings.iter().map(IssueDto::from).collect(),
    }
}

/// Report of a rejected file as problem field errors (path = the file field, with the line).
pub fn report_errors(report: &ValidationReport, prefix: &str) -> Vec<FieldError> {
    report
        .errors
        .iter()
        .map(|i| FieldError {
            path: if prefix.is_empty() {
                i.field.clone()
            } else {
                format!("{prefix}.{}", i.field)
            },
            line: i.line,
            message: i.message.clone(),
        })
        .collect()
}

/// `roadlux photometry FILE` output: summary plus the whole report.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct PhotometryReport {
    pub ok: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub summary: Option<PhotometrySummary>,
    pub errors: Vec<IssueDto>,
    pub warnings: Vec<IssueDto>,
}
