//! The evaluation of a scheme: grids, observers, per-point quantities in parallel, metrics,
//! TI, EIR (STANDARDS.md §2–§5).
//!
//! Determinism: every point value is computed by one closure, sequentially over the luminaires
//! in a fixed order; the parallel loops only write disjoint slots; all reductions (means,
//! minima) run sequentially afterwards. Results are therefore bit-identical whatever the
//! thread count.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::calc::frame::CONVENTIONS;
use crate::calc::metrics::{Grid, IlluminanceGrids, IlluminanceMetrics, LuminanceMetrics, ratio};
use crate::calc::quantities::{Calculator, Observer, PointIlluminance, r_at_alpha};
use crate::calc::ti::{TiPath, TiResult, moving_observer_ti};
use crate::scheme::{
    Direction, Rules, Scheme, State, Strip, StripKind, Traffic, TwoWayObservers, centred_points,
    illuminance_n_across,
};
use crate::surface::Surface;

/// Cancellation flag and optional progress counter (points done) for one evaluation.
#[derive(Debug, Clone, Copy)]
pub struct Control<'a> {
    /// Checked inside the parallel loops; when set the evaluation stops with [`Cancelled`].
    pub cancel: &'a AtomicBool,
    /// Incremented once per calculation point finished (luminance points count once per point).
    pub progress: Option<&'a AtomicUsize>,
}

static NEVER: AtomicBool = AtomicBool::new(false);

impl Default for Control<'_> {
    fn default() -> Self {
        Self {
            cancel: &NEVER,
            progress: None,
        }
    }
}

impl<'a> Control<'a> {
    /// A control that is never cancelled and reports no progress.
    pub fn none() -> Self {
        Self::default()
    }
    #[inline]
    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
    #[inline]
    fn tick(&self, n: usize) {
        if let Some(p) = self.progress {
            p.fetch_add(n, Ordering::Relaxed);
        }
    }
}

/// The evaluation was cancelled through [`Control::cancel`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cancelled;

impl std::fmt::Display for Cancelled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("evaluation cancelled")
    }
}
impl std::error::Error for Cancelled {}

/// A row as used (orientation resolved).
#[derive(Debug, Clone, PartialEq)]
pub struct RowUsed {
    pub origin: String,
    pub y_m: f64,
    pub x_offset_m: f64,
    pub spacing_m: f64,
    pub height_m: f64,
    pub rotation_deg: f64,
    pub street_side_c_deg: Option<f64>,
    pub tilt_delta_deg: f64,
    pub flux_factor: f64,
    pub maintenance_factor: f64,
    pub power_w: f64,
    pub photometry: String,
}

/// Luminance results of one observer.
#[derive(Debug, Clone, PartialEq)]
pub struct ObserverResult {
    pub observer: Observer,
    /// Maintained luminance grid, cd/m² (r at α = 1°).
    pub grid: Grid,
    /// Initial luminance grid (MF = 1), cd/m².
    pub grid_initial: Grid,
    /// Informative: maintained luminance with r at each point's real observation angle, when
    /// the surface table has α planes.
    pub grid_real_alpha: Option<Grid>,
    pub metrics: LuminanceMetrics,
    pub metrics_initial: LuminanceMetrics,
    pub ti: Option<TiResult>,
}

/// Worst values over the observers of a carriageway and which observer (index) set each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Worst {
    pub lav: f64,
    pub lav_observer: usize,
    pub uo: f64,
    pub uo_observer: usize,
    pub ul: Option<f64>,
    pub ul_observer: Option<usize>,
    /// Highest fTI, %; None if TI is off or undefined.
    pub ti: Option<f64>,
    pub ti_observer: Option<usize>,
}

/// EIR at one edge of a carriageway (STANDARDS.md §5).
#[derive(Debug, Clone, PartialEq)]
pub struct EirEdge {
    /// y of the edge, m.
    pub edge_y: f64,
    /// Strip width used on each side, m.
    pub width_m: f64,
    /// Ē of the strip just outside / just inside, lx (maintained).
    pub e_outside: f64,
    pub e_inside: f64,
    pub eir: f64,
    /// The strip beyond this edge in the profile and its class, if any (compliance skips an
    /// edge bordering an area with its own requirement).
    pub adjacent_strip: Option<String>,
    pub adjacent_class: Option<String>,
}

