//! Informative observers that EN 13201-3 does not define (docs/SURFACE-FIT.md § Informative
//! observers): an eye height and a distance before the field instead of the EN observer's
//! 1.5 m and 60 m (STANDARDS.md §4.5), each lane's observer moved accordingly, and r taken at
//! each point's real observation angle α (linear between the table's α planes, clamped
//! outside: `RTable::r_alpha`), so that a surface measured at several α gives each observer
//! its own luminance. Computed apart from the EN figures, which they never change, and only
//! for carriageways whose table has more than one α plane.

use crate::calc::{Calculator, Evaluation, Grid, LuminanceMetrics, Observer};
use crate::scheme::{Direction, Scheme};
use crate::surface::Surface;

/// An observer set by eye height and distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverProfile {
    pub name: &'static str,
    /// Eye height above the road, m.
    pub eye_height_m: f64,
    /// Distance of the eye before the start of the field, m.
    pub distance_m: f64,
}

/// The informative observers: a truck driver (eye 2.5 m, the EN distance), a cyclist (eye
/// 1.4 m, 20 m before the field: a cyclist looks at the road just ahead; EMPIR SURFACE's 5°
/// reference angle for cyclists is of this order) and a survey camera (a vehicle-mounted
/// luminance camera, 2.0 m, the EN distance). Assumed values, not from a standard.
pub const PROFILES: [ObserverProfile; 3] = [
    ObserverProfile {
        name: "truck driver",
        eye_height_m: 2.5,
        distance_m: 60.0,
    },
    ObserverProfile {
        name: "cyclist",
        eye_height_m: 1.4,
        distance_m: 20.0,
    },
    ObserverProfile {
        name: "survey camera",
        eye_height_m: 2.0,
        distance_m: 60.0,
    },
];

/// One profile's figures on one carriageway: the worst over its lane observers, as for EN.
#[derive(Debug, Clone, PartialEq)]
pub struct InformativeObserver {
    pub profile: ObserverProfile,
    pub lav: f64,
    pub uo: f64,
    pub ul: Option<f64>,
    /// Range of the real α over the field's points, degrees.
    pub alpha_min_deg: f64,
    pub alpha_max_deg: f64,
}

/// The informative observers of every carriageway with a multi-α table: (index into
/// `ev.carriageways`, its profiles' figures).
pub fn informative_observers(
    scheme: &Scheme,
    ev: &Evaluation,
) -> Vec<(usize, Vec<InformativeObserver>)> {
    let calc = Calculator::new(scheme);
    let field = scheme.field;
    let ppl = scheme.rules.points_per_lane;
    let mut out = Vec::new();
    for (c, cw) in ev.carriageways.iter().enumerate() {
        let Some((_, surface)) = &scheme.strips[cw.strip].surface else {
            continue;
        };
        if !matches!(surface, Surface::Table(t) if t.planes().len() > 1) {
            continue;
        }
        let mut per = Vec::new();
        for p in PROFILES {
            let mut worst: Option<InformativeObserver> = None;
            let (mut amin, mut amax) = (f64::INFINITY, f64::NEG_INFINITY);
            for o in &cw.observers {
                let (start, sign) = match o.observer.direction {
                    Direction::PosX => (field.x0, 1.0),
                    Direction::NegX => (field.x1(), -1.0),
                };
                let obs = Observer {
                    x: start - sign * p.distance_m,
                    z: p.eye_height_m,
                    ..o.observer
                };
                let g = &o.grid;
                let mut values = Vec::with_capacity(g.values.len());
                for &x in g.x.iter() {
                    for &y in g.y.iter() {
                        let d = (x - obs.x).hypot(y - obs.y);
                        let alpha = obs.z.atan2(d).to_degrees();
                        amin = amin.min(alpha);
                        amax = amax.max(alpha);
                        values.push(calc.luminance_at_alpha(surface, x, y, &obs, alpha)[1]);
                    }
                }
                let grid = Grid {
                    x: g.x.clone(),
                    y: g.y.clone(),
                    values,
                };
                let m = LuminanceMetrics::of(&grid, obs.lane.map(|j| j * ppl + ppl / 2));
                let w = worst.get_or_insert(InformativeObserver {
                    profile: p,
                    lav: m.lav,
                    uo: m.uo,
                    ul: m.ul,
                    alpha_min_deg: 0.0,
                    alpha_max_deg: 0.0,
                });
                w.lav = w.lav.min(m.lav);
                w.uo = w.uo.min(m.uo);
                w.ul = match (w.ul, m.ul) {
                    (Some(a), Some(b)) => Some(a.min(b)),
                    (a, b) => a.or(b),
                };
            }
            if let Some(mut w) = worst {
                w.alpha_min_deg = amin;
                w.alpha_max_deg = amax;
                per.push(w);
            }
        }
        out.push((c, per));
    }
    out
}
