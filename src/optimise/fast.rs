//! A grid-free evaluation for the optimiser: the same per-point quantities as
//! [`crate::calc::evaluate`] (STANDARDS.md §2–§5), reduced straight to the metrics that
//! compliance reads, without building grids, per-position TI reports or the informative
//! real-α luminance, and without inner parallelism (the optimiser parallelises across
//! layouts instead).
//!
//! Exactness: every value is computed with the evaluator's own code or formulas in the
//! evaluator's order of summation (per point: rows in scheme order, luminaires k ascending; per
//! grid: points x-major then y), so the metrics are bit-identical to those of the full
//! evaluation. Luminance is `Calculator::luminance_multi` itself (the intensity towards a point
//! is looked up once per luminaire and shared by the observers), TI is
//! `calc::ti::moving_observer_ti` itself, and the illuminance sums use the evaluator's
//! rows (`RowCalc`) and plan-azimuth intensity look-ups. Tests (`tests/optimise_fast.rs`) compare against `calc::evaluate` on
//! every field; the optimiser re-verifies every returned option with the full evaluation.

use crate::calc::frame::atan2_deg;
use crate::calc::metrics::{IlluminanceMetrics, LuminanceMetrics, ratio};
use crate::calc::quantities::{RLookup, RowCalc};
use crate::calc::ti::{TiPath, moving_observer_ti};
use crate::calc::{Calculator, Grid, IlluminanceGrids};
use crate::calc::{
    CarriagewayResult, EirEdge, EirResult, Evaluation, Observer, ObserverResult, RulesUsed,
    StripIlluminance, TiResult, Worst, luminance_points_across, observers_of,
};
use crate::scheme::{Direction, Scheme, State, centred_points, illuminance_n_across};

/// Which optional quantities are needed (everything else a class can ask for is always
/// computed). Vertical-plane illuminances (E_sc, E_v) cost a second intensity look-up per
/// luminaire and are only needed by classes with E_sc,min / E_v,min criteria.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Needs {
    pub vertical: bool,
    pub ti: bool,
}

impl Default for Needs {
    fn default() -> Self {
        Self {
            vertical: true,
            ti: true,
        }
    }
}

/// Running min / max / sum in the order of `Grid::{min, max, mean}`.
#[derive(Clone, Copy)]
struct Acc {
    sum: f64,
    min: f64,
    max: f64,
    n: usize,
}

impl Acc {
    fn new() -> Self {
        Self {
            sum: 0.0,
            min: f64::INFINITY,
            max: 0.0,
            n: 0,
        }
    }
    #[inline]
    fn push(&mut self, v: f64) {
        self.sum += v;
        self.min = self.min.min(v);
        self.max = self.max.max(v);
        self.n += 1;
    }
    fn mean(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.sum / self.n as f64
        }
    }
    fn min(&self) -> f64 {
        if self.min.is_finite() { self.min } else { 0.0 }
    }
}

fn lum_metrics(
    vals: &[f64],
    nx: usize,
    ny: usize,
    ul_col: Option<usize>,
    stride: usize,
    off: usize,
) -> LuminanceMetrics {
    let mut a = Acc::new();
    for p in 0..nx * ny {
        a.push(vals[p * stride + off]);
    }
    let lav = a.mean();
    let lmin = a.min();
    let ul = ul_col.map(|j| {
        let (mut mn, mut mx) = (f64::INFINITY, 0.0f64);
        for i in 0..nx {
            let v = vals[(i * ny + j) * stride + off];
            mn = mn.min(v);
            mx = mx.max(v);
        }
        ratio(if mn.is_finite() { mn } else { 0.0 }, mx)
    });
    LuminanceMetrics {
        lav,
        lmin,
        lmax: a.max,
        uo: ratio(lmin, lav),
        ul,
    }
}

#[allow(clippy::too_many_arguments)]
/// Maximum fTI of the moving observer (STANDARDS.md §4.6, §5): `calc::ti::moving_observer_ti`
/// itself (the same positions, screening and sums), without keeping the positions.
fn ti_of(
    calc: &Calculator<'_>,
    obs: &Observer,
    path: TiPath,
    lav: f64,
    rules: &crate::scheme::TiRules,
) -> TiResult {
    TiResult {
        positions: Vec::new(),
        ..moving_observer_ti(calc, obs, path, lav, rules)
    }
}