/// EIR of both edges and the pooled SR = (Ē_out,L + Ē_out,R)/(Ē_in,L + Ē_in,R).
#[derive(Debug, Clone, PartialEq)]
pub struct EirResult {
    pub low_y: EirEdge,
    pub high_y: EirEdge,
    pub sr: f64,
}

/// Results of one carriageway.
#[derive(Debug, Clone, PartialEq)]
pub struct CarriagewayResult {
    /// Index into the scheme's strips, and the strip id.
    pub strip: usize,
    pub id: String,
    pub surface: String,
    pub observers: Vec<ObserverResult>,
    pub worst: Worst,
    pub eir: EirResult,
}

/// Illuminance results of one strip.
#[derive(Debug, Clone, PartialEq)]
pub struct StripIlluminance {
    pub strip: usize,
    pub id: String,
    pub kind: StripKind,
    pub class: Option<String>,
    pub grids: IlluminanceGrids,
    pub grids_initial: IlluminanceGrids,
    pub metrics: IlluminanceMetrics,
    pub metrics_initial: IlluminanceMetrics,
}

/// Rule values and derived grid figures actually used.
#[derive(Debug, Clone, PartialEq)]
pub struct RulesUsed {
    pub rules: Rules,
    pub field_x0: f64,
    pub field_length_m: f64,
    pub n: usize,
    pub d_m: f64,
    pub ti_step_m: f64,
    pub ti_positions: usize,
    pub i_table_interpolation: &'static str,
    pub r_table_beyond: &'static str,
    pub i_table_beyond: &'static str,
}

/// Everything an evaluation produces.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub conventions: &'static str,
    pub rules: RulesUsed,
    pub rows: Vec<RowUsed>,
    pub carriageways: Vec<CarriagewayResult>,
    pub strips: Vec<StripIlluminance>,
    pub warnings: Vec<String>,
}

/// Observers of a carriageway (STANDARDS.md §4.5): the user's, or one per lane centre, eye
/// height above the road, observer distance before the field in the viewing direction.
pub fn observers_of(scheme: &Scheme, strip: &Strip) -> Vec<Observer> {
    let rules = &scheme.rules;
    let lane_of = |y: f64| -> Option<usize> {
        if strip.contains(y) {
            Some((((y - strip.y0) / strip.lane_width()) as usize).min(strip.lanes - 1))
        } else {
            None
        }
    };
    if let Some((_, v)) = rules.observers.iter().find(|(id, _)| *id == strip.id) {
        return v
            .iter()
            .map(|o| Observer {
                x: o.x,
                y: o.y,
                z: o.z,
                direction: o.direction,
                lane: lane_of(o.y),
            })
            .collect();
    }
    let field = &scheme.field;
    let all_same =
        |d: Direction| (0..strip.lanes).all(|j| strip.traffic.lane_direction(j, strip.lanes) == d);
    (0..strip.lanes)
        .map(|j| {
            let direction = match (&strip.traffic, rules.two_way_observers) {
                (Traffic::OneWay(d), _) => *d,
                (_, TwoWayObservers::FromTrafficSide) => {
                    strip.traffic.lane_direction(j, strip.lanes)
                }
                (_, TwoWayObservers::SameEnd) => {
                    if all_same(Direction::NegX) {
                        Direction::NegX
                    } else {
                        Direction::PosX
                    }
                }
            };
            let x = match direction {
                Direction::PosX => field.x0 - rules.observer_distance_m,
                Direction::NegX => field.x1() + rules.observer_distance_m,
            };
            Observer {
                x,
                y: strip.lane_centre(j),
                z: rules.eye_height_m,
                direction,
                lane: Some(j),
            }
        })
        .collect()
}

