//! The validation report every parse returns, and the shared option / result types of the readers.
//!
//! Errors make a file unusable (no model is returned); warnings flag files that are legal but
//! suspicious (issue 2, "Validation report"). Messages are written for lighting designers: they
//! name the line, the field and what was expected.

use super::model::Photometry;

/// One finding about an input file.
#[derive(Debug, Clone, PartialEq)]
pub struct Issue {
    /// 1-based line number in the uploaded file (or in the TILT data for TILT fields), if known.
    pub line: Option<usize>,
    /// The field concerned, e.g. `"candela multiplier"`, `"Isym"`, `"TILT"`.
    pub field: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl Issue {
    pub(crate) fn new(line: Option<usize>, field: &str, message: impl Into<String>) -> Self {
        Self {
            line,
            field: field.to_string(),
            message: message.into(),
        }
    }
}

impl std::fmt::Display for Issue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(l) => write!(f, "line {l}: {}: {}", self.field, self.message),
            None => write!(f, "{}: {}", self.field, self.message),
        }
    }
}

/// Errors and warnings found while reading a photometry file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ValidationReport {
    pub errors: Vec<Issue>,
    pub warnings: Vec<Issue>,
}

impl ValidationReport {
    pub(crate) fn warn(&mut self, line: Option<usize>, field: &str, message: impl Into<String>) {
        self.warnings.push(Issue::new(line, field, message));
    }
    /// True when the file has no errors.
    pub fn is_ok(&self) -> bool {
        self.errors.is_empty()
    }
}

/// Options for the readers.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParseOptions {
    /// Contents of a separately uploaded tilt file, for IES files that say `TILT=<filename>`.
    /// The reader never opens a file named inside an upload.
    pub tilt_data: Option<String>,
    /// Lamp tilt angle in application, degrees, at which the IES TILT multiplying factor is
    /// looked up (linear interpolation in the tilt table). `None`: no tilt factor is applied.
    pub tilt_angle_deg: Option<f64>,
}

/// A successfully read file: the model plus the warnings found.
#[derive(Debug, Clone, PartialEq)]
pub struct Parsed {
    pub photometry: Photometry,
    /// `errors` is always empty here.
    pub report: ValidationReport,
}

/// A rejected file: `report.errors` is non-empty; no model is built.
#[derive(Debug, Clone, PartialEq)]
pub struct ParseFailure {
    pub report: ValidationReport,
}

impl std::fmt::Display for ParseFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "photometry file rejected ({} error{})",
            self.report.errors.len(),
            if self.report.errors.len() == 1 {
                ""
            } else {
                "s"
            }
        )?;
        for e in &self.report.errors {
            write!(f, "; {e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ParseFailure {}
