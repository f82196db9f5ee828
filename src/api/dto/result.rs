//! The evaluation result as JSON: one entry per strip (`areas`), luminance for carriageways,
//! illuminance for every strip, compliance where a class is given, and the conventions used.

use serde::Serialize;
use utoipa::ToSchema;

use crate::calc::{self, Evaluation, Grid};
use crate::scheme::{Direction, StripKind};

/// A grid of point values: `values[i][j]` is the value at (`x[i]`, `y[j]`).
#[derive(Debug, Clone, Serialize, ToSchema)]
#[schema(example = json!({"x": [1.5, 4.5], "y": [0.58, 1.75, 2.92], "values": [[0.41, 0.44, 0.39], [0.37, 0.40, 0.36]]}))]
pub struct GridDto {
    /// Positions along the road, m.
    pub x: Vec<f64>,
    /// Positions across the road, m.
    pub y: Vec<f64>,
    /// Values (cd/m² for luminance, lx for illuminance); `values[i][j]` at (x[i], y[j]).
    #[schema(value_type = Vec<Vec<f64>>)]
    pub values: GridValues,
}

/// The values of a grid kept as the engine's one flat x-major vector and written as one JSON
/// array per x (`values[i][j]`) straight from it: no vector per row is built.
#[derive(Debug, Clone, PartialEq)]
pub struct GridValues {
    flat: Vec<f64>,
    ny: usize,
}

impl GridValues {
    /// The values at x[i], for every y.
    pub fn rows(&self) -> impl Iterator<Item = &[f64]> + '_ {
        self.flat.chunks(self.ny.max(1))
    }
}

impl Serialize for GridValues {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let n = self.flat.len().checked_div(self.ny).unwrap_or(0);
        let mut seq = s.serialize_seq(Some(n))?;
        for row in self.rows().take(n) {
            seq.serialize_element(row)?;
        }
        seq.end()
    }
}

impl From<&Grid> for GridDto {
    fn from(g: &Grid) -> Self {
        GridDto {
            x: g.x.to_vec(),
            y: g.y.to_vec(),
            values: GridValues {
                flat: g.values.clone(),
                ny: g.y.len(),
            },
        }
    }
}

/// Luminance results of one observer.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ObserverResultDto {
    /// Eye position [x, y, z], m.
    pub position: [f64; 3],
    /// Viewing direction, `+x` or `-x`.
    pub direction: String,
    /// Lane (0 = lowest y) the observer stands in.
    pub lane: Option<usize>,
    /// Average luminance L̄, cd/m² (maintained).
    pub lav: f64,
    /// Minimum and maximum luminance, cd/m².
    pub lmin: f64,
    pub lmax: f64,
    /// Overall uniformity Uo = L_min / L̄.
    pub uo: f64,
    /// Longitudinal uniformity Ul along the centre line of the observer's lane.
    pub ul: Option<f64>,
    /// Threshold increment fTI, % (worst position of the moving observer).
    pub ti: Option<f64>,
    /// Veiling luminance L_v at the worst TI position, cd/m².
    pub lv: Option<f64>,
    /// Average luminance with MF = 1 (initial), cd/m².
    pub lav_initial: f64,
    /// Every position of the moving TI observer in this observer's lane (EN 13201-3; first
    /// position 2.75·(H − 1.5) m before the field, steps of D), with L_v, fTI and the
    /// luminaires the screen hid; absent when TI is not calculated or `include` leaves them out.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ti_positions: Option<Vec<TiPositionDto>>,
    /// Luminance grid, cd/m² (maintained; omitted with `include_grids: false` or when
    /// `include` does not name `grids`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid: Option<GridDto>,
}

/// One position of the moving TI observer (STANDARDS.md §4.6).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TiPositionDto {
    /// Eye position [x, y, z], m.
    pub eye: [f64; 3],
    /// Veiling luminance L_v at this position, cd/m² (TI state: initial by default).
    pub lv: f64,
    /// fTI at this position, %; null when undefined (L̄ = 0 with L_v > 0).
    pub ti: Option<f64>,
    /// Luminaires counted: ahead, within the distance limit, not screened, θ in range.
    pub counted: usize,
    /// Luminaires ahead within the distance limit hidden by the screening angle.
    pub screened: Vec<ScreenedLuminaireDto>,
}

/// A luminaire hidden from the TI observer by the screen.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ScreenedLuminaireDto {
    /// Index of the row in `rows` (after expanding arrangements) and of the luminaire within it.
    pub row: usize,
    pub k: i64,
    /// Light-centre position along and across the road, m.
    pub x: f64,
    pub y: f64,
}

