//! The evaluation of a scheme: grids, observers, per-point quantities in parallel, metrics,
//! TI, EIR (STANDARDS.md §2–§5).
//!
//! Determinism: every point value is computed by one closure, sequentially over the luminaires
//! in a fixed order; the parallel loops only write disjoint slots; all reductions (means,
//! minima) run sequentially afterwards. Results are therefore bit-identical whatever the
//! thread count.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::calc::Isa;
use crate::calc::frame::{Aim, CONVENTIONS};
use crate::calc::isa::on_isa;
use crate::calc::metrics::{Grid, IlluminanceGrids, IlluminanceMetrics, LuminanceMetrics, ratio};
use crate::calc::quantities::{Calculator, Observer, PointIlluminance, RLookup};
use crate::calc::ti::{TiPath, TiResult, moving_observer_ti_on};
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
    /// Incremented once per calculation point finished: luminance points (once for all
    /// observers), illuminance points of every strip, EIR strip points.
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
    /// Rotation ψ: azimuth of the file's C0 from +x, degrees (STANDARDS.md §1.2 step 1).
    pub rotation_deg: f64,
    /// C of the street side in the file's frame, degrees.
    pub street_side_c_deg: f64,
    /// Tilt applied (tilt in application − tilt during measurement), degrees; positive raises
    /// the street side.
    pub tilt_delta_deg: f64,
    /// Roll about the street-side axis, degrees.
    pub roll_deg: f64,
    /// Azimuth of the tilt axis (C = c_street − 90°) from +x, degrees, seen from above.
    pub tilt_axis_azimuth_deg: f64,
    /// Azimuth the street side points to from +x, degrees, seen from above.
    pub street_side_azimuth_deg: f64,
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
    /// Maintained grids of every illuminance.
    pub grids: IlluminanceGrids,
    /// Initial (MF = 1) horizontal illuminance grid.
    pub eh_initial: Grid,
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

/// Below this many luminaire·point contributions (≈ 50–100 ns each) a loop runs sequentially:
/// waking the pool's threads and joining them costs more than the work saved (measured on the
/// standard benchmark case, whose loops are all smaller: with the pool, 2 threads were slower
/// than 1).
const PARALLEL_MIN_CONTRIBUTIONS: f64 = 4096.0;

/// Points per parallel task of [`fill`] and [`collect_points`].
const POINTS_PER_TASK: usize = 4;

/// True when a job of `points` points with `per_point` contributions each runs as one plain
/// loop: on a 1-thread pool (no task overhead; the optimiser runs many single-threaded
/// evaluations side by side) and for small jobs (total below [`PARALLEL_MIN_CONTRIBUTIONS`]).
fn sequential(points: usize, per_point: f64) -> bool {
    rayon::current_num_threads() == 1 || (points as f64) * per_point < PARALLEL_MIN_CONTRIBUTIONS
}

/// Fill `out`, `stride` values per calculation point, by `f(first, block)` over blocks of
/// whole points (`first` = index of the block's first point): one block for a sequential job
/// ([`sequential`]), else blocks of [`POINTS_PER_TASK`] points in parallel on the current
/// rayon pool. `f` runs the per-point loop itself, so that a loop compiled for an instruction
/// set (`on_isa!`) is entered once per block, not once per point. Each point is written by
/// one iteration, so the result does not depend on the thread count or on the blocks. `f`
/// stops early (leaving zeros) when the cancel flag is set; the caller checks the flag
/// afterwards.
fn fill<T: Send, F: Fn(usize, &mut [T]) + Sync>(
    out: &mut [T],
    stride: usize,
    per_point: f64,
    f: F,
) {
    let stride = stride.max(1);
    if sequential(out.len() / stride, per_point) {
        f(0, out);
    } else {
        out.par_chunks_mut(stride * POINTS_PER_TASK)
            .enumerate()
            .for_each(|(b, block)| f(b * POINTS_PER_TASK, block));
    }
}

