//! The scheme request (POST /v1/evaluate, POST /v1/jobs, `roadlux evaluate`) and its conversion
//! into the engine's `scheme::SchemeSpec`. Field names are the JSON names; every error the
//! conversion or the engine's validation finds carries the JSON path of the field.

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::Deserialize;
use utoipa::ToSchema;

use crate::api::error::FieldError;
use crate::api::inline_cache::InlineParse;
use crate::photometry::{self, ParseOptions, Photometry};
use crate::scheme::{
    self, Arrangement, ArrangementKind, Direction, ObserverSpec, Orientation, RowSpec, Rules,
    Screening, Side, State, StripKind, StripSpec, SurfaceRef, Traffic, TwoWayObservers,
};
use crate::surface::{self, Surface};

/// A road-lighting scheme: the cross-section, the luminaires and (optionally) calculation rules.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "name": "Two-lane street with footways",
    "profile": [
        {"id": "footway-south", "kind": "footway", "width": 2.0, "class": "P3"},
        {"id": "road", "kind": "carriageway", "width": 7.0, "lanes": 2, "surface": "R3", "class": "M4"},
        {"id": "footway-north", "kind": "footway", "width": 2.0, "class": "P3"}
    ],
    "rows": [{
        "photometry": {"id": "3f7a…(the id returned by POST /v1/photometry)"},
        "y": 2.5, "x_offset": 0.0, "spacing": 30.0, "height": 8.0, "tilt": 0.0,
        "maintenance_factor": 0.8, "flux_factor": 1.0, "power_w": 40.0
    }]
}))]
pub struct SchemeRequest {
    /// Free label, echoed in the result.
    #[serde(default)]
    pub name: Option<String>,
    /// Strips of the cross-section, from y = 0 (outer edge of the first strip) towards +y.
    pub profile: Vec<StripDto>,
    /// Explicit luminaire rows.
    #[serde(default)]
    pub rows: Vec<RowDto>,
    /// Usual arrangements (single-sided, opposite, staggered, twin central …) that expand to
    /// rows; appended after `rows`.
    #[serde(default)]
    pub arrangements: Vec<ArrangementDto>,
    /// Calculation rules; every field is optional and defaults to EN 13201-3 / CIE 140.
    #[serde(default)]
    pub rules: RulesDto,
    /// Standard whose classes `profile[].class` names (default `EN 13201-2:2015`).
    #[serde(default)]
    pub standard: Option<String>,
    /// Include the point grids in the result (default true); false gives only the figures.
    #[serde(default)]
    pub include_grids: Option<bool>,
    /// The bulky parts of the result to include (default both): `grids` (the luminance grid
    /// of every observer, the E_h grid of every strip) and `ti_positions` (every position of
    /// the moving TI observer). `[]` gives the figures only, which is cheaper to compute and
    /// to send. `include_grids: false` leaves the grids out whatever this says. The query
    /// parameter `include` of POST /v1/evaluate replaces this field.
    #[serde(default)]
    pub include: Option<Vec<IncludePart>>,
    /// Your own criteria set (national annex, tender specification); `profile[].class` names
    /// are looked up here first, then in `standard`.
    #[serde(default)]
    pub criteria_set: Option<super::compliance::CriteriaSetDto>,
    /// Options of the compliance check (facial recognition criteria, TI relaxation).
    #[serde(default)]
    pub compliance: super::compliance::ComplianceOptionsDto,
    /// EN 13201-5 operating profile for the energy indicators (default 4 000 h/yr at full
    /// power, no standby, one luminaire per pole).
    #[serde(default)]
    pub energy: Option<super::compliance::EnergyProfileDto>,
}

/// Kind of a strip of the cross-section.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum StripKindDto {
    Carriageway,
    Footway,
    CycleTrack,
    Median,
    Verge,
    ParkingLane,
}

impl From<StripKindDto> for StripKind {
    fn from(k: StripKindDto) -> Self {
        match k {
            StripKindDto::Carriageway => StripKind::Carriageway,
            StripKindDto::Footway => StripKind::Footway,
            StripKindDto::CycleTrack => StripKind::CycleTrack,
            StripKindDto::Median => StripKind::Median,
            StripKindDto::Verge => StripKind::Verge,
            StripKindDto::ParkingLane => StripKind::ParkingLane,
        }
    }
}

/// Direction along the road axis.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema, PartialEq, Eq)]
pub enum DirectionDto {
    /// Towards +x.
    #[serde(rename = "+x")]
    PosX,
    /// Towards −x.
    #[serde(rename = "-x")]
    NegX,
}