/// Grid-free evaluation of `scheme`: an [`Evaluation`] whose metrics, worst values, EIR and
/// TI maxima equal those of [`crate::calc::evaluate`], with empty grids, no TI positions and
/// no row echo. Only for deciding compliance fast; never returned to a user.
pub fn evaluate_metrics(scheme: &Scheme, needs: Needs) -> Evaluation {
    let calc = Calculator::new(scheme);
    let rows = &calc.rows;
    let rules = &scheme.rules;
    let field = scheme.field;
    let nx = field.n;
    let xs: Vec<f64> = (0..nx).map(|i| field.x(i)).collect();
    let ref_row = &scheme.rows[rules.reference_row];
    let ti_step = rules.ti.step_m.unwrap_or(field.d);
    let ti_positions = rules.ti.positions.unwrap_or(field.n);

    let mut carriageways = Vec::new();
    let mut vals: Vec<f64> = Vec::new();
    for (si, strip) in scheme.carriageways() {
        let Some((surface_name, surface)) = &strip.surface else {
            continue;
        };
        let observers = observers_of(scheme, strip);
        let ys = luminance_points_across(strip, rules);
        let ny = ys.len();
        let no = observers.len();
        // per point and observer: [initial, maintained]
        let stride = 2 * no;
        vals.clear();
        vals.resize(nx * ny * stride, 0.0);
        // the evaluator's own per-point sum (`Calculator::luminance_multi`): the intensity
        // towards the point is looked up once per luminaire and shared by the observers
        let look = RLookup::new(surface, calc.lookup);
        let mut l3 = vec![0.0f64; 3 * no];
        if no > 0 {
            for (p, out) in vals.chunks_mut(stride).enumerate() {
                let (x, y) = (xs[p / ny], ys[p % ny]);
                calc.luminance_multi(&look, x, y, &observers, false, &mut l3);
                for o in 0..no {
                    out[2 * o] = l3[3 * o];
                    out[2 * o + 1] = l3[3 * o + 1];
                }
            }
        }
        let mut results = Vec::with_capacity(no);
        for (o, obs) in observers.iter().enumerate() {
            let ul_col = obs
                .lane
                .map(|j| j * rules.points_per_lane + rules.points_per_lane / 2);
            let metrics = lum_metrics(&vals, nx, ny, ul_col, stride, 2 * o + 1);
            let metrics_initial = lum_metrics(&vals, nx, ny, ul_col, stride, 2 * o);
            let ti = if rules.ti.enabled && needs.ti {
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
                Some(ti_of(&calc, obs, path, lav, &rules.ti))
            } else {
                None
            };
            results.push(ObserverResult {
                observer: *obs,
                grid: Grid::default(),
                grid_initial: Grid::default(),
                grid_real_alpha: None,
                metrics,
                metrics_initial,
                ti,
            });
        }
        let worst = worst_of(&results);
        let eir = eir_of(scheme, rows, si, &xs);
        carriageways.push(CarriagewayResult {
            strip: si,
            id: strip.id.clone(),
            surface: surface_name.clone(),
            observers: results,
            worst,
            eir,
        });
    }

    let mut strips = Vec::with_capacity(scheme.strips.len());
    for (si, strip) in scheme.strips.iter().enumerate() {
        let ys = centred_points(
            strip.y0,
            strip.width(),
            illuminance_n_across(strip.width(), rules),
        );
        let (metrics, metrics_initial) = strip_metrics(scheme, rows, &xs, &ys, needs);
        strips.push(StripIlluminance {
            strip: si,
            id: strip.id.clone(),
            kind: strip.kind,
            class: strip.class.clone(),
            grids: IlluminanceGrids::default(),
            eh_initial: Grid::default(),
            metrics,
            metrics_initial,
        });
    }

    Evaluation {
        conventions: crate::calc::CONVENTIONS,
        rules: RulesUsed {
            rules: rules.clone(),
            field_x0: field.x0,
            field_length_m: field.length,
            n: field.n,
            d_m: field.d,
            ti_step_m: ti_step,
            ti_positions,
            i_table_interpolation: "bilinear in (C, γ); C wraps at 360°",
            r_table_beyond: "r = 0 beyond the last tan ε of the table",
            i_table_beyond: "I = 0 beyond the last measured γ",
        },
        rows: Vec::new(),
        carriageways,
        strips,
        warnings: Vec::new(),
    }
}

