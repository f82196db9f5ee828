//! A grid-free evaluation for the optimiser: the same per-point quantities as
//! [`crate::calc::evaluate`] (STANDARDS.md §2–§5), reduced straight to the metrics that
//! compliance reads, without building grids, per-position TI reports or the informative
//! real-α luminance, and without inner parallelism (the optimiser parallelises across
//! layouts instead).
//!
//! Exactness: every value is computed with the evaluator's own formulas in the evaluator's
//! order of summation (per point: rows in scheme order, luminaires k ascending; per grid:
//! points x-major then y), so the metrics are bit-identical to those of the full evaluation.
//! The one shared piece of work is the intensity I(C, γ) of a luminaire towards a luminance
//! point, computed once and used for every observer looking the same way (it does not depend
//! on the observer). Tests (`tests/optimise_fast.rs`) compare against `calc::evaluate` on
//! every field; the optimiser re-verifies every returned option with the full evaluation.

use crate::calc::frame::{Attitude, beta_deg};
use crate::calc::metrics::{IlluminanceMetrics, LuminanceMetrics, ratio};
use crate::calc::ti::f_ti;
use crate::calc::{Calculator, Grid, IlluminanceGrids};
use crate::calc::{
    CarriagewayResult, EirEdge, EirResult, Evaluation, Observer, ObserverResult, RulesUsed,
    StripIlluminance, TiResult, Worst, age_factor, luminance_points_across, observers_of,
};
use crate::scheme::{Direction, Scheme, Screening, State, centred_points, illuminance_n_across};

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

/// One row prepared once per layout.
struct RowP<'a> {
    phot: &'a crate::photometry::Photometry,
    att: Attitude,
    x0: f64,
    s: f64,
    y: f64,
    h: f64,
    f_init: f64,
    f_maint: f64,
    spec: &'a crate::scheme::RowSpec,
}

impl RowP<'_> {
    #[inline]
    fn x(&self, k: i64) -> f64 {
        self.x0 + k as f64 * self.s
    }
    #[inline]
    fn span(&self, lo: f64, hi: f64) -> (i64, i64) {
        crate::scheme::k_span(self.spec, lo, hi)
    }
    #[inline]
    fn intensity(&self, v: [f64; 3]) -> f64 {
        let (c, g) = self.att.c_gamma(v);
        self.phot.intensity(c, g)
    }
}

