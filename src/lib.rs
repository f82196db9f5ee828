//! roadlux — road-lighting calculations per EN 13201 / CIE 140, as a library and an HTTP service.
//!
//! Engine (plain synchronous Rust, no HTTP/JSON/tokio): `photometry`, `surface`, `scheme`,
//! `calc`, `compliance`. Shell: `jobs` (rayon pool, job store), `api` (axum, serde, utoipa).
//! See ARCHITECTURE.md for the code map and invariants.

// The crate's own unit tests may include the integration tests' shared builders, which name
// the crate `roadlux`.
#[cfg(test)]
extern crate self as roadlux;

pub mod api;
mod axis;
pub mod calc;
pub mod cancel;
pub mod compliance;
pub mod config;
pub mod fit;
pub mod jobs;
pub mod optimise;
pub mod persist;
pub mod photometry;
pub mod radiance;
pub mod render;
pub mod scheme;
pub mod startup;
pub mod surface;
pub mod telemetry;
