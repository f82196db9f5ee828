//! Luminaire photometry: readers (IES LM-63, EULUMDAT), the one intensity model, derived values,
//! validation report, writers. Engine module: no HTTP, no JSON.
//!
//! Entry points: [`parse`] (detects the format from the content), [`parse_ies`], [`parse_ldt`],
//! [`Photometry::derived`], [`Photometry::default_street_side_c`], [`write_ies`], [`write_ldt`].
//!
//! Decisions, in one place (details in the module docs of [`ies`], [`eulumdat`], [`derive`](mod@derive),
//! [`write`](mod@write)):
//! * EULUMDAT: lamp set 1 scales the cd/klm table (further sets are alternative equipment);
//!   a negative lamp count means absolute photometry (no lamp flux, no LOR).
//! * IES photometric types A and B are refused with an error naming the field; type C only.
//! * IES TILT=INCLUDE: factor applied only when a tilt angle is given (linear in the tilt
//!   table); `TILT=<file>` only with the file's contents supplied — files named in an upload are
//!   never opened.
//! * IES ballast factor (and ballast-lamp factor) are kept in the metadata, not applied; the
//!   candela multiplier is applied. The model is the luminaire as rated.
//! * IES horizontal sets 90–270 are mirrored to 0–360 (I(C) = I(180° − C)); 0–359 (any full set
//!   without a 360° plane) is closed with the 0° plane; a given 360° plane is replaced by the
//!   0° plane so that the seam is continuous (warning when they differed).
//! * Flux: trapezoid over solid angle (see [`derive::flux_between`]).
//! * Street side: 90° for EULUMDAT; for IES the throw direction snapped to the axes, flagged
//!   ambiguous when weak.
pub mod derive;
pub mod eulumdat;
pub mod ies;
mod lex;
pub mod model;
pub mod symmetry;
pub mod validate;
pub mod write;

pub use derive::Derived;
pub use eulumdat::parse_ldt;
pub use ies::parse_ies;
pub use model::{
    IntensityTable, LampSet, Metadata, Photometry, SourceFormat, Symmetry, TableError, TiltTable,
};
pub use validate::{Issue, ParseFailure, ParseOptions, Parsed, ValidationReport};
pub use write::{write_ies, write_ldt};

/// Read an IES LM-63 or EULUMDAT file, telling them apart by content (not by file name):
/// * first line starting with `IESNA` / `IES:` → IES;
/// * otherwise any line starting with `TILT=` (1986-style IES with free text before it) → IES;
/// * otherwise lines 2–4 holding whole numbers (Ityp, Isym, Mc) → EULUMDAT;
/// * otherwise the file is rejected, saying which was expected.
pub fn parse(text: &str, opts: &ParseOptions) -> Result<Parsed, ParseFailure> {
    match detect(text) {
        Some(SourceFormat::Ies) => parse_ies(text, opts),
        Some(_) => parse_ldt(text, opts),
        None => Err(ParseFailure {
            report: ValidationReport {
                errors: vec![Issue::new(
                    Some(1),
                    "format",
                    "not a photometry file: an IES LM-63 file needs a TILT= line before its \
                     numbers (and usually starts with IESNA:LM-63-…), an EULUMDAT file has Ityp \
                     (0–3), Isym (0–4) and the number of C-planes on lines 2–4",
                )],
                warnings: vec![],
            },
        }),
    }
}

/// The format a text looks like (see [`parse`]), `None` when it is neither.
pub fn detect(text: &str) -> Option<SourceFormat> {
    let lines = lex::split_lines(text);
    let first = lines.first().map(|l| l.text.trim().to_ascii_uppercase())?;
    if first.starts_with("IESNA") || first.starts_with("IES:") {
        return Some(SourceFormat::Ies);
    }
    if lines.iter().any(|l| lex::tilt_value(l.text).is_some()) {
        return Some(SourceFormat::Ies);
    }
    // whole numbers on lines 2–4 (their ranges are checked by the reader, which then names the
    // offending field instead of a vague "unknown format")
    let whole = |i: usize| {
        lines
            .get(i)
            .and_then(|l| lex::parse_f64(l.text))
            .is_some_and(|v| v.fract() == 0.0 && v.abs() < 1e9)
    };
    if whole(1) && whole(2) && whole(3) {
        return Some(SourceFormat::Eulumdat);
    }
    None
}