/// EIR at one edge of a carriageway.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct EirEdgeDto {
    /// y of the edge, m.
    pub edge_y: f64,
    /// Width of the strips used on each side, m.
    pub width: f64,
    /// Average horizontal illuminance just outside and just inside the edge, lx.
    pub e_outside: f64,
    pub e_inside: f64,
    /// Edge illuminance ratio E_outside / E_inside.
    pub eir: f64,
    /// The strip beyond this edge, and its class.
    pub adjacent_strip: Option<String>,
    pub adjacent_class: Option<String>,
}

/// Luminance results of a carriageway (worst over its observers).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct LuminanceDto {
    /// Lowest average luminance L̄ over the observers, cd/m² (maintained).
    pub lav: f64,
    /// Lowest overall uniformity Uo.
    pub uo: f64,
    /// Lowest longitudinal uniformity Ul.
    pub ul: Option<f64>,
    /// Highest threshold increment fTI, %.
    pub ti: Option<f64>,
    /// Lowest edge illuminance ratio of the two edges.
    pub eir: f64,
    /// Surround ratio SR = (Ē_out,low + Ē_out,high) / (Ē_in,low + Ē_in,high).
    pub sr: f64,
    /// Both edges.
    pub eir_edges: Vec<EirEdgeDto>,
    /// Surface (r-table) used.
    pub surface: String,
    pub observers: Vec<ObserverResultDto>,
    /// Informative, not used for compliance: observers EN 13201-3 does not define (truck
    /// driver, cyclist, survey camera), set by eye height and distance, with r at each
    /// point's real α; only for tables with several α planes (docs/SURFACE-FIT.md).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub informative_observers: Vec<InformativeObserverDto>,
}

/// An informative observer's figures (worst over its lane observers, maintained).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct InformativeObserverDto {
    /// `truck driver`, `cyclist` or `survey camera`.
    pub name: String,
    /// Eye height, m, and distance before the field, m.
    pub eye_height: f64,
    pub distance: f64,
    /// Average luminance, cd/m², overall and longitudinal uniformity, at the real α.
    pub lav: f64,
    pub uo: f64,
    pub ul: Option<f64>,
    /// Range of the observation angle α over the field, degrees.
    pub alpha_min: f64,
    pub alpha_max: f64,
}

/// Illuminance results of a strip.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct IlluminanceDto {
    /// Average, minimum, maximum horizontal illuminance, lx (maintained).
    pub eav: f64,
    pub emin: f64,
    pub emax: f64,
    /// Uniformity E_min / Ē.
    pub uo: f64,
    /// Average and minimum hemispherical illuminance, lx.
    pub ehs_av: f64,
    pub ehs_min: f64,
    /// Minimum semicylindrical illuminance (both directions), lx.
    pub esc_min: f64,
    /// Minimum vertical illuminance (both directions), lx.
    pub ev_min: f64,
    /// Average horizontal illuminance with MF = 1 (initial), lx.
    pub eav_initial: f64,
    /// Horizontal illuminance grid, lx (maintained; omitted with `include_grids: false` or
    /// when `include` does not name `grids`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid: Option<GridDto>,
}

/// One criterion of a class checked against the computed value.
#[derive(Debug, Clone, Serialize, ToSchema)]
#[schema(example = json!({"metric": "Lav", "op": ">=", "required": 0.75, "value": 0.81, "unit": "cd/m²",
    "pass": true, "margin": 0.08, "worst_observer": 0, "counts": true, "confidence": "H", "note": ""}))]
pub struct CriterionDto {
    /// Quantity symbol (`Lav`, `Uo`, `Ul`, `TI`, `EIR`, `Eav`, `Emin`, `Uo_E` …).
    pub metric: String,
    /// `>=` or `<=`.
    pub op: String,
    /// Required value (unit of the quantity).
    pub required: f64,
    /// Computed value; absent when the evaluation does not give it (the criterion then fails).
    pub value: Option<f64>,
    /// Unit of the quantity.
    pub unit: String,
    pub pass: bool,
    /// Signed relative distance to the limit, positive on the good side.
    pub margin: Option<f64>,
    /// Observer (index in the carriageway's `observers`) that gave the worst value.
    pub worst_observer: Option<usize>,
    /// False for advisory criteria (they never fail the class).
    pub counts: bool,
    /// Confidence in the requirement value: `H` (checked), `M` or `L` (see STANDARDS).
    pub confidence: String,
    pub note: String,
}

