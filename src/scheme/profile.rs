//! The road cross-section: strips from the first strip's outer edge (y = 0) across (+y).
//!
//! Conventions: see `crate::calc::frame` (x along the road in the observers' viewing
//! direction, y across, z up, y = 0 at the first strip's outer edge).

use crate::surface::Surface;

/// What a strip of the cross-section is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StripKind {
    Carriageway,
    Footway,
    CycleTrack,
    Median,
    Verge,
    ParkingLane,
}

impl StripKind {
    /// Name used in reports and error messages.
    pub fn name(self) -> &'static str {
        match self {
            StripKind::Carriageway => "carriageway",
            StripKind::Footway => "footway",
            StripKind::CycleTrack => "cycle track",
            StripKind::Median => "median",
            StripKind::Verge => "verge",
            StripKind::ParkingLane => "parking lane",
        }
    }
}

/// Direction of travel (and of view) along the road axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Towards +x.
    PosX,
    /// Towards −x.
    NegX,
}

impl Direction {
    /// +1 for +x, −1 for −x.
    #[inline]
    pub fn sign(self) -> f64 {
        match self {
            Direction::PosX => 1.0,
            Direction::NegX => -1.0,
        }
    }
}

/// Traffic directions of a carriageway.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Traffic {
    /// All lanes one way.
    OneWay(Direction),
    /// Two-way carriageway. With right-hand traffic (x forward, y to the left) the lanes of the
    /// lower-y half run +x and the upper half −x [L: convention of this engine, report it].
    #[default]
    TwoWay,
    /// One direction per lane, lane 0 at the lowest y.
    PerLane(Vec<Direction>),
}

impl Traffic {
    /// Direction of lane `j` of `lanes`.
    pub fn lane_direction(&self, j: usize, lanes: usize) -> Direction {
        match self {
            Traffic::OneWay(d) => *d,
            Traffic::TwoWay => {
                if 2 * j < lanes {
                    Direction::PosX
                } else {
                    Direction::NegX
                }
            }
            Traffic::PerLane(v) => v.get(j).copied().unwrap_or(Direction::PosX),
        }
    }
}

/// Surface of a strip: resolved (an r-table or a Lambertian surface) or only named — a named
/// surface is resolved by the resolver passed to [`crate::scheme::Scheme::new_with`].
#[derive(Debug, Clone, PartialEq)]
pub enum SurfaceRef {
    /// No surface (only illuminance is calculated on this strip).
    None,
    /// A surface already resolved by the caller, with the name to report.
    Resolved { name: String, surface: Surface },
    /// A surface known by name only (e.g. "R3").
    Named(String),
}

/// One strip of the cross-section as the user gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct StripSpec {
    pub id: String,
    pub kind: StripKind,
    /// Width, m.
    pub width_m: f64,
    /// Number of lanes (carriageways; ignored elsewhere but must be ≥ 1 for carriageways).
    pub lanes: usize,
    pub traffic: Traffic,
    pub surface: SurfaceRef,
    /// Measured / declared Q0 (sr⁻¹) to scale a standard table: r_used = r × Q0 / Q0_nominal
    /// (STANDARDS.md §8.1).
    pub q0: Option<f64>,
    /// Lighting class (used by compliance, passed through).
    pub class: Option<String>,
}

impl StripSpec {
    /// A carriageway with `lanes` equal lanes, two-way, surface by name.
    pub fn carriageway(id: &str, width_m: f64, lanes: usize, surface: &str) -> Self {
        Self {
            id: id.into(),
            kind: StripKind::Carriageway,
            width_m,
            lanes,
            traffic: Traffic::TwoWay,
            surface: SurfaceRef::Named(surface.into()),
            q0: None,
            class: None,
        }
    }
    /// A carriageway with a resolved surface.
    pub fn carriageway_with(id: &str, width_m: f64, lanes: usize, name: &str, s: Surface) -> Self {
        Self {
            surface: SurfaceRef::Resolved {
                name: name.into(),
                surface: s,
            },
            ..Self::carriageway(id, width_m, lanes, name)
        }
    }
    /// Any other strip (no lanes, no surface).
    pub fn other(id: &str, kind: StripKind, width_m: f64) -> Self {
        Self {
            id: id.into(),
            kind,
            width_m,
            lanes: 0,
            traffic: Traffic::TwoWay,
            surface: SurfaceRef::None,
            q0: None,
            class: None,
        }
    }
}

/// A validated strip with its position across the road.
#[derive(Debug, Clone, PartialEq)]
pub struct Strip {
    pub id: String,
    pub kind: StripKind,
    /// Edge at the lower y, m.
    pub y0: f64,
    /// Edge at the higher y, m.
    pub y1: f64,
    pub lanes: usize,
    pub traffic: Traffic,
    /// Surface name (for the report) and the surface used (already scaled to Q0).
    pub surface: Option<(String, Surface)>,
    pub class: Option<String>,
}

impl Strip {
    /// Width, m.
    pub fn width(&self) -> f64 {
        self.y1 - self.y0
    }
    /// Lane width, m (carriageways).
    pub fn lane_width(&self) -> f64 {
        self.width() / self.lanes.max(1) as f64
    }
    /// y of the centre of lane `j`, m.
    pub fn lane_centre(&self, j: usize) -> f64 {
        self.y0 + (j as f64 + 0.5) * self.lane_width()
    }
    /// Whether `y` lies on this strip (lower edge inclusive).
    pub fn contains(&self, y: f64) -> bool {
        y >= self.y0 && y <= self.y1
    }
}