fn rows_of(scheme: &Scheme) -> Vec<RowP<'_>> {
    scheme
        .rows
        .iter()
        .map(|r| RowP {
            phot: &r.spec.photometry,
            att: Attitude::new(r.rotation_deg, r.tilt_delta_deg),
            x0: r.spec.x_offset_m,
            s: r.spec.spacing_m,
            y: r.spec.y_m,
            h: r.spec.height_m,
            f_init: r.spec.flux_factor,
            f_maint: r.spec.flux_factor * r.spec.maintenance_factor,
            spec: &r.spec,
        })
        .collect()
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
/// Maximum fTI of the moving observer (STANDARDS.md §4.6, §5) — the same positions, screening
/// and sums as `calc::ti::moving_observer_ti`, without recording the positions.
fn ti_of(
    rows: &[RowP<'_>],
    obs: &Observer,
    field_start: f64,
    h_ref: f64,
    step: f64,
    positions: usize,
    lav: f64,
    rules: &crate::scheme::TiRules,
) -> TiResult {
    let sigma = obs.direction.sign();
    let first = field_start - sigma * rules.first_position_factor * (h_ref - obs.z);
    let (sd, cd) = rules.sight_down_deg.to_radians().sin_cos();
    let s = [sigma * cd, 0.0, -sd];
    let k_age = age_factor(rules.age_years);
    let tan_screen = rules.screen_angle_deg.to_radians().tan();
    let (mut best, mut best_lv) = (Some(0.0f64), 0.0);
    for i in 0..positions {
        let ex = first + sigma * step * i as f64;
        let mut lv = 0.0;
        for row in rows {
            let (lo, hi) = if sigma > 0.0 {
                (ex, ex + rules.max_distance_m)
            } else {
                (ex - rules.max_distance_m, ex)
            };
            let (k0, k1) = row.span(lo, hi);
            let f = match rules.state {
                State::Initial => row.f_init,
                State::Maintained => row.f_maint,
            };
            let dz = row.h - obs.z;
            let dy = row.y - obs.y;
            let mut sum = 0.0;
            for k in k0..=k1 {
                let lx = row.x(k);
                let ahead = sigma * (lx - ex);
                if ahead <= 0.0 {
                    continue;
                }
                let dx = lx - ex;
                let hidden = match rules.screening {
                    Screening::TransversePlane => dz > tan_screen * ahead,
                    Screening::TrueElevation => dz > tan_screen * (dx * dx + dy * dy).sqrt(),
                };
                if hidden {
                    continue;
                }
                let w = [dx, dy, dz];
                let d2 = dx * dx + dy * dy + dz * dz;
                let d = d2.sqrt();
                let dot = w[0] * s[0] + w[1] * s[1] + w[2] * s[2];
                let cx = w[1] * s[2] - w[2] * s[1];
                let cy = w[2] * s[0] - w[0] * s[2];
                let cz = w[0] * s[1] - w[1] * s[0];
                let theta = (cx * cx + cy * cy + cz * cz).sqrt().atan2(dot).to_degrees();
                if theta < rules.theta_min_deg || theta > rules.theta_max_deg {
                    continue;
                }
                let iv = row.intensity([-dx, -dy, -dz]);
                let e_eye = iv * (dot / d) / d2;
                sum += e_eye / (theta * theta);
            }
            lv += k_age * sum * f;
        }
        let ti = f_ti(lv, lav);
        best = match (best, ti) {
            (None, _) | (_, None) => None,
            (Some(a), Some(b)) => {
                if b > a || i == 0 {
                    best_lv = lv;
                    Some(b)
                } else {
                    Some(a)
                }
            }
        };
    }
    TiResult {
        ti: best,
        lv: best_lv,
        lav,
        state: rules.state,
        positions: Vec::new(),
    }
}

/// Grid-free evaluation of `scheme`: an [`Evaluation`] whose metrics, worst values, EIR and
/// TI maxima equal those of [`crate::calc::evaluate`], with empty grids, no TI positions and
/// no row echo. Only for deciding compliance fast; never returned to a user.
pub fn evaluate_metrics(scheme: &Scheme, needs: Needs) -> Evaluation {
    let rows = rows_of(scheme);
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
        // observers grouped by viewing direction share the window and the intensities
        let all_same_dir = observers
            .windows(2)
            .all(|w| w[0].direction == w[1].direction);
        let mut sums = vec![0.0f64; no];
        for (p, out) in vals.chunks_mut(stride.max(1)).enumerate() {
            let (x, y) = (xs[p / ny], ys[p % ny]);
            if all_same_dir && no > 0 {
                let sigma = observers[0].direction.sign();
                for row in &rows {
                    let h = row.h;
                    let (lo, hi) = if sigma > 0.0 {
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
                    let dy = y - row.y;
                    if let Some(lat) = rules.window_lateral_h
                        && dy.abs() > lat * h
                    {
                        continue;
                    }
                    let (k0, k1) = row.span(lo, hi);
                    let inv_h2 = 1.0 / (h * h);
                    sums.iter_mut().for_each(|s| *s = 0.0);
                    for k in k0..=k1 {
                        let dx = x - row.x(k);
                        let tan_eps = (dx * dx + dy * dy).sqrt() / h;
                        let mut i_cache: Option<f64> = None;
                        for (o, obs) in observers.iter().enumerate() {
                            let a = [x - obs.x, y - obs.y];
                            let beta = beta_deg(a, [-dx, -dy]);
                            let r = surface.r(beta, tan_eps);
                            if r == 0.0 {
                                continue;
                            }
                            let i = *i_cache.get_or_insert_with(|| row.intensity([dx, dy, -h]));
                            sums[o] += i * r;
                        }
                    }
                    for o in 0..no {
                        out[2 * o] += sums[o] * inv_h2 * row.f_init;
                        out[2 * o + 1] += sums[o] * inv_h2 * row.f_maint;
                    }
                }
            } else {
                let calc = Calculator::new(scheme);
                for (o, obs) in observers.iter().enumerate() {
                    let l = calc.luminance(surface, x, y, obs);
                    out[2 * o] = l[0];
                    out[2 * o + 1] = l[1];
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
                Some(ti_of(
                    &rows,
                    obs,
                    start,
                    ref_row.spec.height_m,
                    ti_step,
                    ti_positions,
                    lav,
                    &rules.ti,
                ))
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
        let eir = eir_of(scheme, &rows, si, &xs);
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
        let (metrics, metrics_initial) = strip_metrics(scheme, &rows, &xs, &ys, needs);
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
    rows: &[RowP<'_>],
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
                    let i = row.intensity([dx, dy, -h]);
                    if i > 0.0 {
                        let d2 = hd2 + h * h;
                        let d = d2.sqrt();
                        eh += i * h / (d2 * d);
                        ehs += i * (1.0 + h / d) / (4.0 * d2);
                    }
                    if needs.vertical && hv > 0.0 {
                        let iv = row.intensity([dx, dy, -hv]);
                        if iv > 0.0 {
                            let d2 = hd2 + hv * hv;
                            let d3 = d2 * d2.sqrt();
                            let bx = -dx;
                            let bl = hd2.sqrt();
                            scp += iv * (bl + bx) / d3;
                            scn += iv * (bl - bx) / d3;
                            if bx > 0.0 {
                                evp += iv * bx / d3;
                            } else {
                                evn += iv * (-bx) / d3;
                            }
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
fn eh_maint(rules: &crate::scheme::Rules, rows: &[RowP<'_>], x: f64, y: f64) -> f64 {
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
            let i = row.intensity([dx, dy, -h]);
            let d2 = hd2 + h * h;
            eh += i * h / (d2 * d2.sqrt());
        }
        out += eh * row.f_maint;
    }
    out
}

/// EIR per edge and SR (STANDARDS.md §5), as `calc::evaluate` forms them.
fn eir_of(scheme: &Scheme, rows: &[RowP<'_>], si: usize, xs: &[f64]) -> EirResult {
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