/// Compliance of an area with its class.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ComplianceDto {
    /// Standard edition id (for example `en13201-2_2015`).
    pub standard: String,
    pub class: String,
    /// True when every counting criterion passes.
    pub pass: bool,
    /// False for classes whose performance the standard does not determine (P7, HS4).
    pub performance_determined: bool,
    pub criteria: Vec<CriterionDto>,
    /// Skipped criteria, relaxations, advisories that fired.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// RP-8 figures (RP-8 classes only), computed with the RP-8 moving observer.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rp8: Option<super::compliance::Rp8Dto>,
}

/// Results of one strip of the profile.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct AreaDto {
    pub id: String,
    /// Strip kind (`carriageway`, `footway` …).
    pub kind: String,
    pub class: Option<String>,
    /// Edges across the road, m.
    pub y0: f64,
    pub y1: f64,
    /// Carriageways with a surface.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub luminance: Option<LuminanceDto>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub illuminance: Option<IlluminanceDto>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compliance: Option<ComplianceDto>,
}

/// A luminaire row as used (after expanding arrangements and resolving orientation).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RowUsedDto {
    /// `rows[i]` or `arrangements[i]`.
    pub origin: String,
    /// Position across, m; offset, spacing and height, m.
    pub y: f64,
    pub x_offset: f64,
    pub spacing: f64,
    pub height: f64,
    /// Rotation ψ used, degrees: azimuth of the photometry's C0 from +x, counter-clockwise
    /// seen from above.
    pub rotation: f64,
    /// C of the luminaire's street side in the photometry's own frame, degrees (given, 90° for
    /// EULUMDAT, or detected for IES). Tilt and roll turn about axes tied to it.
    pub street_side_c: f64,
    /// Azimuth the street side points to (rotation + street_side_c), degrees from +x.
    pub street_side_azimuth: f64,
    /// Tilt applied to the intensity table, degrees (tilt in application − during
    /// measurement); positive raises the street side.
    pub tilt_applied: f64,
    /// Azimuth of the tilt axis (the horizontal axis at C = street_side_c − 90°), degrees from +x.
    pub tilt_axis_azimuth: f64,
    /// Roll about the street-side axis, degrees; positive raises the C = street_side_c + 90° side.
    pub roll: f64,
    pub flux_factor: f64,
    pub maintenance_factor: f64,
    pub power_w: f64,
    /// Photometry name.
    pub photometry: String,
}

/// The calculation field and grid actually used.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct FieldDto {
    /// Field start and length along the road, m.
    pub x0: f64,
    pub length: f64,
    /// Longitudinal points N and their spacing D, m.
    pub n: usize,
    pub d: f64,
    /// TI observer step, m, and number of positions.
    pub ti_step: f64,
    pub ti_positions: usize,
}

/// Conventions, rules and interpolation used — enough to reproduce the numbers.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ConventionsDto {
    /// Coordinate frame and angle conventions.
    pub frame: String,
    /// Units of every quantity.
    pub units: String,
    pub field: FieldDto,
    /// r-table and I-table interpolation and behaviour beyond the tables.
    pub r_table_interpolation: String,
    pub r_table_beyond: String,
    pub i_table_interpolation: String,
    pub i_table_beyond: String,
    /// Every rule value used (EN 13201-3 defaults unless overridden).
    #[schema(value_type = Object)]
    pub rules: RulesUsedDto,
}

/// Every rule value used, with the request's field names (`rules` of a scheme), written in
/// the alphabetical order of its names (the order this object had as a JSON map).
#[derive(Debug, Clone, Serialize)]
pub struct RulesUsedDto {
    d: Option<f64>,
    d_max: f64,
    eir_max_width: f64,
    eye_height: f64,
    field_length: Option<f64>,
    illuminance_d_max: f64,
    illuminance_min_points: usize,
    illuminance_points_across: Option<usize>,
    illuminance_window: f64,
    n: Option<usize>,
    n_default: usize,
    n_threshold: f64,
    observer_distance: f64,
    points_per_lane: usize,
    reference_row: usize,
    ti: TiRulesUsedDto,
    two_way_observers: String,
    undefined_cells: String,
    vertical_plane_height: f64,
    window_beyond: f64,
    window_lateral: Option<f64>,
    window_towards: f64,
}