/// The values of `n` calculation points collected straight into a vector (no zeroed buffer
/// written twice): `f(range, out)` pushes the values of the points in `range`, in order,
/// onto `out` (so that, as in [`fill`], a loop compiled for an instruction set is entered
/// once per range). One range for a sequential job, else ranges of [`POINTS_PER_TASK`]
/// points in parallel, joined in order; the result does not depend on the thread count. `f`
/// stops early when the cancel flag is set: then fewer than `n` values come back, and that
/// is `Cancelled` whatever the flag says by then.
fn collect_points<T: Send, F: Fn(std::ops::Range<usize>, &mut Vec<T>) + Sync>(
    n: usize,
    per_point: f64,
    f: F,
) -> Result<Vec<T>, Cancelled> {
    let out = if sequential(n, per_point) {
        let mut out = Vec::with_capacity(n);
        f(0..n, &mut out);
        out
    } else {
        let parts: Vec<Vec<T>> = (0..n.div_ceil(POINTS_PER_TASK))
            .into_par_iter()
            .map(|b| {
                let r = b * POINTS_PER_TASK..((b + 1) * POINTS_PER_TASK).min(n);
                let mut out = Vec::with_capacity(r.len());
                f(r, &mut out);
                out
            })
            .collect();
        parts.into_iter().flatten().collect()
    };
    if out.len() == n {
        Ok(out)
    } else {
        Err(Cancelled)
    }
}

fn to_grid(x: &Arc<[f64]>, y: &Arc<[f64]>, flat: &[f64], stride: usize, offset: usize) -> Grid {
    let ny = y.len();
    Grid {
        x: x.clone(),
        y: y.clone(),
        values: (0..x.len() * ny)
            .map(|p| flat[p * stride + offset])
            .collect(),
    }
}

/// Evaluate `scheme` (STANDARDS.md §2–§5): luminance per carriageway and observer, TI,
/// illuminance per strip, EIR per carriageway edge. Parallel on the current rayon pool; the
/// per-point kernels run compiled for the best instruction set of the CPU ([`Isa::detect`]).
pub fn evaluate(scheme: &Scheme, control: &Control<'_>) -> Result<Evaluation, Cancelled> {
    evaluate_on(Isa::detect(), scheme, control)
}

/// [`evaluate`] with the per-point kernels (luminance, illuminance, E_h of the EIR strips,
/// each TI position) compiled for `isa`: the same numbers bit for bit (see [`Isa`]).
pub fn evaluate_on(
    isa: Isa,
    scheme: &Scheme,
    control: &Control<'_>,
) -> Result<Evaluation, Cancelled> {
    let calc = Calculator::new(scheme);
    let field = scheme.field;
    let xs: Arc<[f64]> = (0..field.n).map(|i| field.x(i)).collect();
    let mut carriageways = Vec::new();
    for (si, strip) in scheme.carriageways() {
        if let Some(c) = carriageway_of(isa, scheme, &calc, &xs, si, strip, control)? {
            carriageways.push(c);
        }
    }
    let mut strips = Vec::with_capacity(scheme.strips.len());
    for (si, strip) in scheme.strips.iter().enumerate() {
        strips.push(strip_illuminance(
            isa, scheme, &calc, &xs, si, strip, control,
        )?);
    }
    Ok(Evaluation {
        conventions: CONVENTIONS,
        rules: rules_used(scheme),
        rows: rows_used(scheme),
        carriageways,
        strips,
        warnings: scheme.warnings.clone(),
    })
}

/// What the luminance pass of one carriageway computes at each of its points (STANDARDS.md
/// §4.4–§4.5): the points across, the observers, and where E_h of an EIR strip is taken
/// from the same pass.
struct LuminancePoints {
    ys: Arc<[f64]>,
    observers: Vec<Observer>,
    /// The surface has planes at several α: each observer's luminance at its real α too.
    with_alpha: bool,
    /// EIR strips whose points are lane points (the inner strips of a two-lane road whose
    /// strip width is the lane width) take their E_h from the luminance pass: per EIR point,
    /// the lane column it is, if any.
    eir_ys: Vec<f64>,
    eir_from_lum: Vec<Option<usize>>,
}