impl From<DirectionDto> for Direction {
    fn from(d: DirectionDto) -> Self {
        match d {
            DirectionDto::PosX => Direction::PosX,
            DirectionDto::NegX => Direction::NegX,
        }
    }
}

/// Traffic of a carriageway.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum TrafficDto {
    /// Lanes of the lower-y half run +x, the upper half −x (right-hand traffic).
    #[default]
    TwoWay,
    /// All lanes run in `direction`.
    OneWay,
}

/// The road surface of a strip: a name (`"R3"`, a built-in CIE table, or the id of an uploaded
/// table), or an object.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(
    untagged,
    expecting = "a surface name such as \"R3\", or an object {\"id\"}, {\"data\"} or {\"lambertian_q\"}"
)]
pub enum SurfaceDto {
    /// Built-in table name (R1–R4, C1, C2, W3, W4 …) or id returned by POST /v1/surfaces.
    Name(String),
    Object(SurfaceObjectDto),
}

/// A surface given as an object; exactly one of `name`, `id`, `data`, `lambertian_q`.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SurfaceObjectDto {
    /// Built-in table name.
    #[serde(default)]
    pub name: Option<String>,
    /// Id of a table uploaded with POST /v1/surfaces.
    #[serde(default)]
    pub id: Option<String>,
    /// The table itself: CSV, Radiance data file or DIALux .rtb text (format detected).
    #[serde(default)]
    pub data: Option<String>,
    /// A Lambertian (perfectly diffuse) surface with luminance coefficient q, sr⁻¹ (L = q·E).
    #[serde(default)]
    pub lambertian_q: Option<f64>,
}

/// One strip of the cross-section.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"id": "road", "kind": "carriageway", "width": 7.0, "lanes": 2, "surface": "R3", "class": "M4"}))]
pub struct StripDto {
    /// Unique id of the strip (used in results and arrangements).
    pub id: String,
    pub kind: StripKindDto,
    /// Width across the road, m (> 0, at most 1 000).
    #[schema(exclusive_minimum = 0.0, maximum = 1000.0)]
    pub width: f64,
    /// Number of lanes (carriageways: ≥ 1; ignored for other strips).
    #[serde(default)]
    pub lanes: usize,
    /// Traffic on a carriageway (default two-way).
    #[serde(default)]
    pub traffic: TrafficDto,
    /// Direction of a one-way carriageway (default `+x`).
    #[serde(default)]
    pub direction: Option<DirectionDto>,
    /// Direction of each lane, lane 0 at the lowest y (overrides `traffic`).
    #[serde(default)]
    pub lane_directions: Option<Vec<DirectionDto>>,
    /// Road surface (required for carriageways; luminance is calculated on carriageways only).
    #[serde(default)]
    pub surface: Option<SurfaceDto>,
    /// Measured Q0 of the actual surface, sr⁻¹ (0.001 … 10); the table is scaled by Q0 / Q0
    /// of the table.
    #[serde(default)]
    #[schema(minimum = 0.001, maximum = 10.0)]
    pub q0: Option<f64>,
    /// Lighting class to check (`M3`, `C2`, `P4` …) in `standard`.
    #[serde(default)]
    pub class: Option<String>,
}

/// Photometry of a row: exactly one of `id` (uploaded with POST /v1/photometry), `ies`
/// (inline IES LM-63 text) or `ldt` (inline EULUMDAT text).
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"id": "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"}))]
pub struct PhotometryRefDto {
    /// Id returned by POST /v1/photometry (SHA-256 of the file).
    #[serde(default)]
    pub id: Option<String>,
    /// Inline IES LM-63 file text.
    #[serde(default)]
    pub ies: Option<String>,
    /// Inline EULUMDAT (.ldt) file text.
    #[serde(default)]
    pub ldt: Option<String>,
    /// Contents of the tilt file for an inline IES file that says `TILT=<file>`.
    #[serde(default)]
    pub tilt_data: Option<String>,
    /// Lamp tilt angle, degrees, at which an inline IES file's TILT factor is applied
    /// (default: no factor). Uploaded files take it as a query parameter of the upload.
    #[serde(default)]
    pub lamp_tilt: Option<f64>,
}

/// A bulky, optional part of an evaluation result.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum IncludePart {
    /// The point grids (luminance per observer, E_h per strip).
    Grids,
    /// The positions of the moving TI observer.
    TiPositions,
}

