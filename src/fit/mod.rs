//! Fitting a road surface's r-table to measured luminances (docs/SURFACE-FIT.md).
//!
//! For a reading of luminance L at road point P seen from eye E, the scheme (luminaires, their
//! attitude and intensities) gives L = Σ_k r(α_P, β_k, tan ε_k)·I_k·f/H_k² (STANDARDS.md §2).
//! With r bilinear in the cells of one α plane ([`bilinear_weights`]), every reading is one
//! linear equation in that plane's cells. The cells are solved for by non-negative least
//! squares on relative residuals, with a weak prior (the nearest CIE standard table scaled to
//! the data, or a table the caller gives) and a smoothness term on the relative deviation from
//! that prior, so that cells no reading reaches take the prior's shape at the local scale of
//! their neighbours. Each cell is reported as constrained by the data or taken from the prior.
//!
//! Pure engine code: the readings come in as numbers, images are turned into readings by the
//! caller.

pub mod image;
mod solve;

use std::sync::atomic::{AtomicBool, Ordering};

use crate::calc::{Calculator, Observer};
use crate::scheme::{Direction, Scheme, State, StripKind};
use crate::surface::LookupOptions;
use crate::surface::descriptors::{Descriptors, descriptors};
use crate::surface::rtable::{AlphaPlane, RTable, bilinear_weights};

/// Most readings in one fit (each is a few dozen numbers; the normal equations do not grow).
pub const MAX_READINGS: usize = 500_000;
/// Fewest readings of an α plane for a fit of that plane.
pub const MIN_READINGS_PER_PLANE: usize = 20;
/// A cell is constrained when its posterior standard error, relative to its value, is at most
/// this many times the readings' own relative error: the data pin it down at least as well as
/// one reading pins its luminance (posterior variance from the diagonal of H⁻¹,
/// docs/SURFACE-FIT.md).
pub const CONSTRAINED_SIGMA: f64 = 3.0;
/// … and when the data, not the regularisation, decide its value: fitted again with the prior
/// and smoothness [`PROBE_WEAKENING`] times as strong, it moves by at most this share of its
/// value, or by at most its error bar σ·(RMS relative residual) when that is larger
/// (docs/SURFACE-FIT.md § Constrained or prior).
pub const CONSTRAINED_PRIOR_SHIFT: f64 = 0.01;
/// Factor on the prior and smoothness weights of the probe fit.
pub const PROBE_WEAKENING: f64 = 0.01;

/// One luminance reading: a pixel of a calibrated image or a luminance-meter spot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// Eye (camera or meter) position, m, in the scheme's frame; z above the road.
    pub eye: [f64; 3],
    /// The road point seen, m (z = 0).
    pub point: [f64; 2],
    /// Measured luminance, cd/m².
    pub luminance: f64,
}

impl Reading {
    /// Observation angle α at the point, degrees: elevation of the line point → eye.
    pub fn alpha_deg(&self) -> f64 {
        let (dx, dy) = (self.eye[0] - self.point[0], self.eye[1] - self.point[1]);
        self.eye[2].atan2((dx * dx + dy * dy).sqrt()).to_degrees()
    }
}

/// Where the cells no reading reaches take their values from.
#[derive(Debug, Clone)]
pub enum Prior {
    /// The built-in CIE table whose scaled predictions fit the readings best.
    NearestStandard,
    /// This table (its reference plane), scaled to the data.
    Table(Box<RTable>),
}

/// What to fit and how.
#[derive(Debug, Clone)]
pub struct FitRequest {
    /// Index into the scheme's strips of the carriageway whose surface is measured.
    pub carriageway: usize,
    pub readings: Vec<Reading>,
    /// α planes to fit, degrees; each reading goes to the nearest. Empty = one plane at the
    /// median α of the readings.
    pub alpha_planes_deg: Vec<f64>,
    pub prior: Prior,
    /// Weight of the smoothness term per neighbour pair, in readings (default 0.001: enough to
    /// carry the local scale into unreached cells, small enough not to bias reached ones).
    pub smoothness: f64,
    /// Weight of the prior per cell, in readings (default 0.0001).
    pub prior_weight: f64,
    /// Which luminaire factor the installation was in when measured (MF applies when
    /// maintained; default maintained, with the scheme's MF).
    pub state: State,
}

impl FitRequest {
    pub fn new(carriageway: usize, readings: Vec<Reading>) -> Self {
        Self {
            carriageway,
            readings,
            alpha_planes_deg: Vec::new(),
            prior: Prior::NearestStandard,
            smoothness: 1e-3,
            prior_weight: 1e-4,
            state: State::Maintained,
        }
    }
}