/// Luminance points across a carriageway: `points_per_lane` centred points per lane
/// (STANDARDS.md §4.2), lane by lane from the lower-y edge.
pub fn luminance_points_across(strip: &Strip, rules: &Rules) -> Vec<f64> {
    let mut v = Vec::with_capacity(strip.lanes * rules.points_per_lane);
    for j in 0..strip.lanes {
        v.extend(centred_points(
            strip.y0 + j as f64 * strip.lane_width(),
            strip.lane_width(),
            rules.points_per_lane,
        ));
    }
    v
}

fn to_grid(x: &[f64], y: &[f64], flat: &[f64], stride: usize, offset: usize) -> Grid {
    let ny = y.len();
    Grid {
        x: x.to_vec(),
        y: y.to_vec(),
        values: (0..x.len())
            .map(|i| {
                (0..ny)
                    .map(|j| flat[(i * ny + j) * stride + offset])
                    .collect()
            })
            .collect(),
    }
}

/// Evaluate `scheme` (STANDARDS.md §2–§5): luminance per carriageway and observer, TI,
/// illuminance per strip, EIR per carriageway edge. Parallel on the current rayon pool.
pub fn evaluate(scheme: &Scheme, control: &Control<'_>) -> Result<Evaluation, Cancelled> {
    let calc = Calculator::new(scheme);
    let rules = &scheme.rules;
    let field = scheme.field;
    let xs: Vec<f64> = (0..field.n).map(|i| field.x(i)).collect();
    let ref_row = &scheme.rows[rules.reference_row];
    let ti_step = rules.ti.step_m.unwrap_or(field.d);
    let ti_positions = rules.ti.positions.unwrap_or(field.n);

    // ---- luminance per carriageway
    let mut carriageways = Vec::new();
    for (si, strip) in scheme.carriageways() {
        let Some((surface_name, surface)) = &strip.surface else {
            continue;
        };
        let observers = observers_of(scheme, strip);
        let ys = luminance_points_across(strip, rules);
        let ny = ys.len();
        let no = observers.len();
        let alpha_table = match surface {
            Surface::Table(t) if t.planes().len() > 1 => Some(t.clone()),
            _ => None,
        };
        // per point: for each observer [initial, maintained, maintained at real α]
        let stride = 3 * no;
        let mut flat = vec![0.0; xs.len() * ny * stride];
        flat.par_chunks_mut(stride.max(1))
            .with_min_len(4)
            .enumerate()
            .for_each(|(p, out)| {
                if control.cancelled() {
                    return;
                }
                let (x, y) = (xs[p / ny], ys[p % ny]);
                for (o, obs) in observers.iter().enumerate() {
                    let l = calc.luminance(surface, x, y, obs);
                    out[3 * o] = l[0];
                    out[3 * o + 1] = l[1];
                    if let Some(t) = &alpha_table {
                        let hd = ((x - obs.x).powi(2) + (y - obs.y).powi(2)).sqrt();
                        let alpha = obs.z.atan2(hd).to_degrees();
                        out[3 * o + 2] =
                            calc.luminance_with(x, y, obs, |b, te| r_at_alpha(t, alpha, b, te))[1];
                    }
                }
                control.tick(1);
            });
        if control.cancelled() {
            return Err(Cancelled);
        }
        let mut results = Vec::with_capacity(no);
        for (o, obs) in observers.iter().enumerate() {
            let grid = to_grid(&xs, &ys, &flat, stride, 3 * o + 1);
            let grid_initial = to_grid(&xs, &ys, &flat, stride, 3 * o);
            let grid_real_alpha = alpha_table
                .as_ref()
                .map(|_| to_grid(&xs, &ys, &flat, stride, 3 * o + 2));
            let ul_col = obs
                .lane
                .map(|j| j * rules.points_per_lane + rules.points_per_lane / 2);
            let metrics = LuminanceMetrics::of(&grid, ul_col);
            let metrics_initial = LuminanceMetrics::of(&grid_initial, ul_col);
            let ti = if rules.ti.enabled {
                if control.cancelled() {
                    return Err(Cancelled);
                }
                let lav = match rules.ti.state {
                    State::Initial => metrics_initial.lav,
                    State::Maintained => metrics.lav,
                };
                let start = match obs.direction {
                    Direction::PosX => field.x0,
                    Direction::NegX => field.x1(),
                };
                let path = TiPath {
                    field_start: start,
                    h_ref: ref_row.spec.height_m,
                    step: ti_step,
                    positions: ti_positions,
                };
                Some(moving_observer_ti(&calc, obs, path, lav, &rules.ti))
            } else {
                None
            };
            results.push(ObserverResult {
                observer: *obs,
                grid,
                grid_initial,
                grid_real_alpha,
                metrics,
                metrics_initial,
                ti,
            });
        }
        let worst = worst_of(&results);
        let eir = eir_of(scheme, &calc, si, strip, &xs, control)?;
        carriageways.push(CarriagewayResult {
            strip: si,
            id: strip.id.clone(),
            surface: surface_name.clone(),
            observers: results,
            worst,
            eir,
        });
    }

    // ---- illuminance per strip
    let mut strips = Vec::with_capacity(scheme.strips.len());
    for (si, strip) in scheme.strips.iter().enumerate() {
        let ys = centred_points(
            strip.y0,
            strip.width(),
            illuminance_n_across(strip.width(), rules),
        );
        let ny = ys.len();
        let pts: Vec<PointIlluminance> = (0..xs.len() * ny)
            .into_par_iter()
            .with_min_len(8)
            .map(|p| {
                if control.cancelled() {
                    return PointIlluminance::default();
                }
                let e = calc.illuminance(xs[p / ny], ys[p % ny]);
                control.tick(1);
                e
            })
            .collect();
        if control.cancelled() {
            return Err(Cancelled);
        }
        let grids_of = |s: usize| {
            let g = |f: &dyn Fn(&PointIlluminance) -> f64| Grid {
                x: xs.clone(),
                y: ys.clone(),
                values: (0..xs.len())
                    .map(|i| (0..ny).map(|j| f(&pts[i * ny + j])).collect())
                    .collect(),
            };
            IlluminanceGrids {
                eh: g(&|p| p.eh[s]),
                ehs: g(&|p| p.ehs[s]),
                esc_facing_pos_x: g(&|p| p.esc_facing_pos_x[s]),
                esc_facing_neg_x: g(&|p| p.esc_facing_neg_x[s]),
                ev_facing_pos_x: g(&|p| p.ev_facing_pos_x[s]),
                ev_facing_neg_x: g(&|p| p.ev_facing_neg_x[s]),
            }
        };
        let grids = grids_of(1);
        let grids_initial = grids_of(0);
        strips.push(StripIlluminance {
            strip: si,
            id: strip.id.clone(),
            kind: strip.kind,
            class: strip.class.clone(),
            metrics: grids.metrics(),
            metrics_initial: grids_initial.metrics(),
            grids,
            grids_initial,
        });
    }

    let rows = scheme
        .rows
        .iter()
        .map(|r| RowUsed {
            origin: r.origin.clone(),
            y_m: r.spec.y_m,
            x_offset_m: r.spec.x_offset_m,
            spacing_m: r.spec.spacing_m,
            height_m: r.spec.height_m,
            rotation_deg: r.rotation_deg,
            street_side_c_deg: r.street_side_c_deg,
            tilt_delta_deg: r.tilt_delta_deg,
            flux_factor: r.spec.flux_factor,
            maintenance_factor: r.spec.maintenance_factor,
            power_w: r.spec.power_w,
            photometry: r.spec.photometry.meta.luminaire.clone(),
        })
        .collect();

    Ok(Evaluation {
        conventions: CONVENTIONS,
        rules: RulesUsed {
            rules: rules.clone(),
            field_x0: field.x0,
            field_length_m: field.length,
            n: field.n,
            d_m: field.d,
            ti_step_m: ti_step,
            ti_positions,
            i_table_interpolation: "bilinear in (C, γ); C wraps at 360°",
            r_table_beyond: "r = 0 beyond the last tan ε of the table (12 for the CIE tables); β folded into 0…180°",
            i_table_beyond: "I = 0 beyond the last measured γ",
        },
        rows,
        carriageways,
        strips,
        warnings: scheme.warnings.clone(),
    })
}