impl LuminancePoints {
    fn of(scheme: &Scheme, strip: &Strip, surface: &Surface) -> Self {
        let rules = &scheme.rules;
        let ys = luminance_points_across(strip, rules);
        let (eir_ys, eir_from_lum) = eir_points_and_lane_columns(strip, rules, &ys);
        LuminancePoints {
            ys: ys.as_slice().into(),
            observers: observers_of(scheme, strip),
            with_alpha: matches!(surface, Surface::Table(t) if t.planes().len() > 1),
            eir_ys,
            eir_from_lum,
        }
    }

    fn with_eh(&self) -> bool {
        self.eir_from_lum.iter().any(Option::is_some)
    }

    /// Values per point in the pass's flat vector: for each observer [initial, maintained,
    /// maintained at real α], then the maintained E_h.
    fn stride(&self) -> usize {
        3 * self.observers.len() + 1
    }
}

/// Luminance, TI and EIR of one carriageway (STANDARDS.md §4.4–§4.6, §5); `None` when it
/// has no surface.
fn carriageway_of(
    isa: Isa,
    scheme: &Scheme,
    calc: &Calculator<'_>,
    xs: &Arc<[f64]>,
    si: usize,
    strip: &Strip,
    control: &Control<'_>,
) -> Result<Option<CarriagewayResult>, Cancelled> {
    let Some((surface_name, surface)) = &strip.surface else {
        return Ok(None);
    };
    let pts = LuminancePoints::of(scheme, strip, surface);
    let flat = luminance_pass(
        isa,
        calc,
        &RLookup::new(surface, calc.lookup),
        xs,
        &pts,
        control,
    )?;
    let observers = observer_results(isa, scheme, calc, xs, &pts, &flat, control)?;
    let lum_eh = LumEh {
        index: &pts.eir_from_lum,
        ny: pts.ys.len(),
        flat: &flat,
        stride: pts.stride(),
    };
    let eir = eir_of(
        isa,
        scheme,
        calc,
        si,
        strip,
        xs,
        &pts.eir_ys,
        lum_eh,
        control,
    )?;
    Ok(Some(CarriagewayResult {
        strip: si,
        id: strip.id.clone(),
        surface: surface_name.clone(),
        worst: worst_of(&observers),
        observers,
        eir,
    }))
}

/// The luminance kernel at every point of the carriageway ([`Calculator::luminance_multi`]),
/// into one flat vector laid out as [`LuminancePoints::stride`] says.
fn luminance_pass(
    isa: Isa,
    calc: &Calculator<'_>,
    look: &RLookup<'_>,
    xs: &[f64],
    pts: &LuminancePoints,
    control: &Control<'_>,
) -> Result<Vec<f64>, Cancelled> {
    let (ny, no, stride) = (pts.ys.len(), pts.observers.len(), pts.stride());
    let mut flat = vec![0.0; xs.len() * ny * stride];
    let per_point = no as f64 * calc.luminance_window_luminaires();
    fill(&mut flat, stride, per_point, |first, block| {
        on_isa!(isa, (
            calc: &Calculator<'_> = calc,
            look: &RLookup<'_> = look,
            xs: &[f64] = xs,
            pts: &LuminancePoints = pts,
            control: &Control<'_> = control,
            first: usize = first,
            block: &mut [f64] = block,
        ) -> () {
            let (ny, no, stride) = (pts.ys.len(), pts.observers.len(), pts.stride());
            let (with_alpha, with_eh) = (pts.with_alpha, pts.with_eh());
            for (q, out) in block.chunks_mut(stride).enumerate() {
                if control.cancelled() {
                    return;
                }
                let p = first + q;
                let (x, y) = (xs[p / ny], pts.ys[p % ny]);
                let (lum, eh) = out.split_at_mut(3 * no);
                let eh = with_eh.then_some(&mut eh[0]);
                calc.luminance_multi(look, x, y, &pts.observers, with_alpha, lum, eh);
                control.tick(1);
            }
        });
    });
    if control.cancelled() {
        return Err(Cancelled);
    }
    Ok(flat)
}