impl IncludePart {
    /// The part named `name` (`grids`, `ti_positions`) of the query parameter `include`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "grids" => Some(IncludePart::Grids),
            "ti_positions" => Some(IncludePart::TiPositions),
            _ => None,
        }
    }
}

/// Which side a luminaire's street side faces.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema, PartialEq, Eq)]
pub enum SideDto {
    #[serde(rename = "+y")]
    PosY,
    #[serde(rename = "-y")]
    NegY,
}

/// A row of identical luminaires at x = x_offset + k·spacing (k = …, −1, 0, 1, …).
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "photometry": {"id": "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"},
    "y": 1.0, "x_offset": 0.0, "spacing": 30.0, "height": 10.0, "tilt": 0.0, "rotation": 180.0,
    "maintenance_factor": 1.0, "flux_factor": 1.0, "power_w": 60.0
}))]
pub struct RowDto {
    pub photometry: PhotometryRefDto,
    /// Light-centre position across the road, m.
    pub y: f64,
    /// Position along the road of luminaire k = 0, m (default 0; within ±100 000 m).
    #[serde(default)]
    #[schema(minimum = -100000.0, maximum = 100000.0)]
    pub x_offset: f64,
    /// Spacing along the road, m (> 0, at most 100 000; luminaires in reach count against
    /// ROADLUX_MAX_LUMINAIRES).
    #[schema(exclusive_minimum = 0.0, maximum = 100000.0)]
    pub spacing: f64,
    /// Light-centre height above the road, m (> 1.5, at most 1 000).
    #[schema(exclusive_minimum = 1.5, maximum = 1000.0)]
    pub height: f64,
    /// Tilt in application, degrees, within ±90° (default 0): the luminaire turns about the
    /// horizontal axis perpendicular to its street side (the axis at C = street_side_c − 90°);
    /// positive tilt raises the street side, so the beam moves across the road.
    #[serde(default)]
    pub tilt: f64,
    /// Roll, degrees, within ±90° (default 0): after the tilt, the luminaire turns right-handed
    /// about its street-side axis; positive roll raises the C = street_side_c + 90° side.
    #[serde(default)]
    #[schema(exclusive_minimum = -90.0, exclusive_maximum = 90.0)]
    pub roll: f64,
    /// Tilt during measurement, degrees (default: as stated in the photometry file).
    #[serde(default)]
    pub tilt_during_measurement: Option<f64>,
    /// Rotation ψ, degrees: azimuth of the photometric C0 direction from +x, counter-clockwise
    /// seen from above. When absent the luminaire faces `facing`.
    #[serde(default)]
    pub rotation: Option<f64>,
    /// Side the street side faces when `rotation` is absent (default `+y`).
    #[serde(default)]
    pub facing: Option<SideDto>,
    /// C angle of the street side in the photometry's own frame, degrees (default: 90° for
    /// EULUMDAT, detected from the throw direction for IES). Used with `facing` and with an
    /// explicit `rotation`: the tilt and roll axes follow it.
    #[serde(default)]
    pub street_side_c: Option<f64>,
    /// Maintenance factor MF, 0.01 ≤ MF ≤ 1 (default 1).
    #[serde(default = "one")]
    #[schema(minimum = 0.01, maximum = 1.0)]
    pub maintenance_factor: f64,
    /// Flux factor (dimming, lumen package): 0 (off) or 1e-6 … 100 (default 1).
    #[serde(default = "one")]
    #[schema(minimum = 0.0, maximum = 100.0)]
    pub flux_factor: f64,
    /// System power per luminaire, W, 0 … 100 000 (default 0; used for energy indicators).
    #[serde(default)]
    #[schema(minimum = 0.0, maximum = 100000.0)]
    pub power_w: f64,
    /// Only luminaires k = first..=last exist (default: the row runs on indefinitely).
    #[serde(default)]
    pub first: Option<i64>,
    #[serde(default)]
    pub last: Option<i64>,
}

fn one() -> f64 {
    1.0
}

/// Arrangement kinds (EN 13201-3 Annex A).
#[derive(Debug, Clone, Copy, Deserialize, ToSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ArrangementKindDto {
    /// One row at the lower-y kerb, facing +y.
    SingleLeft,
    /// One row at the higher-y kerb, facing −y.
    SingleRight,
    /// Rows at both kerbs, same x.
    Opposite,
    /// Rows at both kerbs, the higher-y row shifted by half a spacing.
    Staggered,
    /// Two arms on a pole line in the median between two carriageways.
    TwinCentral,
    /// Twin central plus a row at each outer kerb.
    TwinCentralOpposite,
}