/// A reading the fit explains worst.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Residual {
    /// Index into the request's readings.
    pub reading: usize,
    pub measured: f64,
    pub fitted: f64,
    /// (fitted − measured) / measured.
    pub relative: f64,
}

/// The fit of one α plane.
#[derive(Debug, Clone)]
pub struct PlaneFit {
    pub alpha_deg: f64,
    pub readings_used: usize,
    /// r, sr⁻¹, tan-ε-major on the standard axes of [`FitReport::tan_eps`] × [`FitReport::beta`].
    pub r: Vec<f64>,
    /// Per cell: true when the data determine it, false when it comes from the prior.
    pub constrained: Vec<bool>,
    /// Per cell: the data's weight on it, in readings (Σ over readings of the squared share of
    /// the cell in the reading's relative luminance).
    pub data_weight: Vec<f64>,
    /// Per cell: posterior standard error relative to the cell's scale, in units of the
    /// readings' relative error (≤ [`CONSTRAINED_SIGMA`] = constrained).
    pub sigma: Vec<f64>,
    /// Per cell: how far it moves, relative to its value, when the prior and smoothness are
    /// made [`PROBE_WEAKENING`] times as strong (≤ [`CONSTRAINED_PRIOR_SHIFT`] = the data
    /// decide it).
    pub prior_shift: Vec<f64>,
    /// The prior used (a built-in name or the given table's) and its scale to the data.
    pub prior_name: String,
    pub prior_scale: f64,
    /// RMS of the relative residuals over the plane's readings.
    pub rms_relative: f64,
    /// The worst readings, by |relative residual|, at most 10.
    pub worst: Vec<Residual>,
    pub descriptors: Descriptors,
}

/// Everything a fit produces.
#[derive(Debug, Clone)]
pub struct FitReport {
    pub tan_eps: Vec<f64>,
    pub beta: Vec<f64>,
    pub planes: Vec<PlaneFit>,
    /// The fitted table, every plane, usable as a surface.
    pub table: RTable,
}

/// Why a fit could not be made.
#[derive(Debug, Clone, PartialEq)]
pub enum FitError {
    /// A problem with one input: its path (`readings[3].luminance`, `carriageway`) and what.
    Input {
        path: String,
        message: String,
    },
    /// Too few readings for a plane.
    TooFewReadings {
        alpha_deg: f64,
        have: usize,
        need: usize,
    },
    /// The readings constrain no cell of a plane (they see no lit road): no table is made.
    Uninformative {
        alpha_deg: f64,
        readings: usize,
    },
    Cancelled,
}

impl std::fmt::Display for FitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FitError::Input { path, message } => write!(f, "{path}: {message}"),
            FitError::TooFewReadings {
                alpha_deg,
                have,
                need,
            } => write!(
                f,
                "the α = {alpha_deg:.2}° plane has {have} readings on the lit road; at least {need} are needed"
            ),
            FitError::Uninformative {
                alpha_deg,
                readings,
            } => write!(
                f,
                "the {readings} readings of the α = {alpha_deg:.2}° plane constrain no cell of the table \
                 (no luminaire lights the points they see): no table is made"
            ),
            FitError::Cancelled => f.write_str("cancelled"),
        }
    }
}
impl std::error::Error for FitError {}

/// One reading as a sparse linear equation in the cells: L ≈ Σ a_c·r_c.
struct Equation {
    reading: usize,
    luminance: f64,
    terms: Vec<(usize, f64)>,
}

/// The standard CIE grid (tan ε 0…12, β 0…180°) that fitted tables use.
fn standard_axes() -> (Vec<f64>, Vec<f64>) {
    let t = crate::surface::builtin("R3").expect("R3 is built in");
    (t.tan_eps().to_vec(), t.beta().to_vec())
}

/// Fit the carriageway's r-table to the readings (module doc). `cancel` is checked between
/// readings and between solver steps.
pub fn fit(scheme: &Scheme, req: &FitRequest, cancel: &AtomicBool) -> Result<FitReport, FitError> {
    check_inputs(scheme, req)?;
    let (tan_eps, beta) = standard_axes();
    let planes = assign_planes(req);
    let calc = Calculator::new(scheme);
    let mut fits = Vec::with_capacity(planes.len());
    for (alpha, members) in &planes {
        let eqs = equations(&calc, req, members, &tan_eps, &beta, cancel)?;
        if eqs.len() < MIN_READINGS_PER_PLANE {
            return Err(FitError::TooFewReadings {
                alpha_deg: *alpha,
                have: eqs.len(),
                need: MIN_READINGS_PER_PLANE,
            });
        }
        fits.push(fit_plane(*alpha, &eqs, req, &tan_eps, &beta, cancel)?);
    }
    let table = RTable::new(
        "fitted",
        tan_eps.clone(),
        beta.clone(),
        fits.iter()
            .map(|p| AlphaPlane {
                alpha_deg: p.alpha_deg,
                r: p.r.clone(),
            })
            .collect(),
    )
    .map_err(|e| FitError::Input {
        path: "alpha_planes".into(),
        message: e.0,
    })?;
    Ok(FitReport {
        tan_eps,
        beta,
        planes: fits,
        table,
    })
}