/// The TI rules used (`rules.ti`), names in alphabetical order.
#[derive(Debug, Clone, Serialize)]
pub struct TiRulesUsedDto {
    age: f64,
    enabled: bool,
    first_position_factor: f64,
    max_distance: f64,
    positions: Option<usize>,
    screen_angle: f64,
    screening: String,
    sight_down: f64,
    state: String,
    step: Option<f64>,
    theta_max: f64,
    theta_min: f64,
}

impl From<&crate::scheme::Rules> for RulesUsedDto {
    fn from(r: &crate::scheme::Rules) -> Self {
        let t = &r.ti;
        RulesUsedDto {
            d: r.d_m,
            d_max: r.d_max_m,
            eir_max_width: r.eir_max_width_m,
            eye_height: r.eye_height_m,
            field_length: r.field_length_m,
            illuminance_d_max: r.illum_d_max_m,
            illuminance_min_points: r.illum_n_min,
            illuminance_points_across: r.illum_points_across,
            illuminance_window: r.illum_window_h,
            n: r.n,
            n_default: r.n_default,
            n_threshold: r.n_threshold_m,
            observer_distance: r.observer_distance_m,
            points_per_lane: r.points_per_lane,
            reference_row: r.reference_row,
            ti: TiRulesUsedDto {
                age: t.age_years,
                enabled: t.enabled,
                first_position_factor: t.first_position_factor,
                max_distance: t.max_distance_m,
                positions: t.positions,
                screen_angle: t.screen_angle_deg,
                screening: format!("{:?}", t.screening),
                sight_down: t.sight_down_deg,
                state: format!("{:?}", t.state),
                step: t.step_m,
                theta_max: t.theta_max_deg,
                theta_min: t.theta_min_deg,
            },
            two_way_observers: format!("{:?}", r.two_way_observers),
            undefined_cells: format!("{:?}", r.undefined_cells),
            vertical_plane_height: r.vertical_plane_height_m,
            window_beyond: r.window_beyond_h,
            window_lateral: r.window_lateral_h,
            window_towards: r.window_towards_h,
        }
    }
}

/// Result of one evaluation.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct EvaluationResult {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// One entry per strip of the profile, in profile order.
    pub areas: Vec<AreaDto>,
    pub rows: Vec<RowUsedDto>,
    pub conventions: ConventionsDto,
    /// EN 13201-5 energy indicators of the installation (absent when they cannot be formed,
    /// e.g. no lit area; the reason is then in `warnings`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy: Option<super::compliance::EnergyDto>,
    /// Non-fatal remarks (ambiguous street side …).
    pub warnings: Vec<String>,
}

impl GridDto {
    /// Numbers in the grid (coordinates and values).
    fn numbers(&self) -> usize {
        self.x.len() + self.y.len() + self.values.flat.len()
    }
}

impl EvaluationResult {
    /// About the length of this result's compact JSON, bytes: the capacity of the buffer it
    /// is written into, so that the buffer is not grown (and copied) several times. The
    /// figures and texts take a few kB; a number of a grid at most ~24 bytes, a TI position
    /// ~200 bytes.
    pub fn json_size_hint(&self) -> usize {
        let mut numbers = 0usize;
        let mut positions = 0usize;
        for a in &self.areas {
            if let Some(g) = a.illuminance.as_ref().and_then(|i| i.grid.as_ref()) {
                numbers += g.numbers();
            }
            for o in a.luminance.iter().flat_map(|l| &l.observers) {
                numbers += o.grid.as_ref().map_or(0, GridDto::numbers);
                positions += o.ti_positions.as_ref().map_or(0, Vec::len);
            }
        }
        8192 + 2048 * self.areas.len() + 24 * numbers + 200 * positions
    }
}

pub fn kind_name(k: StripKind) -> &'static str {
    match k {
        StripKind::Carriageway => "carriageway",
        StripKind::Footway => "footway",
        StripKind::CycleTrack => "cycle_track",
        StripKind::Median => "median",
        StripKind::Verge => "verge",
        StripKind::ParkingLane => "parking_lane",
    }
}

fn dir_name(d: Direction) -> &'static str {
    match d {
        Direction::PosX => "+x",
        Direction::NegX => "-x",
    }
}