impl From<ArrangementKindDto> for ArrangementKind {
    fn from(k: ArrangementKindDto) -> Self {
        match k {
            ArrangementKindDto::SingleLeft => ArrangementKind::SingleLeft,
            ArrangementKindDto::SingleRight => ArrangementKind::SingleRight,
            ArrangementKindDto::Opposite => ArrangementKind::Opposite,
            ArrangementKindDto::Staggered => ArrangementKind::Staggered,
            ArrangementKindDto::TwinCentral => ArrangementKind::TwinCentral,
            ArrangementKindDto::TwinCentralOpposite => ArrangementKind::TwinCentralOpposite,
        }
    }
}

/// An arrangement: rows placed relative to the kerbs of a carriageway (or the median between
/// two). The luminaire fields are those of a row, without `y`.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "kind": "twin_central", "carriageway": "west", "second_carriageway": "east", "arm": 1.5,
    "photometry": {"id": "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"},
    "spacing": 40.0, "height": 12.0, "maintenance_factor": 0.8
}))]
pub struct ArrangementDto {
    pub kind: ArrangementKindDto,
    /// Id of the carriageway (the lower-y one for the twin-central kinds).
    pub carriageway: String,
    /// Id of the higher-y carriageway (twin-central kinds).
    #[serde(default)]
    pub second_carriageway: Option<String>,
    /// Horizontal distance of the light centre beyond the kerb over the carriageway, m
    /// (negative = behind the kerb; default 0).
    #[serde(default)]
    pub overhang: f64,
    /// Pole-to-kerb distance, m (reported only; default 0).
    #[serde(default)]
    pub setback: f64,
    /// Twin central: arm reach from the pole line, m (default 0).
    #[serde(default)]
    pub arm: f64,
    /// Twin central: y of the pole line, m (default: centre of the median).
    #[serde(default)]
    pub pole_y: Option<f64>,
    pub photometry: PhotometryRefDto,
    /// Position along the road of luminaire k = 0, m (default 0).
    #[serde(default)]
    #[schema(minimum = -100000.0, maximum = 100000.0)]
    pub x_offset: f64,
    /// Spacing along the road, m.
    #[schema(exclusive_minimum = 0.0, maximum = 100000.0)]
    pub spacing: f64,
    /// Light-centre height, m.
    #[schema(exclusive_minimum = 1.5, maximum = 1000.0)]
    pub height: f64,
    /// Tilt in application, degrees (default 0); positive raises each row's street side
    /// (each row tilts towards its own carriageway).
    #[serde(default)]
    pub tilt: f64,
    /// Roll about each row's street-side axis, degrees (default 0).
    #[serde(default)]
    #[schema(exclusive_minimum = -90.0, exclusive_maximum = 90.0)]
    pub roll: f64,
    #[serde(default)]
    pub tilt_during_measurement: Option<f64>,
    /// Rotation ψ of the lower-y row, degrees (the other side gets ψ + 180°); when absent each
    /// row faces the carriageway.
    #[serde(default)]
    pub rotation: Option<f64>,
    #[serde(default)]
    pub street_side_c: Option<f64>,
    #[serde(default = "one")]
    #[schema(minimum = 0.01, maximum = 1.0)]
    pub maintenance_factor: f64,
    #[serde(default = "one")]
    #[schema(minimum = 0.0, maximum = 100.0)]
    pub flux_factor: f64,
    #[serde(default)]
    #[schema(minimum = 0.0, maximum = 100000.0)]
    pub power_w: f64,
}

/// An observer placed by hand.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ObserverDto {
    /// Eye position along the road, m.
    pub x: f64,
    /// Eye position across the road, m.
    pub y: f64,
    /// Eye height above the road, m (default 1.5).
    #[serde(default)]
    pub z: Option<f64>,
    /// Viewing direction (default `+x`).
    #[serde(default)]
    pub direction: Option<DirectionDto>,
}

#[derive(Debug, Clone, Copy, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TwoWayObserversDto {
    SameEnd,
    FromTrafficSide,
}

#[derive(Debug, Clone, Copy, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ScreeningDto {
    TransversePlane,
    TrueElevation,
}

#[derive(Debug, Clone, Copy, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum StateDto {
    Initial,
    Maintained,
}