/// Each observer's grids and metrics from the luminance pass, and its TI.
fn observer_results(
    isa: Isa,
    scheme: &Scheme,
    calc: &Calculator<'_>,
    xs: &Arc<[f64]>,
    pts: &LuminancePoints,
    flat: &[f64],
    control: &Control<'_>,
) -> Result<Vec<ObserverResult>, Cancelled> {
    let rules = &scheme.rules;
    let (ys, stride) = (&pts.ys, pts.stride());
    let mut results = Vec::with_capacity(pts.observers.len());
    for (o, obs) in pts.observers.iter().enumerate() {
        let grid = to_grid(xs, ys, flat, stride, 3 * o + 1);
        let grid_initial = to_grid(xs, ys, flat, stride, 3 * o);
        let grid_real_alpha = pts
            .with_alpha
            .then(|| to_grid(xs, ys, flat, stride, 3 * o + 2));
        let ul_col = ul_column(obs, rules);
        let metrics = LuminanceMetrics::of(&grid, ul_col);
        let metrics_initial = LuminanceMetrics::of(&grid_initial, ul_col);
        let lav = match rules.ti.state {
            State::Initial => metrics_initial.lav,
            State::Maintained => metrics.lav,
        };
        let ti = observer_ti(isa, scheme, calc, obs, lav, control)?;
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
    Ok(results)
}

/// TI of one observer moving along the field (STANDARDS.md §4.6) with the Lav of the state
/// the rules name; `None` when TI is not enabled.
fn observer_ti(
    isa: Isa,
    scheme: &Scheme,
    calc: &Calculator<'_>,
    obs: &Observer,
    lav: f64,
    control: &Control<'_>,
) -> Result<Option<TiResult>, Cancelled> {
    let rules = &scheme.rules;
    if !rules.ti.enabled {
        return Ok(None);
    }
    if control.cancelled() {
        return Err(Cancelled);
    }
    let field = scheme.field;
    let (step, positions) = ti_path_of(scheme);
    let path = TiPath {
        field_start: match obs.direction {
            Direction::PosX => field.x0,
            Direction::NegX => field.x1(),
        },
        h_ref: scheme.rows[rules.reference_row].spec.height_m,
        step,
        positions,
    };
    let ti = moving_observer_ti_on(isa, calc, obs, path, lav, &rules.ti, control.cancel);
    ti.map(Some).ok_or(Cancelled)
}

/// The TI observer's step (m) and number of positions: the rules' or the field's spacing
/// and point count (STANDARDS.md §4.6).
fn ti_path_of(scheme: &Scheme) -> (f64, usize) {
    let (rules, field) = (&scheme.rules, &scheme.field);
    (
        rules.ti.step_m.unwrap_or(field.d),
        rules.ti.positions.unwrap_or(field.n),
    )
}

/// Illuminances of one strip on its grid (STANDARDS.md §4.2–§4.3): E_h, E_hs, the
/// semicylindrical and vertical illuminances facing each way, their metrics.
fn strip_illuminance(
    isa: Isa,
    scheme: &Scheme,
    calc: &Calculator<'_>,
    xs: &Arc<[f64]>,
    si: usize,
    strip: &Strip,
    control: &Control<'_>,
) -> Result<StripIlluminance, Cancelled> {
    let rules = &scheme.rules;
    let ys: Arc<[f64]> = centred_points(
        strip.y0,
        strip.width(),
        illuminance_n_across(strip.width(), rules),
    )
    .into();
    let ny = ys.len();
    let per_point = calc.illuminance_window_luminaires();
    let pts = collect_points(xs.len() * ny, per_point, |range, out| {
        on_isa!(isa, (
            calc: &Calculator<'_> = calc,
            xs: &[f64] = xs,
            ys: &[f64] = &ys,
            control: &Control<'_> = control,
            range: std::ops::Range<usize> = range,
            out: &mut Vec<PointIlluminance> = out,
        ) -> () {
            let ny = ys.len();
            for p in range {
                if control.cancelled() {
                    return;
                }
                out.push(calc.illuminance(xs[p / ny], ys[p % ny]));
                control.tick(1);
            }
        });
    })?;
    if control.cancelled() {
        return Err(Cancelled);
    }
    let grids = IlluminanceGrids {
        eh: point_grid(xs, &ys, &pts, |p| p.eh[1]),
        ehs: point_grid(xs, &ys, &pts, |p| p.ehs[1]),
        esc_facing_pos_x: point_grid(xs, &ys, &pts, |p| p.esc_facing_pos_x[1]),
        esc_facing_neg_x: point_grid(xs, &ys, &pts, |p| p.esc_facing_neg_x[1]),
        ev_facing_pos_x: point_grid(xs, &ys, &pts, |p| p.ev_facing_pos_x[1]),
        ev_facing_neg_x: point_grid(xs, &ys, &pts, |p| p.ev_facing_neg_x[1]),
    };
    Ok(StripIlluminance {
        strip: si,
        id: strip.id.clone(),
        kind: strip.kind,
        class: strip.class.clone(),
        metrics: IlluminanceMetrics::of_points(&pts, 1),
        metrics_initial: IlluminanceMetrics::of_points(&pts, 0),
        eh_initial: point_grid(xs, &ys, &pts, |p| p.eh[0]),
        grids,
    })
}

/// One quantity of the illuminance points as a grid (grid order: x-major, y fastest). `f` is
/// inlined into the loop (a `dyn Fn` here cost an indirect call per point).
#[inline(always)]
fn point_grid(
    xs: &Arc<[f64]>,
    ys: &Arc<[f64]>,
    pts: &[PointIlluminance],
    f: impl Fn(&PointIlluminance) -> f64,
) -> Grid {
    Grid {
        x: xs.clone(),
        y: ys.clone(),
        values: pts.iter().map(f).collect(),
    }
}

/// Each row as evaluated: its placement, the resolved aiming (street side, tilt axis) and
/// its photometry's luminaire name.
fn rows_used(scheme: &Scheme) -> Vec<RowUsed> {
    scheme
        .rows
        .iter()
        .map(|r| (r, Aim::of_row(r)))
        .map(|(r, aim)| RowUsed {
            origin: r.origin.clone(),
            y_m: r.spec.y_m,
            x_offset_m: r.spec.x_offset_m,
            spacing_m: r.spec.spacing_m,
            height_m: r.spec.height_m,
            rotation_deg: r.rotation_deg,
            street_side_c_deg: r.street_side_c_deg,
            tilt_delta_deg: r.tilt_delta_deg,
            roll_deg: r.roll_deg,
            tilt_axis_azimuth_deg: aim.tilt_axis_azimuth_deg(),
            street_side_azimuth_deg: aim.street_side_azimuth_deg(),
            flux_factor: r.spec.flux_factor,
            maintenance_factor: r.spec.maintenance_factor,
            power_w: r.spec.power_w,
            photometry: r.spec.photometry.meta.luminaire.clone(),
        })
        .collect()
}

/// The rules and field the evaluation used, with the interpolation conventions stated.
fn rules_used(scheme: &Scheme) -> RulesUsed {
    let field = &scheme.field;
    let (ti_step_m, ti_positions) = ti_path_of(scheme);
    RulesUsed {
        rules: scheme.rules.clone(),
        field_x0: field.x0,
        field_length_m: field.length,
        n: field.n,
        d_m: field.d,
        ti_step_m,
        ti_positions,
        i_table_interpolation: "bilinear in (C, γ); C wraps at 360°",
        r_table_beyond: "r = 0 beyond the last tan ε of the table (12 for the CIE tables); β folded into 0…180°",
        i_table_beyond: "I = 0 beyond the last measured γ",
    }
}

/// The column across of an observer's Ul line: the middle point of its lane (Ul along the
/// lane's centre line, STANDARDS.md §4.5 and §5); `None` for an observer in no lane.
pub(crate) fn ul_column(obs: &Observer, rules: &Rules) -> Option<usize> {
    obs.lane
        .map(|j| j * rules.points_per_lane + rules.points_per_lane / 2)
}

/// Worst values over a carriageway's observers (EN 13201-3: the installation's Lav, Uo, Ul are
/// the lowest and TI the highest over the observers; TI undefined if any observer's is).
/// Shared with the optimiser's grid-free scorer so both form it the same way.
pub(crate) fn worst_of(obs: &[ObserverResult]) -> Worst {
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

/// Points across the four EIR strips of a carriageway (STANDARDS.md §5): outside low, inside
/// low, inside high, outside high, each of width min(`eir_max_width`, W/2) with the
/// illuminance-grid rule for the number of points.
pub(crate) fn eir_points_across(strip: &Strip, rules: &Rules) -> Vec<f64> {
    let w = rules.eir_width_m(strip.width());
    let n = illuminance_n_across(w, rules);
    [strip.y0 - w, strip.y0, strip.y1 - w, strip.y1]
        .iter()
        .flat_map(|&y0| centred_points(y0, w, n))
        .collect()
}

/// The EIR points across ([`eir_points_across`]) and, for each, the luminance column
/// (index into `lane_ys`) with the same y bit for bit, if any: those points' E_h can come from
/// the luminance pass.
pub(crate) fn eir_points_and_lane_columns(
    strip: &Strip,
    rules: &Rules,
    lane_ys: &[f64],
) -> (Vec<f64>, Vec<Option<usize>>) {
    let ys = eir_points_across(strip, rules);
    let lanes = ys
        .iter()
        .map(|&y| lane_ys.iter().position(|&v| v.to_bits() == y.to_bits()))
        .collect();
    (ys, lanes)
}

/// Maintained E_h at the luminance points, from the luminance pass: `index[q]` = the
/// luminance column whose y is EIR point q's y (bit for bit), if any; values at
/// `flat[(i·ny + j)·stride + stride − 1]`.
#[derive(Clone, Copy)]
struct LumEh<'a> {
    index: &'a [Option<usize>],
    ny: usize,
    flat: &'a [f64],
    stride: usize,
}

/// EIR per edge (STANDARDS.md §5): Ē of the strip just outside / just inside, each of width
/// min(`eir_max_width`, W/2), on illuminance grids (same longitudinal points). E_h at points
/// that are luminance points is taken from the luminance pass (`lum`; the same number as
/// [`Calculator::eh`] gives, from the same intensities).
#[allow(clippy::too_many_arguments)]
fn eir_of(
    isa: Isa,
    scheme: &Scheme,
    calc: &Calculator<'_>,
    si: usize,
    strip: &Strip,
    xs: &[f64],
    ys: &[f64],
    lum: LumEh<'_>,
    control: &Control<'_>,
) -> Result<EirResult, Cancelled> {
    let rules = &scheme.rules;
    let w = rules.eir_width_m(strip.width());
    let n = ys.len() / 4;
    let per_strip = xs.len() * n;
    let vals = collect_points(
        4 * per_strip,
        calc.illuminance_window_luminaires(),
        |range, out| {
            on_isa!(isa, (
                calc: &Calculator<'_> = calc,
                xs: &[f64] = xs,
                ys: &[f64] = ys,
                lum: LumEh<'_> = lum,
                control: &Control<'_> = control,
                range: std::ops::Range<usize> = range,
                out: &mut Vec<f64> = out,
            ) -> () {
                let n = ys.len() / 4;
                let per_strip = xs.len() * n;
                for p in range {
                    if control.cancelled() {
                        return;
                    }
                    let (s, q) = (p / per_strip, p % per_strip);
                    let (i, a) = (q / n, s * n + q % n);
                    out.push(match lum.index[a] {
                        Some(j) => lum.flat[(i * lum.ny + j) * lum.stride + lum.stride - 1],
                        None => calc.eh(xs[i], ys[a])[1],
                    });
                    control.tick(1);
                }
            });
        },
    )?;
    if control.cancelled() {
        return Err(Cancelled);
    }
    let mean = |s: usize| -> f64 {
        let v = &vals[s * per_strip..(s + 1) * per_strip];
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let (lo_out, lo_in, hi_in, hi_out) = (mean(0), mean(1), mean(2), mean(3));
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

/// Number of luminaire·point contributions an evaluation computes, by kind (cost model: the
/// evaluation time is linear in these counts).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Contributions {
    /// Luminance: points × observers × luminaires in the 5H/12H window.
    pub luminance: usize,
    /// Illuminance grids of every strip (E_h/E_hs at the road and E_sc/E_v at 1.5 m count once).
    pub illuminance: usize,
    /// EIR strips (E_h only).
    pub eir: usize,
    /// Of `eir`: those at lane points, whose intensities the luminance pass has already looked
    /// up (E_h taken from it with the default windows, not computed again).
    pub eir_shared: usize,
    /// TI: positions × luminaires ahead within the distance limit.
    pub ti: usize,
}

impl Contributions {
    pub fn total(&self) -> usize {
        self.luminance + self.illuminance + self.eir + self.ti
    }
}

/// Count the contributions [`evaluate`] computes for `scheme` (same windows, no photometry).
pub fn contribution_count(scheme: &Scheme) -> Contributions {
    let calc = Calculator::new(scheme);
    let rules = &scheme.rules;
    let field = scheme.field;
    let xs: Vec<f64> = (0..field.n).map(|i| field.x(i)).collect();
    let radial = |x: f64, y: f64| -> usize {
        let mut n = 0;
        for row in &calc.rows {
            let reach = rules.illum_window_h * row.h;
            let dy = y - row.y;
            if dy.abs() > reach {
                continue;
            }
            let (k0, k1) = row.span(x - reach, x + reach);
            n += (k0..=k1)
                .filter(|&k| (x - row.x(k)).powi(2) + dy * dy <= reach * reach)
                .count();
        }
        n
    };
    let mut c = Contributions::default();
    for (_, strip) in scheme.carriageways() {
        let observers = observers_of(scheme, strip);
        let ys = luminance_points_across(strip, rules);
        for &x in &xs {
            for &y in &ys {
                for o in &observers {
                    for row in &calc.rows {
                        let h = row.h;
                        if let Some(lat) = rules.window_lateral_h
                            && (y - row.y).abs() > lat * h
                        {
                            continue;
                        }
                        let (lo, hi) = if o.direction.sign() > 0.0 {
                            (
                                x - rules.window_towards_h * h,
                                x + rules.window_beyond_h * h,
                            )
                        } else {
                            (
                                x - rules.window_beyond_h * h,
                                x + rules.window_towards_h * h,
                            )
                        };
                        let (k0, k1) = row.span(lo, hi);
                        c.luminance += (k1 - k0 + 1).max(0) as usize;
                    }
                }
            }
        }
        if rules.ti.enabled {
            let positions = rules.ti.positions.unwrap_or(field.n);
            for o in &observers {
                for row in &calc.rows {
                    // one representative position: the counts hardly change over one spacing
                    let (lo, hi) = (
                        o.x.min(o.x + o.direction.sign() * rules.ti.max_distance_m),
                        o.x.max(o.x + o.direction.sign() * rules.ti.max_distance_m),
                    );
                    let (k0, k1) = row.span(lo, hi);
                    c.ti += positions * (k1 - k0 + 1).max(0) as usize;
                }
            }
        }
        let lane_ys = luminance_points_across(strip, rules);
        let (eir_ys, lanes) = eir_points_and_lane_columns(strip, rules, &lane_ys);
        for (&y, lane) in eir_ys.iter().zip(&lanes) {
            let shared = lane.is_some();
            for &x in &xs {
                let n = radial(x, y);
                c.eir += n;
                if shared {
                    c.eir_shared += n;
                }
            }
        }
    }
    for strip in &scheme.strips {
        let ys = centred_points(
            strip.y0,
            strip.width(),
            illuminance_n_across(strip.width(), rules),
        );
        for &x in &xs {
            for &y in &ys {
                c.illuminance += radial(x, y);
            }
        }
    }
    c
}
