//! POST /v1/surfaces/fit: the request (scheme, calibrated pictures or spot readings) and the
//! fit report (docs/SURFACE-FIT.md).

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::dto::scheme::SchemeRequest;

/// Most pictures in one fit.
pub const MAX_FIT_IMAGES: usize = 16;
/// Most spot readings in one request.
pub const MAX_SPOT_READINGS: usize = 100_000;
/// Most α planes asked for.
pub const MAX_ALPHA_PLANES: usize = 8;

/// Fit the r-table of a carriageway to calibrated HDR pictures or luminance-meter readings.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FitRequestDto {
    /// The installation as it was when measured (road, luminaires, maintenance factor); its
    /// carriageway's own surface is not used.
    pub scheme: SchemeRequest,
    /// Id of the carriageway strip whose surface is fitted (default: the first carriageway).
    #[serde(default)]
    pub carriageway: Option<String>,
    /// Calibrated Radiance pictures (RGBE or XYZE, `EXPOSURE` honoured), base64 in JSON.
    #[serde(default)]
    pub images: Vec<FitImageDto>,
    /// Spot readings (a luminance meter): eye, point seen, luminance.
    #[serde(default)]
    pub readings: Vec<SpotReadingDto>,
    /// α planes to fit, degrees (each reading goes to the nearest); default one plane at the
    /// median α of the readings.
    #[serde(default)]
    pub alpha_planes: Vec<f64>,
    /// Prior for the cells the data do not reach: a built-in table name or an upload id
    /// (default: the built-in CIE table that fits the data best, scaled).
    #[serde(default)]
    pub prior: Option<String>,
    /// Weight of the smoothness term per neighbour pair, in readings [0.001].
    #[serde(default)]
    pub smoothness: Option<f64>,
    /// Weight of the prior per cell, in readings (> 0) [0.0001].
    #[serde(default)]
    pub prior_weight: Option<f64>,
    /// Installation state at the time of measurement: `maintained` (× MF, default) or
    /// `initial`.
    #[serde(default)]
    pub state: Option<String>,
    /// Name of the stored table [`fitted`].
    #[serde(default)]
    pub name: Option<String>,
}

/// One calibrated picture.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FitImageDto {
    /// The Radiance picture file, base64 (standard alphabet, padding optional).
    pub hdr: String,
    /// The camera as Radiance view options (`-vtv -vp x y z -vd dx dy dz -vu 0 0 1 -vh deg
    /// -vv deg [-vs s -vl l]`, metres in the scheme's frame); default: the picture's `VIEW=`.
    #[serde(default)]
    pub view: Option<String>,
    /// A Radiance picture of the same size, base64: pixels where it is > 0 are used.
    #[serde(default)]
    pub mask: Option<String>,
}

/// A luminance-meter reading.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SpotReadingDto {
    /// Eye (meter) position, m: x, y, z above the road.
    pub eye: [f64; 3],
    /// The road point measured, m: x, y.
    pub point: [f64; 2],
    /// Luminance, cd/m².
    pub luminance: f64,
}

/// The fit report, the result of a fit job.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct FitReportDto {
    /// Id of the stored table: usable as `surface` in any scheme, and at
    /// GET /v1/surfaces/{id}, …/{id}/csv, …/{id}/radiance.
    pub surface: String,
    /// The carriageway fitted.
    pub carriageway: String,
    /// How each picture's pixels were used.
    pub images: Vec<FitImageUse>,
    /// Spot readings given.
    pub spot_readings: usize,
    /// tan ε axis of the fitted table.
    pub tan_eps: Vec<f64>,
    /// β axis, degrees.
    pub beta: Vec<f64>,
    pub planes: Vec<FitPlaneDto>,
}

/// Pixels of one picture.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct FitImageUse {
    pub width: usize,
    pub height: usize,
    /// Product of the picture's EXPOSURE values (divided out).
    pub exposure: f64,
    /// Pixels whose ray meets the road plane.
    pub on_road_plane: usize,
    /// … on the carriageway.
    pub on_carriageway: usize,
    /// … unmasked and lit: the readings.
    pub used: usize,
    /// Index of the first of its readings in the fit's numbering (worst residuals refer to it).
    pub first_reading: usize,
}

/// One α plane of the fit.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct FitPlaneDto {
    /// Observation angle, degrees.
    pub alpha_deg: f64,
    /// Readings (pixels and spots) used for this plane.
    pub readings_used: usize,
    /// r, sr⁻¹, one row per tan ε, one column per β.
    pub r: Vec<Vec<f64>>,
    /// Per cell, same shape: true when the data decide it, false when it comes from the prior.
    pub constrained: Vec<Vec<bool>>,
    /// Number of constrained cells.
    pub constrained_cells: usize,
    /// The cells taken from the prior, as [tan ε, β°] pairs.
    pub unconstrained: Vec<[f64; 2]>,
    /// Prior table and its scale to the data.
    pub prior: String,
    pub prior_scale: f64,
    /// RMS of the relative residuals (fitted − measured)/measured.
    pub rms_relative: f64,
    /// The readings explained worst (at most 10).
    pub worst: Vec<FitResidualDto>,
    /// Average luminance coefficient Q0, sr⁻¹, and the specular factors of this plane.
    pub q0: f64,
    pub s1: Option<f64>,
    pub s2: Option<f64>,
    /// Nearest CIE class by S1 (R1–R4, C1–C2, …), when S1 falls in one.
    pub class: Option<String>,
}

/// A reading the fit explains worst.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct FitResidualDto {
    /// Reading index: the spot readings first (`readings[i]` of the request), then the
    /// pictures' pixels (see `images[].first_reading`).
    pub reading: usize,
    /// Picture index and pixel (column, row from the top), for a pixel.
    pub image: Option<usize>,
    pub pixel: Option<[usize; 2]>,
    /// cd/m².
    pub measured: f64,
    pub fitted: f64,
    pub relative: f64,
}
