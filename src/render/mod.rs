//! Pictures and reports of an evaluation: false-colour plans with isolines, polar curves,
//! the observer's view, CSV, the HTML and PDF report. Pure functions of the engine's own
//! structs (`Scheme`, `calc::Evaluation`, `compliance::AreaCompliance`, `EnergyReport`): no
//! HTTP, no JSON. SVG is the one drawing format; PNG (resvg) and PDF (svg2pdf) are made from
//! the same SVG with the embedded DejaVu Sans font (no system fonts), see [`raster`].

pub mod colormap;
pub mod contour;
pub mod csv;
pub mod hdr;
pub mod plan;
pub mod polar;
pub mod raster;
pub mod report;
pub mod svg;
pub mod view;

pub use colormap::ColorMap;
pub use plan::{PlanError, PlanSpec, Quantity};

/// Largest grid (points) drawn as a plan: every point is one SVG rectangle.
pub const MAX_PLAN_POINTS: usize = 100_000;
