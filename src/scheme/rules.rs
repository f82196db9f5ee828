//! Calculation rules of EN 13201-3 / CIE 140 as parameters. Every rule tagged [M]/[L] in
//! STANDARDS.md is a field here with its documented default; the whole struct is reported in
//! every evaluation.

use crate::surface::{RInterpolation, UndefinedCells};

/// State of the installation used for a quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// MF = 1 (flux factor still applied).
    Initial,
    /// × MF × flux factor.
    Maintained,
}

/// Where the observers of a two-way single carriageway stand (STANDARDS.md §4.5) [M].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TwoWayObservers {
    /// All observers at the same end looking +x (default).
    SameEnd,
    /// Each lane's observer on the side its traffic comes from, looking along its lane.
    FromTrafficSide,
}

/// TI screening criterion (STANDARDS.md §4.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Screening {
    /// Exclude luminaire k if (H_k − eye) > tan(screen)·(x_k − x_eye): a transverse plane
    /// through the eye; lateral offset does not enter (default) [M/H].
    TransversePlane,
    /// Exclude if the true elevation angle of the luminaire exceeds the screen angle (RLPY).
    TrueElevation,
}

/// An observer placed by the user.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverSpec {
    /// Eye position, m.
    pub x: f64,
    pub y: f64,
    /// Eye height above the road, m.
    pub z: f64,
    pub direction: crate::scheme::Direction,
}

/// TI rule values (STANDARDS.md §4.6, §5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiRules {
    /// Whether TI is calculated at all.
    pub enabled: bool,
    /// Observer age, years; age factor 9.86·(1 + (A/66.4)⁴) [H, default 23].
    pub age_years: f64,
    /// First observer position = factor·(H − eye) before the field start [H, 2.75].
    pub first_position_factor: f64,
    /// Step between observer positions, m; None = D of the luminance grid [M].
    pub step_m: Option<f64>,
    /// Number of positions; None = N of the luminance grid (one spacing) [M].
    pub positions: Option<usize>,
    /// Screening (car-roof) angle above horizontal, degrees [M/H, 20°].
    pub screen_angle_deg: f64,
    pub screening: Screening,
    /// Line of sight below horizontal, degrees [M, 1°].
    pub sight_down_deg: f64,
    /// θ range counted, degrees [H, 1.5°–60°].
    pub theta_min_deg: f64,
    pub theta_max_deg: f64,
    /// Luminaires counted up to this distance ahead of the eye, m [H, 500 m].
    pub max_distance_m: f64,
    /// State of L_v and L̄ used for fTI [M, initial].
    pub state: State,
}

impl Default for TiRules {
    fn default() -> Self {
        Self {
            enabled: true,
            age_years: 23.0,
            first_position_factor: 2.75,
            step_m: None,
            positions: None,
            screen_angle_deg: 20.0,
            screening: Screening::TransversePlane,
            sight_down_deg: 1.0,
            theta_min_deg: 1.5,
            theta_max_deg: 60.0,
            max_distance_m: 500.0,
            state: State::Initial,
        }
    }
}

/// All rule values with their defaults (STANDARDS.md §3–§5).
#[derive(Debug, Clone, PartialEq)]
pub struct Rules {
    /// Explicit number of longitudinal points N (luminance and illuminance grids).
    pub n: Option<usize>,
    /// Explicit longitudinal spacing D, m (N = ceil(field / D)). Ignored when `n` is set.
    pub d_m: Option<f64>,
    /// N = this when S ≤ `n_threshold_m` [H, 10 / 30 m].
    pub n_default: usize,
    pub n_threshold_m: f64,
    /// Beyond the threshold: smallest N with D ≤ this, m [H, 3 m].
    pub d_max_m: f64,
    /// Field length along the road, m; None = the spacing of the reference row [H].
    pub field_length_m: Option<f64>,
    /// Row whose luminaire k = 0 starts the field [H: first row].
    pub reference_row: usize,
    /// Luminance points across each lane [H, 3].
    pub points_per_lane: usize,
    /// Illuminance grid across a strip: n = max(n_min, ceil(W / d_max)) [M, 3 / 1.5 m].
    pub illum_n_min: usize,
    pub illum_d_max_m: f64,
    /// Explicit illuminance points across every strip.
    pub illum_points_across: Option<usize>,
    /// Observer distance before the field, m [H, 60 m]; eye height, m [H, 1.5 m].
    pub observer_distance_m: f64,
    pub eye_height_m: f64,
    /// Two-way observer placement [M, same end].
    pub two_way_observers: TwoWayObservers,
    /// Observers placed by the user instead of the lane-centre observers (per carriageway id).
    pub observers: Vec<(String, Vec<ObserverSpec>)>,
    /// Luminance window: luminaires from `towards`·H towards the observer to `beyond`·H beyond
    /// the point [M, 5H / 12H].
    pub window_towards_h: f64,
    pub window_beyond_h: f64,
    /// Optional lateral limit ±k·H for luminance (SALVI "5H/12H/5H") [M, none].
    pub window_lateral_h: Option<f64>,
    /// Illuminance window: horizontal distance ≤ k·H [M, 5H].
    pub illum_window_h: f64,
    /// Height of the plane for E_sc and E_v, m [M, 1.5 m].
    pub vertical_plane_height_m: f64,
    /// EIR strips: width = min(this, W / 2) [M, 5 m].
    pub eir_max_width_m: f64,
    pub ti: TiRules,
    /// r-table interpolation (reported; the look-up of `crate::surface` is bilinear) [H].
    pub interpolation: RInterpolation,
    /// Handling of "not defined" r cells (reported) [M, zero].
    pub undefined_cells: UndefinedCells,
}

impl Rules {
    /// Width of each of the four EIR strips of a carriageway `carriageway_width_m` wide:
    /// min(`eir_max_width_m`, W/2), m (STANDARDS.md §5).
    pub fn eir_width_m(&self, carriageway_width_m: f64) -> f64 {
        self.eir_max_width_m.min(carriageway_width_m / 2.0)
    }
}

impl Default for Rules {
    fn default() -> Self {
        Self {
            n: None,
            d_m: None,
            n_default: 10,
            n_threshold_m: 30.0,
            d_max_m: 3.0,
            field_length_m: None,
            reference_row: 0,
            points_per_lane: 3,
            illum_n_min: 3,
            illum_d_max_m: 1.5,
            illum_points_across: None,
            observer_distance_m: 60.0,
            eye_height_m: 1.5,
            two_way_observers: TwoWayObservers::SameEnd,
            observers: Vec::new(),
            window_towards_h: 5.0,
            window_beyond_h: 12.0,
            window_lateral_h: None,
            illum_window_h: 5.0,
            vertical_plane_height_m: 1.5,
            eir_max_width_m: 5.0,
            ti: TiRules::default(),
            interpolation: RInterpolation::Bilinear,
            undefined_cells: UndefinedCells::Zero,
        }
    }
}