/// Builds the result (without compliance, which the caller adds): an area per strip with
/// the luminance of each carriageway and the illuminance of each strip, the rows used and the
/// conventions. `include_grids` / `include_ti_positions` leave those arrays out when false.
pub fn from_evaluation(
    name: Option<String>,
    scheme: &crate::scheme::Scheme,
    ev: &Evaluation,
    (include_grids, include_ti_positions): (bool, bool),
) -> EvaluationResult {
    let mut areas: Vec<AreaDto> = scheme.strips.iter().map(area_of).collect();
    let informative = crate::calc::informative::informative_observers(scheme, ev);
    for (ci, c) in ev.carriageways.iter().enumerate() {
        let informative_observers = informative
            .iter()
            .filter(|(k, _)| *k == ci)
            .flat_map(|(_, v)| v)
            .map(informative_observer_of)
            .collect();
        let observers = c
            .observers
            .iter()
            .map(|o| observer_of(o, include_grids, include_ti_positions))
            .collect();
        if let Some(a) = areas.get_mut(c.strip) {
            a.luminance = Some(luminance_of(c, observers, informative_observers));
        }
    }
    for s in &ev.strips {
        if let Some(a) = areas.get_mut(s.strip) {
            a.illuminance = Some(illuminance_of(s, include_grids));
        }
    }
    EvaluationResult {
        name,
        areas,
        rows: ev.rows.iter().map(row_of).collect(),
        conventions: conventions_of(ev),
        energy: None,
        warnings: ev.warnings.clone(),
    }
}

/// A strip's area, before its luminance, illuminance and compliance are filled in.
fn area_of(s: &crate::scheme::Strip) -> AreaDto {
    AreaDto {
        id: s.id.clone(),
        kind: kind_name(s.kind).into(),
        class: s.class.clone(),
        y0: s.y0,
        y1: s.y1,
        luminance: None,
        illuminance: None,
        compliance: None,
    }
}

fn informative_observer_of(
    o: &crate::calc::informative::InformativeObserver,
) -> InformativeObserverDto {
    InformativeObserverDto {
        name: o.profile.name.into(),
        eye_height: o.profile.eye_height_m,
        distance: o.profile.distance_m,
        lav: o.lav,
        uo: o.uo,
        ul: o.ul,
        alpha_min: o.alpha_min_deg,
        alpha_max: o.alpha_max_deg,
    }
}

fn observer_of(
    o: &calc::ObserverResult,
    include_grids: bool,
    include_ti_positions: bool,
) -> ObserverResultDto {
    ObserverResultDto {
        position: [o.observer.x, o.observer.y, o.observer.z],
        direction: dir_name(o.observer.direction).into(),
        lane: o.observer.lane,
        lav: o.metrics.lav,
        lmin: o.metrics.lmin,
        lmax: o.metrics.lmax,
        uo: o.metrics.uo,
        ul: o.metrics.ul,
        ti: o.ti.as_ref().and_then(|t| t.ti),
        lv: o.ti.as_ref().map(|t| t.lv),
        lav_initial: o.metrics_initial.lav,
        ti_positions: o
            .ti
            .as_ref()
            .filter(|_| include_ti_positions)
            .map(|t| t.positions.iter().map(ti_position_of).collect()),
        grid: include_grids.then(|| GridDto::from(&o.grid)),
    }
}

fn ti_position_of(p: &calc::TiPosition) -> TiPositionDto {
    TiPositionDto {
        eye: [p.x, p.y, p.z],
        lv: p.lv,
        ti: p.ti,
        counted: p.counted,
        screened: p
            .screened
            .iter()
            .map(|l| ScreenedLuminaireDto {
                row: l.row,
                k: l.k,
                x: l.x,
                y: l.y,
            })
            .collect(),
    }
}

fn eir_edge_of(e: &calc::EirEdge) -> EirEdgeDto {
    EirEdgeDto {
        edge_y: e.edge_y,
        width: e.width_m,
        e_outside: e.e_outside,
        e_inside: e.e_inside,
        eir: e.eir,
        adjacent_strip: e.adjacent_strip.clone(),
        adjacent_class: e.adjacent_class.clone(),
    }
}

/// A carriageway's luminance figures: the worst over its observers, EIR and SR, and each
/// observer's own.
fn luminance_of(
    c: &calc::CarriagewayResult,
    observers: Vec<ObserverResultDto>,
    informative_observers: Vec<InformativeObserverDto>,
) -> LuminanceDto {
    LuminanceDto {
        lav: c.worst.lav,
        uo: c.worst.uo,
        ul: c.worst.ul,
        ti: c.worst.ti,
        eir: c.eir.low_y.eir.min(c.eir.high_y.eir),
        sr: c.eir.sr,
        eir_edges: vec![eir_edge_of(&c.eir.low_y), eir_edge_of(&c.eir.high_y)],
        surface: c.surface.clone(),
        observers,
        informative_observers,
    }
}