fn worst_of(obs: &[ObserverResult]) -> Worst {
    let mut w = Worst {
        lav: f64::INFINITY,
        lav_observer: 0,
        uo: f64::INFINITY,
        uo_observer: 0,
        ul: None,
        ul_observer: None,
        ti: None,
        ti_observer: None,
    };
    let mut ti_undefined = false;
    for (i, o) in obs.iter().enumerate() {
        if o.metrics.lav < w.lav {
            w.lav = o.metrics.lav;
            w.lav_observer = i;
        }
        if o.metrics.uo < w.uo {
            w.uo = o.metrics.uo;
            w.uo_observer = i;
        }
        if let Some(ul) = o.metrics.ul
            && w.ul.is_none_or(|u| ul < u)
        {
            w.ul = Some(ul);
            w.ul_observer = Some(i);
        }
        if let Some(t) = &o.ti {
            match t.ti {
                None => ti_undefined = true,
                Some(v) => {
                    if w.ti.is_none_or(|u| v > u) {
                        w.ti = Some(v);
                        w.ti_observer = Some(i);
                    }
                }
            }
        }
    }
    if ti_undefined {
        w.ti = None;
        w.ti_observer = None;
    }
    if !w.lav.is_finite() {
        w.lav = 0.0;
    }
    if !w.uo.is_finite() {
        w.uo = 0.0;
    }
    w
}