/// Every reading finite, its point on the carriageway, its eye above the road; the
/// carriageway exists; counts bounded. [`fit`] checks this first; callers may check earlier
/// (before a job is accepted).
pub fn check_inputs(scheme: &Scheme, req: &FitRequest) -> Result<(), FitError> {
    let input = |path: String, message: String| Err(FitError::Input { path, message });
    let Some(strip) = scheme.strips.get(req.carriageway) else {
        return input("carriageway".into(), "no such strip".into());
    };
    if strip.kind != StripKind::Carriageway {
        return input(
            "carriageway".into(),
            format!("strip \"{}\" is not a carriageway", strip.id),
        );
    }
    if req.readings.len() > MAX_READINGS {
        return input(
            "readings".into(),
            format!("{} readings; at most {MAX_READINGS}", req.readings.len()),
        );
    }
    for (i, r) in req.readings.iter().enumerate() {
        let p = format!("readings[{i}]");
        let finite = r.eye.iter().chain(&r.point).all(|v| v.is_finite());
        if !finite || r.eye.iter().chain(&r.point).any(|v| v.abs() > 1.0e5) {
            return input(
                format!("{p}.eye"),
                "coordinates must be finite, within 100 km".into(),
            );
        }
        if r.eye[2] <= 0.0 {
            return input(
                format!("{p}.eye"),
                "the eye must be above the road (z > 0)".into(),
            );
        }
        if !(r.luminance.is_finite() && r.luminance >= 0.0 && r.luminance < 1.0e6) {
            return input(
                format!("{p}.luminance"),
                format!("must lie in 0 … 1e6 cd/m², got {}", r.luminance),
            );
        }
        if !strip.contains(r.point[1]) {
            return input(
                format!("{p}.point"),
                format!(
                    "y = {} m is not on carriageway \"{}\" ({} … {} m)",
                    r.point[1], strip.id, strip.y0, strip.y1
                ),
            );
        }
    }
    for (i, a) in req.alpha_planes_deg.iter().enumerate() {
        if !(a.is_finite() && *a > 0.0 && *a < 90.0) {
            return input(format!("alpha_planes[{i}]"), "must lie in (0°, 90°)".into());
        }
    }
    for (v, name) in [
        (req.smoothness, "smoothness"),
        (req.prior_weight, "prior_weight"),
    ] {
        if !(v.is_finite() && (0.0..=1.0e6).contains(&v)) {
            return input(name.into(), "must lie in 0 … 1e6".into());
        }
    }
    if req.prior_weight == 0.0 {
        return input(
            "prior_weight".into(),
            "must be > 0: cells no reading reaches need a prior".into(),
        );
    }
    Ok(())
}

/// The α planes and the readings of each: the requested planes (each reading to the nearest),
/// or one plane at the median α.
fn assign_planes(req: &FitRequest) -> Vec<(f64, Vec<usize>)> {
    let alphas: Vec<f64> = req.readings.iter().map(Reading::alpha_deg).collect();
    let mut planes: Vec<f64> = req.alpha_planes_deg.clone();
    if planes.is_empty() {
        let mut s = alphas.clone();
        s.sort_by(f64::total_cmp);
        planes.push(s.get(s.len() / 2).copied().unwrap_or(1.0));
    }
    planes.sort_by(f64::total_cmp);
    planes.dedup();
    let mut members = vec![Vec::new(); planes.len()];
    for (i, a) in alphas.iter().enumerate() {
        let k = (0..planes.len())
            .min_by(|&p, &q| (planes[p] - a).abs().total_cmp(&(planes[q] - a).abs()))
            .expect("at least one plane");
        members[k].push(i);
    }
    planes.into_iter().zip(members).collect()
}