fn illuminance_of(s: &calc::StripIlluminance, include_grids: bool) -> IlluminanceDto {
    let m = &s.metrics;
    IlluminanceDto {
        eav: m.eav,
        emin: m.emin,
        emax: m.emax,
        uo: m.uo,
        ehs_av: m.ehs_av,
        ehs_min: m.ehs_min,
        esc_min: m.esc_min,
        ev_min: m.ev_min,
        eav_initial: s.metrics_initial.eav,
        grid: include_grids.then(|| GridDto::from(&s.grids.eh)),
    }
}

fn row_of(r: &calc::RowUsed) -> RowUsedDto {
    RowUsedDto {
        origin: r.origin.clone(),
        y: r.y_m,
        x_offset: r.x_offset_m,
        spacing: r.spacing_m,
        height: r.height_m,
        rotation: r.rotation_deg,
        street_side_c: r.street_side_c_deg,
        street_side_azimuth: r.street_side_azimuth_deg,
        tilt_applied: r.tilt_delta_deg,
        tilt_axis_azimuth: r.tilt_axis_azimuth_deg,
        roll: r.roll_deg,
        flux_factor: r.flux_factor,
        maintenance_factor: r.maintenance_factor,
        power_w: r.power_w,
        photometry: r.photometry.clone(),
    }
}

/// The conventions and rules the evaluation used.
fn conventions_of(ev: &Evaluation) -> ConventionsDto {
    let r = &ev.rules;
    ConventionsDto {
        frame: ev.conventions.to_string(),
        units: "lengths m, angles degrees, intensity cd, illuminance lx, luminance cd/m², TI %, power W".into(),
        field: FieldDto {
            x0: r.field_x0,
            length: r.field_length_m,
            n: r.n,
            d: r.d_m,
            ti_step: r.ti_step_m,
            ti_positions: r.ti_positions,
        },
        r_table_interpolation: format!("{:?}", r.rules.interpolation).to_lowercase(),
        r_table_beyond: r.r_table_beyond.to_string(),
        i_table_interpolation: r.i_table_interpolation.to_string(),
        i_table_beyond: r.i_table_beyond.to_string(),
        rules: RulesUsedDto::from(&r.rules),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `rules` object as it was first written: a JSON map (keys in alphabetical order).
    fn rules_json(r: &crate::scheme::Rules) -> serde_json::Value {
        let t = &r.ti;
        serde_json::json!({
            "n": r.n, "d": r.d_m, "n_default": r.n_default, "n_threshold": r.n_threshold_m,
            "d_max": r.d_max_m, "field_length": r.field_length_m, "reference_row": r.reference_row,
            "points_per_lane": r.points_per_lane,
            "illuminance_points_across": r.illum_points_across,
            "illuminance_min_points": r.illum_n_min, "illuminance_d_max": r.illum_d_max_m,
            "observer_distance": r.observer_distance_m, "eye_height": r.eye_height_m,
            "two_way_observers": format!("{:?}", r.two_way_observers),
            "window_towards": r.window_towards_h, "window_beyond": r.window_beyond_h,
            "window_lateral": r.window_lateral_h, "illuminance_window": r.illum_window_h,
            "vertical_plane_height": r.vertical_plane_height_m, "eir_max_width": r.eir_max_width_m,
            "undefined_cells": format!("{:?}", r.undefined_cells),
            "ti": {
                "enabled": t.enabled, "age": t.age_years,
                "first_position_factor": t.first_position_factor, "step": t.step_m,
                "positions": t.positions, "screen_angle": t.screen_angle_deg,
                "screening": format!("{:?}", t.screening), "sight_down": t.sight_down_deg,
                "theta_min": t.theta_min_deg, "theta_max": t.theta_max_deg,
                "max_distance": t.max_distance_m, "state": format!("{:?}", t.state),
            }
        })
    }

    #[test]
    fn rules_used_write_the_same_json_as_the_map() {
        let mut set = crate::scheme::Rules {
            n: Some(12),
            d_m: Some(2.5),
            field_length_m: Some(60.0),
            illum_points_across: Some(4),
            window_lateral_h: Some(3.0),
            ..Default::default()
        };
        set.ti.step_m = Some(1.25);
        set.ti.positions = Some(7);
        for r in [crate::scheme::Rules::default(), set] {
            let typed = serde_json::to_string(&RulesUsedDto::from(&r)).unwrap();
            assert_eq!(typed, serde_json::to_string(&rules_json(&r)).unwrap());
        }
    }
}