/// EIR per edge (STANDARDS.md §5): Ē of the strip just outside / just inside, each of width
/// min(`eir_max_width`, W/2), on illuminance grids (same longitudinal points).
fn eir_of(
    scheme: &Scheme,
    calc: &Calculator<'_>,
    si: usize,
    strip: &Strip,
    xs: &[f64],
    control: &Control<'_>,
) -> Result<EirResult, Cancelled> {
    let rules = &scheme.rules;
    let w = rules.eir_max_width_m.min(strip.width() / 2.0);
    let n = illuminance_n_across(w, rules);
    let mean_eh = |y0: f64| -> Result<f64, Cancelled> {
        let ys = centred_points(y0, w, n);
        let vals: Vec<f64> = (0..xs.len() * n)
            .into_par_iter()
            .with_min_len(8)
            .map(|p| {
                if control.cancelled() {
                    return 0.0;
                }
                calc.eh(xs[p / n], ys[p % n])[1]
            })
            .collect();
        if control.cancelled() {
            return Err(Cancelled);
        }
        let s: f64 = vals.iter().sum();
        Ok(s / vals.len().max(1) as f64)
    };
    let lo_out = mean_eh(strip.y0 - w)?;
    let lo_in = mean_eh(strip.y0)?;
    let hi_in = mean_eh(strip.y1 - w)?;
    let hi_out = mean_eh(strip.y1)?;
    let neighbour = |idx: Option<usize>| -> (Option<String>, Option<String>) {
        idx.and_then(|i| scheme.strips.get(i))
            .map(|s| (Some(s.id.clone()), s.class.clone()))
            .unwrap_or((None, None))
    };
    let (la, lc) = neighbour(si.checked_sub(1));
    let (ha, hc) = neighbour(Some(si + 1));
    Ok(EirResult {
        low_y: EirEdge {
            edge_y: strip.y0,
            width_m: w,
            e_outside: lo_out,
            e_inside: lo_in,
            eir: ratio(lo_out, lo_in),
            adjacent_strip: la,
            adjacent_class: lc,
        },
        high_y: EirEdge {
            edge_y: strip.y1,
            width_m: w,
            e_outside: hi_out,
            e_inside: hi_in,
            eir: ratio(hi_out, hi_in),
            adjacent_strip: ha,
            adjacent_class: hc,
        },
        sr: ratio(lo_out + hi_out, lo_in + hi_in),
    })
}