/// Threshold-increment rules (EN 13201-3 §9 / CIE 140); all optional.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TiRulesDto {
    /// Calculate TI at all (default true).
    pub enabled: Option<bool>,
    /// Observer age, years (default 23).
    pub age: Option<f64>,
    /// First observer position = factor · (H − eye height) before the field (default 2.75).
    pub first_position_factor: Option<f64>,
    /// Step between observer positions, m (default: D of the luminance grid).
    pub step: Option<f64>,
    /// Number of observer positions (default: N of the luminance grid); positions ×
    /// observers count against ROADLUX_MAX_POINTS.
    pub positions: Option<usize>,
    /// Screening (car roof) angle above horizontal, degrees (default 20).
    pub screen_angle: Option<f64>,
    pub screening: Option<ScreeningDto>,
    /// Line of sight below horizontal, degrees (default 1).
    pub sight_down: Option<f64>,
    /// Angles θ counted, degrees (default 1.5 … 60).
    pub theta_min: Option<f64>,
    pub theta_max: Option<f64>,
    /// Luminaires counted up to this distance ahead of the eye, m (default 500).
    pub max_distance: Option<f64>,
    /// Installation state for L_v and L̄ in TI (default initial).
    pub state: Option<StateDto>,
}

/// Calculation rules of EN 13201-3 / CIE 140. Every field is optional; the values used are
/// reported in the result's `conventions.rules`.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RulesDto {
    /// Number of longitudinal points N (default per EN 13201-3: 10 up to 30 m spacing, else D ≤ 3 m).
    pub n: Option<usize>,
    /// Longitudinal point spacing D, m (N = ceil(field / D)); ignored when `n` is set.
    pub d: Option<f64>,
    /// N for short fields (default 10).
    pub n_default: Option<usize>,
    /// Field length up to which `n_default` applies, m (default 30).
    pub n_threshold: Option<f64>,
    /// Largest D beyond the threshold, m (default 3).
    pub d_max: Option<f64>,
    /// Field length along the road, m (default: spacing of the reference row).
    pub field_length: Option<f64>,
    /// Row whose luminaire k = 0 starts the field (default 0).
    pub reference_row: Option<usize>,
    /// Luminance points across each lane (default 3).
    pub points_per_lane: Option<usize>,
    /// Illuminance points across every strip (default: max(3, ceil(width / 1.5 m))).
    pub illuminance_points_across: Option<usize>,
    /// Smallest number of illuminance points across a strip (default 3).
    pub illuminance_min_points: Option<usize>,
    /// Largest transverse illuminance point spacing, m (default 1.5).
    pub illuminance_d_max: Option<f64>,
    /// Observer distance before the field, m (default 60).
    pub observer_distance: Option<f64>,
    /// Eye height, m (default 1.5).
    pub eye_height: Option<f64>,
    /// Observers of a two-way carriageway (default same_end).
    pub two_way_observers: Option<TwoWayObserversDto>,
    /// Observers placed by hand, per carriageway id (replace the lane-centre observers).
    pub observers: Option<BTreeMap<String, Vec<ObserverDto>>>,
    /// Luminance window towards the observer, multiples of H (default 5).
    pub window_towards: Option<f64>,
    /// Luminance window beyond the point, multiples of H (default 12).
    pub window_beyond: Option<f64>,
    /// Optional lateral limit of the luminance window, multiples of H (default none).
    pub window_lateral: Option<f64>,
    /// Illuminance window radius, multiples of H (default 5).
    pub illuminance_window: Option<f64>,
    /// Height of the plane for semicylindrical and vertical illuminance, m (default 1.5).
    pub vertical_plane_height: Option<f64>,
    /// Width of the EIR strips, m: min(this, carriageway width / 2) (default 5).
    pub eir_max_width: Option<f64>,
    pub ti: Option<TiRulesDto>,
}

/// Looks up uploaded photometry and surfaces during conversion.
pub trait Resolver {
    fn photometry(&self, id: &str) -> Option<Arc<Photometry>>;
    /// A built-in table or an uploaded one, by name or id.
    fn surface(&self, name: &str) -> Option<Surface>;
    /// Inline photometry text, parsed (the service answers repeated texts from its cache,
    /// see `api::inline_cache`; by default every call parses).
    fn inline_photometry(
        &self,
        text: &str,
        opts: &ParseOptions,
    ) -> Result<Arc<InlineParse>, photometry::ParseFailure> {
        photometry::parse(text, opts).map(|p| {
            Arc::new(InlineParse {
                photometry: Arc::new(p.photometry),
                report: p.report,
            })
        })
    }
}