/// Illuminance metrics of one strip [maintained, initial] (STANDARDS.md §2, §5) — the sums of
/// `Calculator::illuminance`, reduced like `IlluminanceGrids::metrics`.
fn strip_metrics(
    scheme: &Scheme,
    rows: &[RowCalc<'_>],
    xs: &[f64],
    ys: &[f64],
    needs: Needs,
) -> (IlluminanceMetrics, IlluminanceMetrics) {
    let rules = &scheme.rules;
    let zv = rules.vertical_plane_height_m;
    // [state][quantity]: eh, ehs, esc+x, esc−x, ev+x, ev−x
    let mut acc = [[Acc::new(); 6]; 2];
    let pi = std::f64::consts::PI;
    for &x in xs {
        for &y in ys {
            let mut out = [[0.0f64; 6]; 2];
            for row in rows {
                let h = row.h;
                let reach = rules.illum_window_h * h;
                let dy = y - row.y;
                if dy.abs() > reach {
                    continue;
                }
                let reach2 = reach * reach;
                let (k0, k1) = row.span(x - reach, x + reach);
                let hv = h - zv;
                let (mut eh, mut ehs, mut scp, mut scn, mut evp, mut evn) =
                    (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
                for k in k0..=k1 {
                    let dx = x - row.x(k);
                    let hd2 = dx * dx + dy * dy;
                    if hd2 > reach2 {
                        continue;
                    }
                    // the look-ups of `Calculator::illuminance` (plan azimuth shared)
                    let hd = hd2.sqrt();
                    let phi = atan2_deg(dy, dx);
                    let (i, iv) = if needs.vertical && hv > 0.0 {
                        row.intensity_pair(dx, dy, hd, phi, -h, -hv)
                    } else {
                        (row.intensity_plan([dx, dy, -h], hd, phi), 0.0)
                    };
                    if i > 0.0 {
                        let d2 = hd2 + h * h;
                        let d = d2.sqrt();
                        eh += i * h / (d2 * d);
                        ehs += i * (1.0 + h / d) / (4.0 * d2);
                    }
                    if needs.vertical && hv > 0.0 && iv > 0.0 {
                        let d2 = hd2 + hv * hv;
                        let d3 = d2 * d2.sqrt();
                        let bx = -dx;
                        let bl = hd;
                        scp += iv * (bl + bx) / d3;
                        scn += iv * (bl - bx) / d3;
                        if bx > 0.0 {
                            evp += iv * bx / d3;
                        } else {
                            evn += iv * (-bx) / d3;
                        }
                    }
                }
                for (s, f) in [(0usize, row.f_init), (1usize, row.f_maint)] {
                    out[s][0] += eh * f;
                    out[s][1] += ehs * f;
                    out[s][2] += scp * f / pi;
                    out[s][3] += scn * f / pi;
                    out[s][4] += evp * f;
                    out[s][5] += evn * f;
                }
            }
            for s in 0..2 {
                for q in 0..6 {
                    acc[s][q].push(out[s][q]);
                }
            }
        }
    }
    let m = |a: &[Acc; 6]| {
        let eav = a[0].mean();
        let emin = a[0].min();
        let ehs_av = a[1].mean();
        let ehs_min = a[1].min();
        let (scp, scn, evp, evn) = if needs.vertical {
            (a[2].min(), a[3].min(), a[4].min(), a[5].min())
        } else {
            (f64::NAN, f64::NAN, f64::NAN, f64::NAN)
        };
        IlluminanceMetrics {
            eav,
            emin,
            emax: a[0].max,
            uo: ratio(emin, eav),
            ehs_av,
            ehs_min,
            ehs_uo: ratio(ehs_min, ehs_av),
            esc_min_facing_pos_x: scp,
            esc_min_facing_neg_x: scn,
            esc_min: scp.min(scn),
            ev_min_facing_pos_x: evp,
            ev_min_facing_neg_x: evn,
            ev_min: evp.min(evn),
        }
    };
    (m(&acc[1]), m(&acc[0]))
}

/// Worst values over the observers, as `calc::evaluate` forms them.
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

/// E_h (maintained) at (x, y): the sum of `Calculator::eh`.
#[inline]
fn eh_maint(rules: &crate::scheme::Rules, rows: &[RowCalc<'_>], x: f64, y: f64) -> f64 {
    let mut out = 0.0;
    for row in rows {
        let h = row.h;
        let reach = rules.illum_window_h * h;
        let dy = y - row.y;
        if dy.abs() > reach {
            continue;
        }
        let reach2 = reach * reach;
        let (k0, k1) = row.span(x - reach, x + reach);
        let mut eh = 0.0;
        for k in k0..=k1 {
            let dx = x - row.x(k);
            let hd2 = dx * dx + dy * dy;
            if hd2 > reach2 {
                continue;
            }
            let i = row.intensity_plan([dx, dy, -h], hd2.sqrt(), atan2_deg(dy, dx));
            let d2 = hd2 + h * h;
            eh += i * h / (d2 * d2.sqrt());
        }
        out += eh * row.f_maint;
    }
    out
}

/// EIR per edge and SR (STANDARDS.md §5), as `calc::evaluate` forms them.
fn eir_of(scheme: &Scheme, rows: &[RowCalc<'_>], si: usize, xs: &[f64]) -> EirResult {
    let rules = &scheme.rules;
    let strip = &scheme.strips[si];
    let w = rules.eir_max_width_m.min(strip.width() / 2.0);
    let n = illuminance_n_across(w, rules);
    let mean_eh = |y0: f64| -> f64 {
        let ys = centred_points(y0, w, n);
        let mut s = 0.0;
        for &x in xs {
            for &y in &ys {
                s += eh_maint(rules, rows, x, y);
            }
        }
        s / (xs.len() * n).max(1) as f64
    };
    let lo_out = mean_eh(strip.y0 - w);
    let lo_in = mean_eh(strip.y0);
    let hi_in = mean_eh(strip.y1 - w);
    let hi_out = mean_eh(strip.y1);
    let neighbour = |idx: Option<usize>| -> (Option<String>, Option<String>) {
        idx.and_then(|i| scheme.strips.get(i))
            .map(|s| (Some(s.id.clone()), s.class.clone()))
            .unwrap_or((None, None))
    };
    let (la, lc) = neighbour(si.checked_sub(1));
    let (ha, hc) = neighbour(Some(si + 1));
    EirResult {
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
    }
}