/// The equations of a plane's readings: the luminance terms of the scheme at each reading's
/// point and eye, spread over the cells by the bilinear weights. Readings no luminaire lights
/// (no term inside the table) carry no information and are left out.
fn equations(
    calc: &Calculator<'_>,
    req: &FitRequest,
    members: &[usize],
    tan_eps: &[f64],
    beta: &[f64],
    cancel: &AtomicBool,
) -> Result<Vec<Equation>, FitError> {
    let mut out = Vec::with_capacity(members.len());
    let mut terms = Vec::new();
    for (n, &i) in members.iter().enumerate() {
        if n % 256 == 0 && cancel.load(Ordering::Relaxed) {
            return Err(FitError::Cancelled);
        }
        let r = &req.readings[i];
        let obs = Observer {
            x: r.eye[0],
            y: r.eye[1],
            z: r.eye[2],
            direction: if r.point[0] >= r.eye[0] {
                Direction::PosX
            } else {
                Direction::NegX
            },
            lane: None,
        };
        terms.clear();
        calc.luminance_terms(r.point[0], r.point[1], &obs, req.state, &mut terms);
        let mut eq: Vec<(usize, f64)> = Vec::with_capacity(4 * terms.len());
        for &(b, t, w) in &terms {
            if let Some(ws) = bilinear_weights(tan_eps, beta, b, t) {
                eq.extend(ws.iter().map(|&(c, f)| (c, f * w)).filter(|p| p.1 != 0.0));
            }
        }
        if eq.is_empty() || r.luminance <= 0.0 {
            continue;
        }
        eq.sort_by_key(|p| p.0);
        eq.dedup_by(|b, a| {
            if a.0 == b.0 {
                a.1 += b.1;
                true
            } else {
                false
            }
        });
        out.push(Equation {
            reading: i,
            luminance: r.luminance,
            terms: eq,
        });
    }
    Ok(out)
}

/// Σ a_c·r_c of one equation.
fn predict(e: &Equation, r: &[f64]) -> f64 {
    e.terms.iter().map(|&(c, a)| a * r[c]).sum()
}

/// The prior table's plane and name: the given table, or the built-in whose predictions,
/// scaled, fit the readings best (least relative squared error).
fn prior_values(
    req: &FitRequest,
    eqs: &[Equation],
    tan_eps: &[f64],
    beta: &[f64],
) -> (String, Vec<f64>) {
    let sample = |t: &RTable| -> Vec<f64> {
        let opts = LookupOptions::default();
        let mut v = Vec::with_capacity(tan_eps.len() * beta.len());
        for &te in tan_eps {
            for &b in beta {
                v.push(t.r_with(b, te, &opts));
            }
        }
        v
    };
    match &req.prior {
        Prior::Table(t) => (t.name.clone(), sample(t)),
        Prior::NearestStandard => crate::surface::builtin_names()
            .iter()
            .filter_map(|n| crate::surface::builtin(n).map(|t| (n.to_string(), sample(&t))))
            .map(|(n, v)| {
                let (s, err) = scale_to(eqs, &v);
                (n, v, s, err)
            })
            .filter(|(_, _, s, _)| *s > 0.0)
            .min_by(|a, b| a.3.total_cmp(&b.3))
            .map(|(n, v, _, _)| (n, v))
            .unwrap_or_else(|| {
                let t = crate::surface::builtin("R3").expect("R3");
                ("R3".into(), sample(&t))
            }),
    }
}

/// Best scale s of `values` to the readings in relative terms, and the remaining error:
/// minimise Σ (s·p_i/L_i − 1)².
fn scale_to(eqs: &[Equation], values: &[f64]) -> (f64, f64) {
    let (mut pl, mut pp, mut n) = (0.0, 0.0, 0.0);
    for e in eqs {
        let q = predict(e, values) / e.luminance;
        pl += q;
        pp += q * q;
        n += 1.0;
    }
    if pp <= 0.0 {
        return (0.0, f64::INFINITY);
    }
    let s = pl / pp;
    (s, n - 2.0 * s * pl + s * s * pp)
}

