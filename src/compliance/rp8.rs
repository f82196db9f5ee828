//! IES RP-8 luminance metrics computed the RP-8 way (STANDARDS.md §6.8, VB p.124, p.224).
//!
//! Differences from EN 13201-3 that are implemented here, not approximated:
//! * a **moving observer**: for every calculation point its own observer stands
//!   `observer_distance_m` (83.07 m) before the point, in the point's longitudinal line, eye
//!   `eye_height_m` (1.45 m) above the road, looking at the point — i.e. atan(1.45/83.07) =
//!   1.0° down — in the traffic direction of the point's lane;
//! * uniformity as **Lavg/Lmin** and **Lmax/Lmin** over all points of the carriageway (instead
//!   of Uo and Ul);
//! * glare as the **veiling-luminance ratio Lv,max/Lavg**: L_v at every point's observer, the
//!   maximum over all points, divided by Lavg (instead of fTI).
//!
//! L_v uses the formula of STANDARDS §5 with RP-8's constant 10 in place of the age factor
//! (L_v = 10·Σ E_eye,k/θ_k², θ in degrees) [M]; the screening (car roof), θ range and distance
//! limit are those of the scheme's TI rules, reported in the result.
//!
//! **Not evaluated (stays out):** small target visibility (STV, RP-8 Annex), the RP-8
//! surround-ratio criterion (0.8 on a 3.6 m strip), the illuminance method and wet-surface
//! criteria. [`Rp8Result::not_evaluated`] lists them in every result.
//!
//! Grid defaults [L, parameters]: `points_per_lane` = 2 (quarter points of each lane),
//! longitudinal points = those of the scheme's field (one luminaire cycle, N and D from
//! EN 13201-3 rules) unless `longitudinal_points` is given.

use crate::calc::quantities::{Calculator, Observer};
use crate::calc::ti::{age_factor, veiling_luminance};
use crate::scheme::{Scheme, State, StripKind, TiRules, centred_points};

use super::check::MetricValues;
use super::standards::Metric;

/// What RP-8 asks for that this module does not compute.
pub const NOT_EVALUATED: [&str; 4] = [
    "STV (small target visibility)",
    "surround ratio (RP-8, 0.8 on a 3.6 m strip)",
    "illuminance method criteria",
    "wet-surface criteria",
];

/// Parameters of the RP-8 evaluation; defaults per RP-8 (STANDARDS §6.8) where stated.
#[derive(Debug, Clone, PartialEq)]
pub struct Rp8Params {
    /// Distance of each point's observer before the point, m (RP-8: 83.07).
    pub observer_distance_m: f64,
    /// Eye height, m (RP-8: 1.45).
    pub eye_height_m: f64,
    /// Points across each lane, centred in equal cells (2 = quarter points) [L].
    pub points_per_lane: usize,
    /// Longitudinal points over the field; `None` = the scheme's N [L].
    pub longitudinal_points: Option<usize>,
    /// Constant of the veiling-luminance formula (RP-8: 10) [M].
    pub veiling_constant: f64,
    /// Luminance and L_v state; RP-8 criteria are maintained values.
    pub state: State,
}

impl Default for Rp8Params {
    fn default() -> Self {
        Rp8Params {
            observer_distance_m: 83.07,
            eye_height_m: 1.45,
            points_per_lane: 2,
            longitudinal_points: None,
            veiling_constant: 10.0,
            state: State::Maintained,
        }
    }
}

/// One RP-8 calculation point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rp8Point {
    pub x: f64,
    pub y: f64,
    pub lane: usize,
    /// Luminance seen by this point's observer, cd/m².
    pub l: f64,
    /// Veiling luminance at this point's observer, cd/m².
    pub lv: f64,
}

/// RP-8 figures of one carriageway.
#[derive(Debug, Clone, PartialEq)]
pub struct Rp8Result {
    pub strip: usize,
    pub id: String,
    pub params: Rp8Params,
    /// TI rules used for screening, θ range and distance limit of L_v.
    pub veiling_rules: TiRules,
    pub lavg: f64,
    pub lmin: f64,
    pub lmax: f64,
    /// Lavg/Lmin (∞ when Lmin = 0).
    pub lavg_lmin: f64,
    /// Lmax/Lmin (∞ when Lmin = 0).
    pub lmax_lmin: f64,
    pub lv_max: f64,
    /// Index into `points` of the point whose observer gets `lv_max`.
    pub lv_max_point: usize,
    /// Lv,max/Lavg (∞ when Lavg = 0 and Lv,max > 0).
    pub lv_lavg: f64,
    pub points: Vec<Rp8Point>,
    pub not_evaluated: &'static [&'static str],
}

impl Rp8Result {
    /// The RP-8 metrics for [`super::check`].
    pub fn metric_values(&self) -> MetricValues {
        let mut v = MetricValues::new();
        v.set(Metric::Rp8Lavg, self.lavg)
            .set(Metric::Rp8LavgLmin, self.lavg_lmin)
            .set(Metric::Rp8LmaxLmin, self.lmax_lmin)
            .set(Metric::Rp8LvMaxLavg, self.lv_lavg);
        v
    }
}

/// Why RP-8 metrics could not be computed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rp8Error {
    pub path: String,
    pub message: String,
}

impl std::fmt::Display for Rp8Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

impl std::error::Error for Rp8Error {}

