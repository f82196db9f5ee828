//! Luminaire rows, their orientation, and the usual arrangements that expand to rows.

use std::sync::Arc;

use crate::photometry::Photometry;

/// Which side of the road a luminaire faces (the side its street side points to).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Facing +y.
    PosY,
    /// Facing −y.
    NegY,
}

/// How a luminaire is turned about the vertical (STANDARDS.md §1.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientation {
    /// Explicit rotation ψ, degrees: the angle of the photometric C0 direction from +x,
    /// counter-clockwise seen from above.
    Rotation(f64),
    /// The luminaire's street side ([`RowSpec::street_side_c_deg`]) faces `side`.
    Facing { side: Side },
}

/// One row of identical luminaires at x = x_offset + k·spacing.
#[derive(Debug, Clone)]
pub struct RowSpec {
    pub photometry: Arc<Photometry>,
    /// Light-centre position across the road, m.
    pub y_m: f64,
    /// Position along the road of luminaire k = 0, m.
    pub x_offset_m: f64,
    /// Spacing along the road, m.
    pub spacing_m: f64,
    /// Light-centre height above the road, m.
    pub height_m: f64,
    /// Tilt in application, degrees, about the horizontal axis at C = c_street − 90°;
    /// positive raises the street side (STANDARDS.md §1.2, docs/FRAME.md).
    pub tilt_deg: f64,
    /// Tilt during measurement, degrees; None = the photometry's `meta.tilt_during_measurement_deg`.
    pub tilt_during_measurement_deg: Option<f64>,
    pub orientation: Orientation,
    /// C angle of the street side in the photometry's own frame, degrees; None = the default
    /// for the file format: 90° for EULUMDAT and analytic data, detected from the throw
    /// direction for IES (STANDARDS.md §1.2). Tilt and roll turn about axes tied to it, with
    /// `facing` and with an explicit rotation alike.
    pub street_side_c_deg: Option<f64>,
    /// Roll, degrees, right-handed about the street-side axis after the tilt; positive raises
    /// the C = c_street + 90° side (docs/FRAME.md). Default 0.
    pub roll_deg: f64,
    /// Flux factor f_Φ (dimming / lumen package), ≥ 0.
    pub flux_factor: f64,
    /// Maintenance factor MF, 0 < MF ≤ 1.
    pub maintenance_factor: f64,
    /// System power per luminaire, W.
    pub power_w: f64,
    /// Optional finite extent: only luminaires k_first..=k_last exist (None = the row runs on
    /// indefinitely, the standard's straight-road assumption).
    pub k_range: Option<(i64, i64)>,
}

impl RowSpec {
    /// A row with the common defaults: no offset, no tilt, f_Φ = 1, MF = 1, facing +y.
    pub fn new(photometry: Arc<Photometry>, y_m: f64, spacing_m: f64, height_m: f64) -> Self {
        Self {
            photometry,
            y_m,
            x_offset_m: 0.0,
            spacing_m,
            height_m,
            tilt_deg: 0.0,
            tilt_during_measurement_deg: None,
            orientation: Orientation::Facing { side: Side::PosY },
            street_side_c_deg: None,
            roll_deg: 0.0,
            flux_factor: 1.0,
            maintenance_factor: 1.0,
            power_w: 0.0,
            k_range: None,
        }
    }
}

/// Arrangement codes (EN 13201-3 Annex A, STANDARDS.md §9) and the twin-central variants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArrangementKind {
    /// One row at the lower-y kerb, facing +y.
    SingleLeft,
    /// One row at the higher-y kerb, facing −y.
    SingleRight,
    /// Rows at both kerbs, same x.
    Opposite,
    /// Rows at both kerbs, the higher-y row shifted by half a spacing.
    Staggered,
    /// Two arms on a pole line in the median (between two carriageways).
    TwinCentral,
    /// Twin central plus a row at each outer kerb.
    TwinCentralOpposite,
}

/// A convenience arrangement that expands to rows. Kerbs are the edges of the carriageway(s)
/// named by id.
#[derive(Debug, Clone)]
pub struct Arrangement {
    pub kind: ArrangementKind,
    /// Carriageway id for single/opposite/staggered; the lower-y carriageway for twin central.
    pub carriageway: String,
    /// Higher-y carriageway for the twin-central kinds.
    pub second_carriageway: Option<String>,
    /// Template for every row (y, x_offset and orientation are set by the expansion).
    pub row: RowSpec,
    /// Overhang, m: horizontal distance of the light centre beyond the kerb, towards the
    /// carriageway (negative = behind the kerb) (PEERS.md §4: arm reach minus pole-to-kerb).
    pub overhang_m: f64,
    /// Setback, m: pole-to-kerb distance (reported; with the overhang it gives the arm reach).
    pub setback_m: f64,
    /// Twin central: arm reach from the pole line, m (pole line = median centre unless
    /// `pole_y_m` is given).
    pub arm_m: f64,
    pub pole_y_m: Option<f64>,
}

/// The street-side C angle for a photometry by default (STANDARDS.md §1.2), from
/// [`Photometry::default_street_side_c`]: EULUMDAT and analytic 90°; IES from the throw
/// direction (flux-weighted azimuth at γ 50–75°, snapped to the luminaire's axes). Returns the
/// angle and a warning when the choice is ambiguous.
pub fn default_street_side_c(p: &Photometry) -> (f64, Option<String>) {
    let (c, ambiguous) = p.default_street_side_c();
    let warning = ambiguous.then(|| {
        let (throw, strength) = crate::photometry::derive::throw_direction(&p.table);
        format!(
            "street side of the {:?} photometry \"{}\" is ambiguous (throw direction {}, strength {:.2}); C = {c}° assumed — set street_side_c to override",
            p.format,
            p.meta.luminaire,
            throw.map(|t| format!("C = {t:.1}°")).unwrap_or_else(|| "none".into()),
            strength
        )
    });
    (c, warning)
}

/// Rotation ψ (degrees) that turns the street side `c_street` towards `side`:
/// the world azimuth of photometric angle C is ψ + C, and +y is azimuth 90°, −y 270°.
pub fn rotation_for(side: Side, c_street: f64) -> f64 {
    let target = match side {
        Side::PosY => 90.0,
        Side::NegY => 270.0,
    };
    (target - c_street).rem_euclid(360.0)
}
