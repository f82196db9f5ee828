//! Radiance export: any scheme as a Radiance scene whose direct-light rtrace run reproduces the
//! engine's luminance and illuminance grids (issue 7).
//!
//! * Roads: one polygon per strip; r-table strips use `plasdata` over an r-table data file and
//!   the corrected angle file [`rtable::rtable_cal`] (fixes to the 2004 talk's files listed
//!   there); other strips plain `plastic` (Lambertian, ρ = 0.2 unless the strip has its own
//!   surface).
//! * Luminaires: `brightdata` over the engine's own intensity table (C, γ) and
//!   [`luminaire::luminaire_cal`], which maps each ray into the luminaire's rotated and tilted
//!   frame with the recipe of STANDARDS.md §1.2; no ies2rad (see [`luminaire`]).
//! * `run.sh`: rtrace with `-ab 0` from each observer's eye to each grid point (luminance) and
//!   `rtrace -I` at the illuminance points, results in the engine's order.
//!
//! Engine module: plain text generation, no I/O.
pub mod archive;
pub mod export;
pub mod luminaire;
pub mod rtable;
pub mod scene;

pub use archive::{tar, write_files};
pub use export::{ExportError, ExportOptions, export, luminance_run_name, scene_of};
pub use luminaire::{PlacedLuminaire, Window};
pub use rtable::AlphaMode;
pub use scene::{
    IlluminanceRun, LuminanceRun, LuminanceWindow, SceneLuminaire, SceneSpec, SceneStrip,
    StripMaterial, VeilingRules, VeilingRun, write_scene,
};