/// Stands in for photometry that could not be resolved, so that the engine can still validate
/// the rest of the scheme and every problem is reported at once. Never evaluated.
fn placeholder() -> Arc<Photometry> {
    static P: std::sync::OnceLock<Arc<Photometry>> = std::sync::OnceLock::new();
    P.get_or_init(|| Arc::new(Photometry::analytic("unresolved photometry", |_, _| 0.0)))
        .clone()
}

/// Converts the request into the engine's spec. Problems found here (unknown ids, unreadable
/// inline files) come back with their JSON paths next to a spec that uses placeholders, so
/// the engine's own validation can add its findings; the spec must not be evaluated then.
pub fn to_spec(req: &SchemeRequest, res: &dyn Resolver) -> (scheme::SchemeSpec, Vec<FieldError>) {
    let mut errors = Vec::new();
    let mut profile = Vec::with_capacity(req.profile.len());
    for (i, s) in req.profile.iter().enumerate() {
        profile.push(strip(s, &format!("profile[{i}]"), res, &mut errors));
    }
    let mut rows = Vec::with_capacity(req.rows.len());
    for (i, r) in req.rows.iter().enumerate() {
        let p = format!("rows[{i}]");
        let ph = photometry_of(&r.photometry, &format!("{p}.photometry"), res, &mut errors)
            .unwrap_or_else(placeholder);
        {
            rows.push(RowSpec {
                photometry: ph,
                y_m: r.y,
                x_offset_m: r.x_offset,
                spacing_m: r.spacing,
                height_m: r.height,
                tilt_deg: r.tilt,
                tilt_during_measurement_deg: r.tilt_during_measurement,
                orientation: match r.rotation {
                    Some(psi) => Orientation::Rotation(psi),
                    None => Orientation::Facing {
                        side: match r.facing {
                            Some(SideDto::NegY) => Side::NegY,
                            _ => Side::PosY,
                        },
                    },
                },
                street_side_c_deg: r.street_side_c,
                roll_deg: r.roll,
                flux_factor: r.flux_factor,
                maintenance_factor: r.maintenance_factor,
                power_w: r.power_w,
                k_range: match (r.first, r.last) {
                    (None, None) => None,
                    (a, b) => Some((a.unwrap_or(i64::MIN / 4), b.unwrap_or(i64::MAX / 4))),
                },
            });
        }
    }
    let mut arrangements = Vec::with_capacity(req.arrangements.len());
    for (i, a) in req.arrangements.iter().enumerate() {
        let p = format!("arrangements[{i}]");
        let ph = photometry_of(&a.photometry, &format!("{p}.photometry"), res, &mut errors)
            .unwrap_or_else(placeholder);
        {
            let mut row = RowSpec::new(ph, 0.0, a.spacing, a.height);
            row.x_offset_m = a.x_offset;
            row.tilt_deg = a.tilt;
            row.tilt_during_measurement_deg = a.tilt_during_measurement;
            row.orientation = match a.rotation {
                Some(psi) => Orientation::Rotation(psi),
                None => Orientation::Facing { side: Side::PosY },
            };
            row.street_side_c_deg = a.street_side_c;
            row.roll_deg = a.roll;
            row.flux_factor = a.flux_factor;
            row.maintenance_factor = a.maintenance_factor;
            row.power_w = a.power_w;
            arrangements.push(Arrangement {
                kind: a.kind.into(),
                carriageway: a.carriageway.clone(),
                second_carriageway: a.second_carriageway.clone(),
                row,
                overhang_m: a.overhang,
                setback_m: a.setback,
                arm_m: a.arm,
                pole_y_m: a.pole_y,
            });
        }
    }
    let rules = rules(&req.rules);
    let spec = scheme::SchemeSpec {
        profile,
        rows,
        arrangements,
        rules,
    };
    (spec, errors)
}

fn strip(s: &StripDto, p: &str, res: &dyn Resolver, errors: &mut Vec<FieldError>) -> StripSpec {
    let traffic = match (&s.lane_directions, s.traffic) {
        (Some(v), _) => Traffic::PerLane(v.iter().map(|d| (*d).into()).collect()),
        (None, TrafficDto::OneWay) => {
            Traffic::OneWay(s.direction.unwrap_or(DirectionDto::PosX).into())
        }
        (None, TrafficDto::TwoWay) => {
            if s.direction.is_some() {
                errors.push(FieldError::new(
                    format!("{p}.direction"),
                    "a direction is only meaningful with \"traffic\": \"one_way\"",
                ));
            }
            Traffic::TwoWay
        }
    };
    let surface = match &s.surface {
        None => SurfaceRef::None,
        Some(SurfaceDto::Name(n)) => SurfaceRef::Named(n.clone()),
        Some(SurfaceDto::Object(o)) => surface_object(o, &format!("{p}.surface"), res, errors),
    };
    StripSpec {
        id: s.id.clone(),
        kind: s.kind.into(),
        width_m: s.width,
        lanes: s.lanes,
        traffic,
        surface,
        q0: s.q0,
        class: s.class.clone(),
    }
}

