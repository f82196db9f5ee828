//! Request and response types (serde + utoipa) and their conversions to and from the engine.

pub mod compliance;
pub mod fit;
pub mod jobs;
pub mod optimise;
pub mod photometry;
pub mod result;
pub mod scheme;
pub mod surface;
