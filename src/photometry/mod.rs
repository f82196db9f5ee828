//! Luminaire photometry: readers (IES LM-63, EULUMDAT), the one intensity model, derived values,
//! validation report, writers. Engine module: no HTTP, no JSON.
pub mod model;

pub use model::{IntensityTable, Metadata, Photometry, SourceFormat, Symmetry, TableError};