/// Stands in for a surface that could not be resolved (see `placeholder`).
fn unresolved_surface() -> SurfaceRef {
    SurfaceRef::Resolved {
        name: "unresolved surface".into(),
        surface: Surface::Lambertian { q: 0.07 },
    }
}

fn surface_object(
    o: &SurfaceObjectDto,
    p: &str,
    res: &dyn Resolver,
    errors: &mut Vec<FieldError>,
) -> SurfaceRef {
    let given = [
        o.name.is_some(),
        o.id.is_some(),
        o.data.is_some(),
        o.lambertian_q.is_some(),
    ]
    .iter()
    .filter(|b| **b)
    .count();
    if given != 1 {
        errors.push(FieldError::new(
            p,
            "give exactly one of \"name\", \"id\", \"data\" or \"lambertian_q\"",
        ));
        return unresolved_surface();
    }
    if let Some(n) = &o.name {
        return SurfaceRef::Named(n.clone());
    }
    if let Some(id) = &o.id {
        return match res.surface(id) {
            Some(sf) => SurfaceRef::Resolved {
                name: id.clone(),
                surface: sf,
            },
            None => {
                errors.push(FieldError::new(
                    format!("{p}.id"),
                    format!("no uploaded surface with id \"{id}\" (it may have been evicted; upload it again with POST /v1/surfaces)"),
                ));
                unresolved_surface()
            }
        };
    }
    if let Some(text) = &o.data {
        return match surface::parse(text) {
            Ok(t) => SurfaceRef::Resolved {
                name: if t.name.is_empty() {
                    "inline".into()
                } else {
                    t.name.clone()
                },
                surface: Surface::Table(Arc::new(t)),
            },
            Err(e) => {
                errors.push(FieldError {
                    path: format!("{p}.data"),
                    line: Some(e.line),
                    message: e.message,
                });
                unresolved_surface()
            }
        };
    }
    let q = o.lambertian_q.unwrap_or(0.0);
    if !(q.is_finite() && (scheme::MIN_Q0..=scheme::MAX_Q0).contains(&q)) {
        errors.push(FieldError::new(
            format!("{p}.lambertian_q"),
            format!(
                "must be a luminance coefficient in {} … {} sr⁻¹, got {q}",
                scheme::MIN_Q0,
                scheme::MAX_Q0
            ),
        ));
        return unresolved_surface();
    }
    SurfaceRef::Resolved {
        name: format!("Lambertian q = {q}"),
        surface: Surface::Lambertian { q },
    }
}

pub(crate) fn photometry_of(
    r: &PhotometryRefDto,
    p: &str,
    res: &dyn Resolver,
    errors: &mut Vec<FieldError>,
) -> Option<Arc<Photometry>> {
    let given = [r.id.is_some(), r.ies.is_some(), r.ldt.is_some()]
        .iter()
        .filter(|b| **b)
        .count();
    if given != 1 {
        errors.push(FieldError::new(
            p,
            "give exactly one of \"id\" (uploaded photometry), \"ies\" or \"ldt\" (file text)",
        ));
        return None;
    }
    if let Some(id) = &r.id {
        let found = res.photometry(id);
        if found.is_none() {
            errors.push(FieldError::new(
                format!("{p}.id"),
                format!("no photometry with id \"{id}\" (upload the file with POST /v1/photometry; ids of evicted files must be uploaded again)"),
            ));
        }
        return found;
    }
    let (key, text, want) = match (&r.ies, &r.ldt) {
        (Some(t), _) => ("ies", t, photometry::SourceFormat::Ies),
        (_, Some(t)) => ("ldt", t, photometry::SourceFormat::Eulumdat),
        _ => return None,
    };
    let opts = ParseOptions {
        tilt_data: r.tilt_data.clone(),
        tilt_angle_deg: r.lamp_tilt,
    };
    match res.inline_photometry(text, &opts) {
        Ok(parsed) if parsed.photometry.format != want => {
            errors.push(FieldError::new(
                format!("{p}.{key}"),
                format!(
                    "the text is a {} file, not {}; put it under \"{}\"",
                    format_name(parsed.photometry.format),
                    format_name(want),
                    if key == "ies" { "ldt" } else { "ies" }
                ),
            ));
            None
        }
        Ok(parsed) => Some(parsed.photometry.clone()),
        Err(f) => {
            for i in f.report.errors {
                errors.push(FieldError {
                    path: format!("{p}.{key}"),
                    line: i.line,
                    message: format!("{}: {}", i.field, i.message),
                });
            }
            None
        }
    }
}

