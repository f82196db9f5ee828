//! Road surfaces: CIE r-tables (2-D and with α planes), readers/writers, descriptors, built-ins.
//! Engine module: no HTTP, no JSON.
//!
//! * model and look-up: [`RTable`], [`Surface`] (`rtable.rs`, STANDARDS.md §1.3, §3, §8)
//! * readers: [`parse`] (detects the format), [`read_csv`], [`read_radiance`], [`read_rtb`];
//!   writers: [`write_csv`], [`write_radiance`]
//! * descriptors and classes: [`descriptors`] (Q0, S1, S2, class — §8.1, §8.2)
//! * built-in CIE tables: [`builtin`], [`builtin_names`]
pub mod builtin;
pub mod csv;
pub mod descriptors;
pub mod radiance;
pub mod rtable;
pub mod rtb;
mod text;

pub use builtin::{builtin, builtin_names};
pub use csv::{read_csv, write_csv};
pub use descriptors::{Descriptors, classify, descriptors, descriptors_at_alpha, standard_q0};
pub use radiance::{EpsAxis, RadianceOptions, read_radiance, read_radiance_with, write_radiance};
pub use rtable::{
    AlphaPlane, ClassSystem, Condition, LookupOptions, MAX_R_SR, RInterpolation, RTable,
    RTableError, STANDARD_BETA, STANDARD_TAN_EPS, Surface, UndefinedCells, fold_beta,
};
pub use rtb::read_rtb;

/// A file could not be read as an r-table: where (1-based line) and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SurfaceParseError {
    pub line: usize,
    pub message: String,
}

impl SurfaceParseError {
    pub(crate) fn new(line: usize, message: impl Into<String>) -> Self {
        Self {
            line,
            message: message.into(),
        }
    }
}

impl std::fmt::Display for SurfaceParseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}
impl std::error::Error for SurfaceParseError {}

/// The r-table file formats [`parse`] understands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceFormat {
    /// Our CSV (`tables/*.csv`).
    Csv,
    /// Radiance data file (`plasdata`, RoadRad `*-table.dat`).
    Radiance,
    /// DIALux `RTable.v2` (`.rtb`).
    Rtb,
}

/// Options of [`parse_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ParseOptions {
    /// Radiance files: keep the all-zero α padding planes (see [`RadianceOptions`]).
    pub keep_padding_planes: bool,
}

/// Which format the text is in, from its content: `RTable.v2` on the first non-blank line → .rtb;
/// a first non-blank, non-`#` line with a comma → CSV; a first token that is a whole number →
/// Radiance data file. `None` when none fits.
pub fn detect_format(text: &str) -> Option<SurfaceFormat> {
    let lines = text::lines(text);
    let mut content = lines.iter().map(|l| l.1.trim()).filter(|l| !l.is_empty());
    let first = content.clone().next()?;
    if first == rtb::RTB_MAGIC {
        return Some(SurfaceFormat::Rtb);
    }
    let first_data = content.find(|l| !l.starts_with('#'))?;
    if first_data.contains(',') {
        return Some(SurfaceFormat::Csv);
    }
    let tok = first_data.split(['#', ' ', '\t']).next().unwrap_or("");
    if tok.parse::<u32>().is_ok() {
        return Some(SurfaceFormat::Radiance);
    }
    None
}

/// Read an r-table in any supported format, detected from the content ([`detect_format`]).
/// Radiance padding planes are dropped (see [`parse_with`]).
pub fn parse(text: &str) -> Result<RTable, SurfaceParseError> {
    parse_with(text, &ParseOptions::default())
}

/// [`parse`] with options.
pub fn parse_with(text: &str, opts: &ParseOptions) -> Result<RTable, SurfaceParseError> {
    match detect_format(text) {
        Some(SurfaceFormat::Csv) => read_csv(text),
        Some(SurfaceFormat::Radiance) => read_radiance_with(
            text,
            &RadianceOptions {
                keep_padding_planes: opts.keep_padding_planes,
                ..RadianceOptions::default()
            },
        ),
        Some(SurfaceFormat::Rtb) => read_rtb(text),
        None => {
            let line = text::lines(text)
                .iter()
                .find(|l| !l.1.trim().is_empty())
                .map(|l| l.0)
                .unwrap_or(1);
            Err(SurfaceParseError::new(
                line,
                "unrecognised r-table format: expected a CSV header `tan_gamma\\beta,<β values>`, \
                 a Radiance data file (starting with its number of dimensions) or `RTable.v2`",
            ))
        }
    }
}