fn ratio_or_inf(num: f64, den: f64) -> f64 {
    if den > 0.0 {
        num / den
    } else if num > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

fn validate(scheme: &Scheme, strip: usize, p: &Rp8Params) -> Vec<Rp8Error> {
    let mut e = Vec::new();
    let mut bad = |path: &str, message: String| {
        e.push(Rp8Error {
            path: path.into(),
            message,
        })
    };
    match scheme.strips.get(strip) {
        None => bad(
            "strip",
            format!("no strip {strip} (scheme has {})", scheme.strips.len()),
        ),
        Some(s) => {
            if s.kind != StripKind::Carriageway || s.lanes == 0 {
                bad(
                    "strip",
                    format!(
                        "RP-8 luminance needs a carriageway with lanes; '{}' is not",
                        s.id
                    ),
                );
            } else if s.surface.is_none() {
                bad(
                    "strip",
                    format!("carriageway '{}' has no road surface (r-table)", s.id),
                );
            }
        }
    }
    if !(p.observer_distance_m.is_finite() && p.observer_distance_m > 0.0) {
        bad(
            "rp8.observer_distance_m",
            format!("must be > 0 m, got {}", p.observer_distance_m),
        );
    }
    if !(p.eye_height_m.is_finite() && p.eye_height_m > 0.0) {
        bad(
            "rp8.eye_height_m",
            format!("must be > 0 m, got {}", p.eye_height_m),
        );
    }
    if p.points_per_lane == 0 || p.points_per_lane > 20 {
        bad(
            "rp8.points_per_lane",
            format!("must be 1…20, got {}", p.points_per_lane),
        );
    }
    if let Some(n) = p.longitudinal_points
        && (n == 0 || n > 1000)
    {
        bad(
            "rp8.longitudinal_points",
            format!("must be 1…1000, got {n}"),
        );
    }
    if !(p.veiling_constant.is_finite() && p.veiling_constant > 0.0) {
        bad(
            "rp8.veiling_constant",
            format!("must be > 0, got {}", p.veiling_constant),
        );
    }
    e
}

/// RP-8 Lavg, Lavg/Lmin, Lmax/Lmin and Lv,max/Lavg of carriageway `strip` (index into
/// `scheme.strips`), per the module docs. Units: cd/m², ratios dimensionless.
pub fn evaluate(
    scheme: &Scheme,
    strip: usize,
    params: &Rp8Params,
) -> Result<Rp8Result, Vec<Rp8Error>> {
    let errors = validate(scheme, strip, params);
    if !errors.is_empty() {
        return Err(errors);
    }
    let s = &scheme.strips[strip];
    let Some((_, surface)) = &s.surface else {
        return Err(errors);
    };
    let calc = Calculator::new(scheme);
    let field = scheme.field;
    let n = params.longitudinal_points.unwrap_or(field.n);
    let xs = centred_points(field.x0, field.length, n);
    // Line of sight from each observer to its point: atan(eye/distance), 1.0° with RP-8 values.
    let mut vrules = scheme.rules.ti;
    vrules.sight_down_deg = params
        .eye_height_m
        .atan2(params.observer_distance_m)
        .to_degrees();
    // veiling_luminance applies the age factor of the TI rules; RP-8 uses a constant instead.
    let k_scale = params.veiling_constant / age_factor(vrules.age_years);

    let mut points = Vec::with_capacity(s.lanes * params.points_per_lane * xs.len());
    for lane in 0..s.lanes {
        let dir = s.traffic.lane_direction(lane, s.lanes);
        let ys = centred_points(
            s.y0 + lane as f64 * s.lane_width(),
            s.lane_width(),
            params.points_per_lane,
        );
        for &y in &ys {
            for &x in &xs {
                let obs = Observer {
                    x: x - dir.sign() * params.observer_distance_m,
                    y,
                    z: params.eye_height_m,
                    direction: dir,
                    lane: Some(lane),
                };
                let l2 = calc.luminance(surface, x, y, &obs);
                let l = match params.state {
                    State::Initial => l2[0],
                    State::Maintained => l2[1],
                };
                let mut screened = Vec::new();
                let (lv, _) = veiling_luminance(&calc, &obs, &vrules, params.state, &mut screened);
                points.push(Rp8Point {
                    x,
                    y,
                    lane,
                    l,
                    lv: lv * k_scale,
                });
            }
        }
    }
    let count = points.len().max(1) as f64;
    let lavg = points.iter().map(|p| p.l).sum::<f64>() / count;
    let lmin = points.iter().map(|p| p.l).fold(f64::INFINITY, f64::min);
    let lmax = points.iter().map(|p| p.l).fold(0.0, f64::max);
    let (mut lv_max, mut lv_max_point) = (0.0, 0);
    for (i, p) in points.iter().enumerate() {
        if p.lv > lv_max {
            lv_max = p.lv;
            lv_max_point = i;
        }
    }
    let lmin = if lmin.is_finite() { lmin } else { 0.0 };
    Ok(Rp8Result {
        strip,
        id: s.id.clone(),
        params: params.clone(),
        veiling_rules: vrules,
        lavg,
        lmin,
        lmax,
        lavg_lmin: ratio_or_inf(lavg, lmin),
        lmax_lmin: ratio_or_inf(lmax, lmin),
        lv_max,
        lv_max_point,
        lv_lavg: ratio_or_inf(lv_max, lavg),
        points,
        not_evaluated: &NOT_EVALUATED,
    })
}