pub fn format_name(f: photometry::SourceFormat) -> &'static str {
    match f {
        photometry::SourceFormat::Ies => "IES LM-63",
        photometry::SourceFormat::Eulumdat => "EULUMDAT",
        _ => "analytic",
    }
}

fn rules(d: &RulesDto) -> Rules {
    let mut r = Rules::default();
    macro_rules! set {
        ($src:expr => $dst:expr) => {
            if let Some(v) = $src {
                $dst = v;
            }
        };
    }
    r.n = d.n;
    r.d_m = d.d;
    set!(d.n_default => r.n_default);
    set!(d.n_threshold => r.n_threshold_m);
    set!(d.d_max => r.d_max_m);
    r.field_length_m = d.field_length;
    set!(d.reference_row => r.reference_row);
    set!(d.points_per_lane => r.points_per_lane);
    r.illum_points_across = d.illuminance_points_across;
    set!(d.illuminance_min_points => r.illum_n_min);
    set!(d.illuminance_d_max => r.illum_d_max_m);
    set!(d.observer_distance => r.observer_distance_m);
    set!(d.eye_height => r.eye_height_m);
    if let Some(t) = d.two_way_observers {
        r.two_way_observers = match t {
            TwoWayObserversDto::SameEnd => TwoWayObservers::SameEnd,
            TwoWayObserversDto::FromTrafficSide => TwoWayObservers::FromTrafficSide,
        };
    }
    if let Some(obs) = &d.observers {
        let eye = r.eye_height_m;
        r.observers = obs
            .iter()
            .map(|(id, v)| {
                (
                    id.clone(),
                    v.iter()
                        .map(|o| ObserverSpec {
                            x: o.x,
                            y: o.y,
                            z: o.z.unwrap_or(eye),
                            direction: o.direction.unwrap_or(DirectionDto::PosX).into(),
                        })
                        .collect(),
                )
            })
            .collect();
    }
    set!(d.window_towards => r.window_towards_h);
    set!(d.window_beyond => r.window_beyond_h);
    r.window_lateral_h = d.window_lateral.or(r.window_lateral_h);
    set!(d.illuminance_window => r.illum_window_h);
    set!(d.vertical_plane_height => r.vertical_plane_height_m);
    set!(d.eir_max_width => r.eir_max_width_m);
    if let Some(t) = &d.ti {
        set!(t.enabled => r.ti.enabled);
        set!(t.age => r.ti.age_years);
        set!(t.first_position_factor => r.ti.first_position_factor);
        r.ti.step_m = t.step.or(r.ti.step_m);
        r.ti.positions = t.positions.or(r.ti.positions);
        set!(t.screen_angle => r.ti.screen_angle_deg);
        if let Some(s) = t.screening {
            r.ti.screening = match s {
                ScreeningDto::TransversePlane => Screening::TransversePlane,
                ScreeningDto::TrueElevation => Screening::TrueElevation,
            };
        }
        set!(t.sight_down => r.ti.sight_down_deg);
        set!(t.theta_min => r.ti.theta_min_deg);
        set!(t.theta_max => r.ti.theta_max_deg);
        set!(t.max_distance => r.ti.max_distance_m);
        if let Some(s) = t.state {
            r.ti.state = match s {
                StateDto::Initial => State::Initial,
                StateDto::Maintained => State::Maintained,
            };
        }
    }
    r
}

/// Maps a path of the engine's validation onto the request's JSON names.
pub fn json_path_of_engine(path: &str) -> String {
    let mut p = path
        .replace(".orientation.rotation", ".rotation")
        .replace(".k_range", ".last")
        .replace("rules.ti.theta", "rules.ti.theta_min");
    if let Some(stripped) = p.strip_suffix(".power") {
        p = format!("{stripped}.power_w");
    }
    if let Some(rest) = p.strip_prefix("rules.ti.age_years") {
        p = format!("rules.ti.age{rest}");
    }
    p
}
