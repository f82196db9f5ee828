//! The evaluator: grids, observers, windows, quantities per point, metrics, TI, EIR.
//!
//! Conventions: [`frame`] (stated once, and carried in every [`Evaluation`] as
//! `conventions`). Entry point: [`evaluate`]; per-point functions for other modules:
//! [`luminance_at`], [`illuminance_at`] and the prepared [`Calculator`].

pub mod evaluate;
pub mod frame;
pub mod informative;
pub mod isa;
pub mod metrics;
pub mod quantities;
pub mod ti;

pub use evaluate::{
    Cancelled, CarriagewayResult, Contributions, Control, EirEdge, EirResult, Evaluation,
    ObserverResult, RowUsed, RulesUsed, StripIlluminance, Worst, contribution_count, evaluate,
    evaluate_on, luminance_points_across, observers_of,
};
pub use frame::{Aim, Attitude, CONVENTIONS, beta_deg};
pub use isa::Isa;
pub use metrics::{Grid, IlluminanceGrids, IlluminanceMetrics, LuminanceMetrics};
pub use quantities::{Calculator, Observer, PointIlluminance, illuminance_at, luminance_at};
pub use ti::{LuminaireRef, TiPath, TiPosition, TiResult, age_factor, f_ti, moving_observer_ti};