fn fit_plane(
    alpha: f64,
    eqs: &[Equation],
    req: &FitRequest,
    tan_eps: &[f64],
    beta: &[f64],
    cancel: &AtomicBool,
) -> Result<PlaneFit, FitError> {
    let (nt, nb) = (tan_eps.len(), beta.len());
    let n = nt * nb;
    let (prior_name, raw_prior) = prior_values(req, eqs, tan_eps, beta);
    let (scale, _) = scale_to(eqs, &raw_prior);
    let r0: Vec<f64> = raw_prior.iter().map(|v| v * scale).collect();
    let r0_max = r0.iter().cloned().fold(0.0, f64::max).max(1e-12);
    // relative units per cell: δ_c = (r_c − r0_c)/s_c
    let s: Vec<f64> = r0.iter().map(|v| v.max(0.01 * r0_max)).collect();
    let mut sys = solve::System::new(n);
    for e in eqs {
        // relative residual: (Σ a r − L)/L
        let w = 1.0 / e.luminance;
        sys.add_equation(e.terms.iter().map(|&(c, a)| (c, a * w)), 1.0);
    }
    let data_weight: Vec<f64> = (0..n).map(|c| sys.diag(c) * s[c] * s[c]).collect();
    if data_weight.iter().all(|&w| w < 1e-6) {
        return Err(FitError::Uninformative {
            alpha_deg: alpha,
            readings: eqs.len(),
        });
    }
    // the probe: the same data with the prior and smoothness PROBE_WEAKENING times weaker
    // (docs/SURFACE-FIT.md § Constrained or prior)
    let mut probe = sys.clone();
    regularise(&mut sys, &r0, &s, req.prior_weight, req.smoothness, nt, nb);
    regularise(
        &mut probe,
        &r0,
        &s,
        req.prior_weight * PROBE_WEAKENING,
        req.smoothness * PROBE_WEAKENING,
        nt,
        nb,
    );
    let r = sys.solve_nonnegative(cancel).ok_or(FitError::Cancelled)?;
    let r_probe = probe
        .solve_nonnegative_from(&r, cancel)
        .ok_or(FitError::Cancelled)?;
    if cancel.load(Ordering::Relaxed) {
        return Err(FitError::Cancelled);
    }
    let prior_shift: Vec<f64> = r
        .iter()
        .zip(&r_probe)
        .zip(&s)
        .map(|((a, b), s)| (a - b).abs() / a.max(0.01 * s))
        .collect();
    let sigma: Vec<f64> = match sys.inverse_diagonal() {
        Some(v) => v
            .iter()
            .zip(&s)
            .map(|(v, s)| v.max(0.0).sqrt() / s)
            .collect(),
        None => vec![f64::INFINITY; n],
    };
    let mut res: Vec<Residual> = eqs
        .iter()
        .map(|e| {
            let f = predict(e, &r);
            Residual {
                reading: e.reading,
                measured: e.luminance,
                fitted: f,
                relative: (f - e.luminance) / e.luminance,
            }
        })
        .collect();
    let rms = (res.iter().map(|x| x.relative * x.relative).sum::<f64>() / res.len() as f64).sqrt();
    let constrained: Vec<bool> = sigma
        .iter()
        .zip(&prior_shift)
        // the regularisation moves it by less than its own error bar from the data's scatter
        .map(|(&v, &m)| v <= CONSTRAINED_SIGMA && m <= CONSTRAINED_PRIOR_SHIFT.max(v * rms))
        .collect();
    if !constrained.iter().any(|&on| on) {
        return Err(FitError::Uninformative {
            alpha_deg: alpha,
            readings: eqs.len(),
        });
    }
    res.sort_by(|a, b| b.relative.abs().total_cmp(&a.relative.abs()));
    res.truncate(10);
    let table = RTable::new(
        "fitted",
        tan_eps.to_vec(),
        beta.to_vec(),
        vec![AlphaPlane {
            alpha_deg: alpha,
            r: r.clone(),
        }],
    )
    .map_err(|e| FitError::Input {
        path: "alpha_planes".into(),
        message: e.0,
    })?;
    Ok(PlaneFit {
        alpha_deg: alpha,
        readings_used: eqs.len(),
        constrained,
        sigma,
        prior_shift,
        data_weight,
        r,
        prior_name,
        prior_scale: scale,
        rms_relative: rms,
        worst: res,
        descriptors: descriptors(&table),
    })
}

/// Adds the prior and the smoothness on δ = (r − r0)/s (module doc): weights in readings,
/// converted to r units by 1/s².
fn regularise(
    sys: &mut solve::System,
    r0: &[f64],
    s: &[f64],
    prior_weight: f64,
    smoothness: f64,
    nt: usize,
    nb: usize,
) {
    for c in 0..nt * nb {
        sys.add_prior(c, prior_weight / (s[c] * s[c]), r0[c]);
    }
    for it in 0..nt {
        for ib in 0..nb {
            let c = it * nb + ib;
            for d in [
                (ib + 1 < nb).then_some(c + 1),
                (it + 1 < nt).then_some(c + nb),
            ]
            .into_iter()
            .flatten()
            {
                // λ (δ_c − δ_d)² with δ = (r − r0)/s: linear in r
                sys.add_difference(
                    (c, 1.0 / s[c]),
                    (d, 1.0 / s[d]),
                    r0[c] / s[c] - r0[d] / s[d],
                    smoothness,
                );
            }
        }
    }
}
