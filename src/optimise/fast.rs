//! A grid-free evaluation for the optimiser: the same per-point quantities as
//! [`crate::calc::evaluate`] (STANDARDS.md §2–§5), reduced straight to the metrics that
//! compliance reads, without building grids, per-position TI reports or the informative
//! real-α luminance, and without inner parallelism (the optimiser parallelises across
//! layouts instead).
//!
//! Exactness: every value is computed with the evaluator's own formulas in the evaluator's
//! order of summation (per point: rows in scheme order, luminaires k ascending; per grid:
//! points x-major then y), so the metrics are bit-identical to those of the full evaluation.
//! `tests/optimise_fast.rs` compares every field; the optimiser still re-verifies every
//! returned option with the full evaluation.
//!
//! Reuse: the work is split into geometry-only **raw sums per row** ([`Raw`]: Σ I·r/H² per
//! luminance point and observer, k_age·Σ E_eye/θ² per TI position, Σ I·H/d³ … per illuminance
//! point) and a cheap **finish** that multiplies by each row's factors (f_Φ, f_Φ·MF) and adds
//! the rows in scheme order — exactly the evaluator's `sum · (1/H²) · f` accumulation. Layouts
//! that differ only in flux factors share one [`Raw`] (`search::score_group`). The intensity
//! towards a luminance point is computed once for all observers. The luminance part can be had
//! alone ([`Raw::luminance`], [`Raw::luminance_worst_maintained`]), and so can the TI part
//! ([`Raw::complete_ti`], [`Raw::ti_worst`]) before the EIR and illuminance rest: the
//! optimiser rejects layouts on each early (`search::LuminanceGate`, docs/OPTIMISE.md), and
//! the gate's verdict is exactly that of `compliance::assess` on the same figures (a
//! rejection is never re-verified).
//!
//! The kernels run compiled for AVX2 when the CPU has it ([`Isa`]; the same numbers, ≈ 7 %
//! faster): [`Raw::luminance`], [`Raw::complete_ti`] and the rest of [`Raw::complete`]
//! dispatch once per layout.
//!
//! The per-row intensity, r and angle look-ups are the evaluator's own
//! (`calc::quantities::{RowCalc, RLookup}`, `calc::frame::atan2_deg`, plan-azimuth β), not
//! copies, so a change of the evaluator's arithmetic cannot silently break the bit-identity.

use std::cell::Cell;

use crate::calc::Isa;
use crate::calc::evaluate::eir_points_and_lane_columns;
use crate::calc::evaluate::{ul_column, worst_of};
use crate::calc::frame::atan2_deg;
use crate::calc::metrics::{IlluminanceMetrics, LuminanceMetrics, ratio};
use crate::calc::quantities::{Calculator, RLookup, RowCalc};
use crate::calc::ti::{FTi, Sight, TiMax, row_veiling_sum};
use crate::calc::{
    CarriagewayResult, EirEdge, EirResult, Evaluation, Observer, ObserverResult, RulesUsed,
    StripIlluminance, TiResult, Worst, luminance_points_across, observers_of,
};
use crate::calc::{Grid, IlluminanceGrids};
use crate::scheme::{Direction, Scheme, State, centred_points, illuminance_n_across};

/// Which optional quantities are needed. Vertical-plane illuminances (E_sc, E_v) cost a
/// second intensity look-up per luminaire and are only needed by classes with E_sc,min /
/// E_v,min criteria; TI only by classes with a TI criterion. What is not computed is NaN
/// (E_sc, E_v) or absent (TI) in the evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Needs {
    pub vertical: bool,
    pub ti: bool,
    /// Strips (bit i = strip i, the first 64) whose illuminance grid nothing reads: no class
    /// and not a lit area of the energy indicators. Their metrics come out NaN.
    pub skip_strips: u64,
}

impl Needs {
    /// True when strip `i`'s illuminance is not needed.
    pub fn skips_strip(&self, i: usize) -> bool {
        i < 64 && self.skip_strips & (1 << i) != 0
    }
}

impl Default for Needs {
    fn default() -> Self {
        Self {
            vertical: true,
            ti: true,
            skip_strips: 0,
        }
    }
}

/// One row prepared once per layout: the evaluator's own row (attitude, restated intensity
/// look-up with the shared C cell), so every intensity is the evaluator's number.
type RowP<'a> = RowCalc<'a>;

/// Per-row factors (initial f_Φ, maintained f_Φ·MF) of a layout.
pub fn factors_of(scheme: &Scheme) -> Vec<(f64, f64)> {
    factors_with_flux(scheme, None)
}

/// [`factors_of`] of `scheme` with every row's flux factor set to `flux` when given (the
/// factors of a flux-factor variant, without building its scheme).
pub fn factors_with_flux(scheme: &Scheme, flux: Option<f64>) -> Vec<(f64, f64)> {
    scheme
        .rows
        .iter()
        .map(|r| {
            let f = flux.unwrap_or(r.spec.flux_factor);
            (f, f * r.spec.maintenance_factor)
        })
        .collect()
}

/// Luminance raw sums of one carriageway.
struct CwRaw {
    si: usize,
    observers: Vec<Observer>,
    /// The lane points across (`luminance_points_across`).
    ys: Vec<f64>,
    ny: usize,
    /// Per column across: whether it is an observer's Ul line (its lane centre).
    ul_lines: Vec<bool>,
    /// `[(p·no + o)·nr + r]` = Σ_k I·r · (1/H²) of row r.
    lum: Vec<f64>,
    /// The EIR points across (the carriageway's four strips) and for each the lane column
    /// with the same y, whose E_h raw sums are in `eh` (`eir_points_and_lane_columns`).
    eir_ys: Vec<f64>,
    eir_from_lum: Vec<Option<usize>>,
    /// `[p·nr + r]` = Σ_k I·H/d³ of row r at lane point p (empty when no EIR point is a lane
    /// point).
    eh: Vec<f64>,
}

/// The TI raw sums of a carriageway.
struct CwTi {
    /// `[(o·npos + i)·nr + r]` = k_age·Σ E_eye/θ² of row r (empty when TI is not needed).
    ti: Vec<f64>,
    npos: usize,
}

/// The rest of a carriageway: EIR raw sums.
struct CwRest {
    /// Four EIR strips (low out, low in, high in, high out): `[p·nr + r]` = Σ I·H/d³.
    eir: [Vec<f64>; 4],
    eir_w: f64,
}

/// Geometry-only sums of a layout, valid for any flux / maintenance factors of its rows.
pub struct Raw<'a> {
    scheme: &'a Scheme,
    calc: Calculator<'a>,
    xs: Vec<f64>,
    needs: Needs,
    cws: Vec<CwRaw>,
    /// Per carriageway, once [`Raw::complete_ti`] ran.
    ti: Option<Vec<CwTi>>,
    rest: Option<Rest>,
    /// Luminance points not computed yet ([`Raw::luminance_ul_lines`] leaves all but the Ul
    /// lines to [`Raw::luminance_rest`]).
    pending: Columns,
    /// The observer results of the last [`Raw::ti_worst`] with its factors, which
    /// [`Raw::finish`] takes instead of computing them again for the same factors.
    observed: Cell<Option<Observed>>,
}

/// Observer results per carriageway (with fTI) for the factors they were computed with.
type Observed = (Vec<(f64, f64)>, Vec<Vec<ObserverResult>>);

/// The same factors, bit for bit.
fn same_factors(a: &[(f64, f64)], b: &[(f64, f64)]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.0.to_bits() == y.0.to_bits() && x.1.to_bits() == y.1.to_bits())
}

struct Rest {
    cws: Vec<CwRest>,
    /// Per strip `[(p·nr + r)·6 + q]`, q = eh, ehs, esc+x, esc−x, ev+x, ev−x.
    strips: Vec<Vec<f64>>,
}

impl<'a> Raw<'a> {
    /// Prepare `scheme` and compute the luminance sums (STANDARDS.md §2, §4.4), as
    /// `Calculator::luminance_multi` forms them: per point and row, the intensity towards the
    /// point is looked up once for all observers, each observer sums I·r over its own window
    /// with k ascending, then the row's sum is scaled by 1/H².
    pub fn luminance(scheme: &'a Scheme, needs: Needs) -> Self {
        Self::luminance_on(Isa::detect(), scheme, needs)
    }

    /// [`Raw::luminance`] with the kernels compiled for `isa` (same numbers, see [`Isa`]).
    pub fn luminance_on(isa: Isa, scheme: &'a Scheme, needs: Needs) -> Self {
        #[cfg(target_arch = "x86_64")]
        if isa == Isa::Avx2 && Isa::has_avx2() {
            #[target_feature(enable = "avx2")]
            fn avx2<'s>(scheme: &'s Scheme, needs: Needs) -> Raw<'s> {
                Raw::luminance_impl(scheme, needs)
            }
            // SAFETY: the CPU has AVX2 (checked in the condition), the call's only requirement.
            return unsafe { avx2(scheme, needs) };
        }
        let _ = isa;
        Self::luminance_impl(scheme, needs)
    }

    #[inline(always)]
    fn luminance_impl(scheme: &'a Scheme, needs: Needs) -> Self {
        let mut raw = Self::prepare(scheme, needs);
        raw.luminance_columns(Columns::All);
        raw
    }

    /// The layout's calculator, field points and carriageways with their luminance sums
    /// still zero ([`Raw::luminance_columns`] fills them).
    fn prepare(scheme: &'a Scheme, needs: Needs) -> Self {
        let calc = Calculator::new(scheme);
        let field = scheme.field;
        let xs: Vec<f64> = (0..field.n).map(|i| field.x(i)).collect();
        let rules = &scheme.rules;
        let nr = calc.rows.len();
        let mut cws = Vec::new();
        for (si, strip) in scheme.carriageways() {
            if strip.surface.is_none() {
                continue;
            }
            let observers = observers_of(scheme, strip);
            let ys = luminance_points_across(strip, rules);
            let (ny, no) = (ys.len(), observers.len());
            let (eir_ys, eir_from_lum) = eir_points_and_lane_columns(strip, rules, &ys);
            let with_eh = eir_from_lum.iter().any(Option::is_some);
            let mut ul_lines = vec![false; ny];
            for col in observers.iter().filter_map(|o| ul_column(o, rules)) {
                if let Some(l) = ul_lines.get_mut(col) {
                    *l = true;
                }
            }
            cws.push(CwRaw {
                si,
                observers,
                ys,
                ny,
                lum: vec![0.0; xs.len() * ny * no * nr],
                ul_lines,
                eir_ys,
                eir_from_lum,
                eh: vec![0.0; if with_eh { xs.len() * ny * nr } else { 0 }],
            });
        }
        Raw {
            scheme,
            calc,
            xs,
            needs,
            cws,
            ti: None,
            rest: None,
            pending: Columns::All,
            observed: Cell::new(None),
        }
    }

    /// The luminance sums of the points in `cols` of every carriageway (each point's numbers
    /// do not depend on which other points are computed, or in which order).
    #[inline(always)]
    fn luminance_columns(&mut self, cols: Columns) {
        let scheme = self.scheme;
        let Raw { calc, xs, cws, .. } = self;
        for cw in cws.iter_mut() {
            let Some((_, surface)) = &scheme.strips[cw.si].surface else {
                continue;
            };
            let look = RLookup::new(surface, calc.lookup);
            luminance_points(calc, &scheme.rules, xs, &look, cw, cols);
        }
        self.pending = self.pending.after(cols);
    }

    /// Compute the TI, EIR and illuminance sums (once; later calls do nothing).
    pub fn complete(&mut self) {
        self.complete_on(Isa::detect())
    }

    /// [`Raw::complete`] with the kernels compiled for `isa` (same numbers, see [`Isa`]).
    pub fn complete_on(&mut self, isa: Isa) {
        self.complete_ti_on(isa);
        self.complete_rest_on(isa);
    }

    /// Compute the TI sums alone (once; later calls do nothing): enough for
    /// [`Raw::ti_worst`], the TI stage of the optimiser's early rejection.
    pub fn complete_ti(&mut self) {
        self.complete_ti_on(Isa::detect())
    }

    /// [`Raw::complete_ti`] with the kernels compiled for `isa` (same numbers, see [`Isa`]).
    pub fn complete_ti_on(&mut self, isa: Isa) {
        if self.ti.is_some() {
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if isa == Isa::Avx2 && Isa::has_avx2() {
            #[target_feature(enable = "avx2")]
            fn avx2(raw: &mut Raw<'_>) {
                raw.ti_impl()
            }
            // SAFETY: the CPU has AVX2 (checked in the condition), the call's only requirement.
            unsafe { avx2(self) };
            return;
        }
        let _ = isa;
        self.ti_impl()
    }

    /// The EIR and illuminance sums (once; later calls do nothing).
    fn complete_rest_on(&mut self, isa: Isa) {
        if self.rest.is_some() {
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if isa == Isa::Avx2 && Isa::has_avx2() {
            #[target_feature(enable = "avx2")]
            fn avx2(raw: &mut Raw<'_>) {
                raw.rest_impl()
            }
            // SAFETY: the CPU has AVX2 (checked in the condition), the call's only requirement.
            unsafe { avx2(self) };
            return;
        }
        let _ = isa;
        self.rest_impl()
    }

    /// TI raw sums per carriageway and observer (STANDARDS.md §4.6, §5); empty when TI is off
    /// or not needed.
    #[inline(always)]
    fn ti_impl(&mut self) {
        let scheme = self.scheme;
        let rules = &scheme.rules;
        let field = scheme.field;
        let nr = self.calc.rows.len();
        let ti_step = rules.ti.step_m.unwrap_or(field.d);
        let npos = rules.ti.positions.unwrap_or(field.n);
        let h_ref = scheme.rows[rules.reference_row].spec.height_m;
        let mut cws = Vec::with_capacity(self.cws.len());
        for cw in &self.cws {
            let ti = if rules.ti.enabled && self.needs.ti {
                let mut v = vec![0.0; cw.observers.len() * npos * nr];
                for (o, obs) in cw.observers.iter().enumerate() {
                    let start = match obs.direction {
                        Direction::PosX => field.x0,
                        Direction::NegX => field.x1(),
                    };
                    ti_raw(
                        &self.calc.rows,
                        obs,
                        start,
                        h_ref,
                        ti_step,
                        &rules.ti,
                        &mut v[o * npos * nr..(o + 1) * npos * nr],
                    );
                }
                v
            } else {
                Vec::new()
            };
            cws.push(CwTi { ti, npos });
        }
        self.ti = Some(cws);
    }

    /// EIR strips per carriageway (STANDARDS.md §5) and the illuminance grids of the strips
    /// something reads (§4).
    #[inline(always)]
    fn rest_impl(&mut self) {
        let scheme = self.scheme;
        let rules = &scheme.rules;
        let nr = self.calc.rows.len();
        let mut cws = Vec::with_capacity(self.cws.len());
        for cw in &self.cws {
            let strip = &scheme.strips[cw.si];
            let w = rules.eir_width_m(strip.width());
            let eir_ys = &cw.eir_ys;
            let n = eir_ys.len() / 4;
            // strip s (0 low out, 1 low in, 2 high in, 3 high out), as `calc::evaluate` forms
            // it: points x-major, E_h from the luminance pass where the point is a lane point.
            // Loops, not closures: these were two large closures, which the compiler did not
            // inline into the AVX2 twin this body is inlined into, so their kernels ran the
            // baseline build (ARCHITECTURE.md, the AVX2 dispatch).
            let mut eir: [Vec<f64>; 4] = Default::default();
            for (s, v) in eir.iter_mut().enumerate() {
                v.reserve_exact(self.xs.len() * n * nr);
                for (i, &x) in self.xs.iter().enumerate() {
                    let across = cw.eir_from_lum[s * n..(s + 1) * n].iter();
                    for (&y, lane) in eir_ys[s * n..(s + 1) * n].iter().zip(across) {
                        for (ri, row) in self.calc.rows.iter().enumerate() {
                            v.push(match lane {
                                Some(j) => cw.eh[(i * cw.ny + j) * nr + ri],
                                None => row.eh_sum(rules, x, y).unwrap_or(0.0),
                            });
                        }
                    }
                }
            }
            cws.push(CwRest { eir, eir_w: w });
        }
        let mut strips = Vec::with_capacity(scheme.strips.len());
        for (si, strip) in scheme.strips.iter().enumerate() {
            if self.needs.skips_strip(si) {
                strips.push(Vec::new());
                continue;
            }
            let ys = centred_points(
                strip.y0,
                strip.width(),
                illuminance_n_across(strip.width(), rules),
            );
            strips.push(strip_raw(
                scheme,
                &self.calc.rows,
                &self.xs,
                &ys,
                self.needs.vertical,
            ));
        }
        self.rest = Some(Rest { cws, strips });
    }

    /// Luminance figures per carriageway and observer for `factors` (maintained, initial),
    /// as `calc::evaluate` forms them (rows added in order: Σ_r raw_r·f_r).
    fn lum_metrics(
        &self,
        c: usize,
        factors: &[(f64, f64)],
    ) -> Vec<(LuminanceMetrics, LuminanceMetrics)> {
        debug_assert_eq!(self.pending, Columns::None, "luminance points left");
        let cw = &self.cws[c];
        let rules = &self.scheme.rules;
        let nr = self.calc.rows.len();
        let no = cw.observers.len();
        let (nx, ny) = (self.xs.len(), cw.ny);
        let mut out = Vec::with_capacity(no);
        let mut li = vec![0.0; nx * ny];
        let mut lm = vec![0.0; nx * ny];
        for (o, obs) in cw.observers.iter().enumerate() {
            for p in 0..nx * ny {
                let (mut a, mut b) = (0.0, 0.0);
                let base = (p * no + o) * nr;
                for (r, f) in factors.iter().enumerate() {
                    let v = cw.lum[base + r];
                    a += v * f.0;
                    b += v * f.1;
                }
                li[p] = a;
                lm[p] = b;
            }
            let ul_col = ul_column(obs, rules);
            out.push((
                lum_metrics(&lm, nx, ny, ul_col),
                lum_metrics(&li, nx, ny, ul_col),
            ));
        }
        out
    }

    /// The observers of carriageway `c` with their luminance figures `m` (maintained,
    /// initial) and, once [`Raw::complete_ti`] ran, their fTI (`moving_observer_ti`, with the
    /// L̄ of the state the TI rules name).
    fn observer_results(
        &self,
        c: usize,
        m: Vec<(LuminanceMetrics, LuminanceMetrics)>,
        factors: &[(f64, f64)],
    ) -> Vec<ObserverResult> {
        let rules = &self.scheme.rules;
        let nr = self.calc.rows.len();
        let ti = self.ti.as_ref().map(|t| &t[c]).filter(|t| !t.ti.is_empty());
        m.into_iter()
            .zip(&self.cws[c].observers)
            .enumerate()
            .map(|(o, ((metrics, metrics_initial), obs))| {
                let ti = ti.map(|t| {
                    let lav = match rules.ti.state {
                        State::Initial => metrics_initial.lav,
                        State::Maintained => metrics.lav,
                    };
                    ti_finish(
                        &t.ti[o * t.npos * nr..(o + 1) * t.npos * nr],
                        t.npos,
                        factors,
                        lav,
                        rules.ti.state,
                    )
                });
                observer_result(*obs, metrics, metrics_initial, ti)
            })
            .collect()
    }

    /// Worst luminance values of every carriageway (no TI, no EIR) — enough to decide the
    /// luminance criteria. Index = position among the evaluated carriageways.
    pub fn luminance_worst(&self, factors: &[(f64, f64)]) -> Vec<(usize, Worst)> {
        (0..self.cws.len())
            .map(|c| {
                let m = self.lum_metrics(c, factors);
                let obs: Vec<ObserverResult> = m
                    .into_iter()
                    .zip(&self.cws[c].observers)
                    .map(|((m, mi), o)| observer_result(*o, m, mi, None))
                    .collect();
                (self.cws[c].si, worst_of(&obs))
            })
            .collect()
    }

    /// The full grid-free [`Evaluation`] for `factors` (call [`Raw::complete`] first, else
    /// TI, EIR and illuminance come out empty).
    pub fn finish(&self, factors: &[(f64, f64)]) -> Evaluation {
        let scheme = self.scheme;
        let rules = &scheme.rules;
        let field = scheme.field;
        let nr = self.calc.rows.len();
        let mut carriageways = Vec::with_capacity(self.cws.len());
        let mut observed = self
            .observed
            .take()
            .filter(|(f, _)| same_factors(f, factors))
            .map(|(_, r)| r);
        for (c, cw) in self.cws.iter().enumerate() {
            let strip = &scheme.strips[cw.si];
            let rest = self.rest.as_ref().map(|r| &r.cws[c]);
            let results = match observed.as_mut() {
                Some(o) => std::mem::take(&mut o[c]),
                None => self.observer_results(c, self.lum_metrics(c, factors), factors),
            };
            let worst = worst_of(&results);
            let eir = match rest {
                Some(rc) => eir_finish(scheme, cw.si, rc, factors),
                None => empty_eir(strip),
            };
            carriageways.push(CarriagewayResult {
                strip: cw.si,
                id: strip.id.clone(),
                surface: strip
                    .surface
                    .as_ref()
                    .map(|(n, _)| n.clone())
                    .unwrap_or_default(),
                observers: results,
                worst,
                eir,
            });
        }
        let mut strips = Vec::new();
        if let Some(rest) = &self.rest {
            for (si, strip) in scheme.strips.iter().enumerate() {
                let (metrics, metrics_initial) = if self.needs.skips_strip(si) {
                    (IlluminanceMetrics::nan(), IlluminanceMetrics::nan())
                } else {
                    strip_finish(&rest.strips[si], nr, factors, self.needs.vertical)
                };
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
        }
        Evaluation {
            conventions: crate::calc::CONVENTIONS,
            rules: RulesUsed {
                rules: rules.clone(),
                field_x0: field.x0,
                field_length_m: field.length,
                n: field.n,
                d_m: field.d,
                ti_step_m: rules.ti.step_m.unwrap_or(field.d),
                ti_positions: rules.ti.positions.unwrap_or(field.n),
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
}

fn observer_result(
    observer: Observer,
    metrics: LuminanceMetrics,
    metrics_initial: LuminanceMetrics,
    ti: Option<TiResult>,
) -> ObserverResult {
    ObserverResult {
        observer,
        grid: Grid::default(),
        grid_initial: Grid::default(),
        grid_real_alpha: None,
        metrics,
        metrics_initial,
        ti,
    }
}

fn empty_eir(strip: &crate::scheme::Strip) -> EirResult {
    let e = |y| EirEdge {
        edge_y: y,
        width_m: 0.0,
        e_outside: f64::NAN,
        e_inside: f64::NAN,
        eir: f64::NAN,
        adjacent_strip: None,
        adjacent_class: None,
    };
    EirResult {
        low_y: e(strip.y0),
        high_y: e(strip.y1),
        sr: f64::NAN,
    }
}

/// Grid-free evaluation of `scheme` with its own factors: an [`Evaluation`] whose metrics,
/// worst values, EIR and TI maxima equal those of [`crate::calc::evaluate`], with empty grids,
/// no TI positions and no row echo. Only for deciding compliance fast.
pub fn evaluate_metrics(scheme: &Scheme, needs: Needs) -> Evaluation {
    evaluate_metrics_on(Isa::detect(), scheme, needs)
}

/// [`evaluate_metrics`] with the kernels compiled for `isa` (same numbers, see [`Isa`]).
pub fn evaluate_metrics_on(isa: Isa, scheme: &Scheme, needs: Needs) -> Evaluation {
    let mut raw = Raw::luminance_on(isa, scheme, needs);
    raw.complete_on(isa);
    raw.finish(&factors_of(scheme))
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

/// `LuminanceMetrics::of` on a flat x-major grid.
fn lum_metrics(vals: &[f64], nx: usize, ny: usize, ul_col: Option<usize>) -> LuminanceMetrics {
    let mut a = Acc::new();
    for &v in &vals[..nx * ny] {
        a.push(v);
    }
    let lav = a.mean();
    let lmin = a.min();
    let ul = ul_col.map(|j| ul_of_line(nx, |i| vals[i * ny + j]));
    LuminanceMetrics {
        lav,
        lmin,
        lmax: a.max,
        uo: ratio(lmin, lav),
        ul,
    }
}

/// Raw TI sums of one observer (STANDARDS.md §4.6, §5): positions, screening and θ range of
/// `calc::ti::veiling_luminance`; `out[i·nr + r]` = k_age·Σ_k E_eye,k/θ_k² of row r.
#[inline(always)]
fn ti_raw(
    rows: &[RowP<'_>],
    obs: &Observer,
    field_start: f64,
    h_ref: f64,
    step: f64,
    rules: &crate::scheme::TiRules,
    out: &mut [f64],
) {
    let nr = rows.len();
    let npos = out.len() / nr.max(1);
    let sigma = obs.direction.sign();
    let first = field_start - sigma * rules.first_position_factor * (h_ref - obs.z);
    let sight = Sight::new(sigma, rules);
    let k_age = sight.k_age();
    for i in 0..npos {
        let eye = Observer {
            x: first + sigma * step * i as f64,
            ..*obs
        };
        for (ri, row) in rows.iter().enumerate() {
            let (sum, _) = row_veiling_sum(row, &eye, &sight, rules, |_, _| {});
            out[i * nr + ri] = k_age * sum;
        }
    }
}

/// Maximum fTI over the positions (`moving_observer_ti`), L_v = Σ_r raw_r·f_r.
fn ti_finish(raw: &[f64], npos: usize, factors: &[(f64, f64)], lav: f64, state: State) -> TiResult {
    let nr = factors.len();
    let (fti, mut best) = (FTi::new(lav), TiMax::new());
    for i in 0..npos {
        let mut lv = 0.0;
        for (r, f) in factors.iter().enumerate() {
            let f = match state {
                State::Initial => f.0,
                State::Maintained => f.1,
            };
            lv += raw[i * nr + r] * f;
        }
        best.add(i, fti.of(lv), lv);
    }
    TiResult {
        ti: best.ti,
        lv: best.lv,
        lav,
        state,
        positions: Vec::new(),
    }
}

/// EIR per edge and SR (STANDARDS.md §5) from the raw E_h sums, as `calc::evaluate` forms
/// them (maintained: Σ_r eh_r·f_Φ·MF, mean over the strip's points).
fn eir_finish(scheme: &Scheme, si: usize, rc: &CwRest, factors: &[(f64, f64)]) -> EirResult {
    let strip = &scheme.strips[si];
    let nr = factors.len();
    let mean = |raw: &[f64]| -> f64 {
        let np = raw.len() / nr.max(1);
        let mut s = 0.0;
        for p in 0..np {
            let mut v = 0.0;
            for (r, f) in factors.iter().enumerate() {
                v += raw[p * nr + r] * f.1;
            }
            s += v;
        }
        s / np.max(1) as f64
    };
    let lo_out = mean(&rc.eir[0]);
    let lo_in = mean(&rc.eir[1]);
    let hi_in = mean(&rc.eir[2]);
    let hi_out = mean(&rc.eir[3]);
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
            width_m: rc.eir_w,
            e_outside: lo_out,
            e_inside: lo_in,
            eir: ratio(lo_out, lo_in),
            adjacent_strip: la,
            adjacent_class: lc,
        },
        high_y: EirEdge {
            edge_y: strip.y1,
            width_m: rc.eir_w,
            e_outside: hi_out,
            e_inside: hi_in,
            eir: ratio(hi_out, hi_in),
            adjacent_strip: ha,
            adjacent_class: hc,
        },
        sr: ratio(lo_out + hi_out, lo_in + hi_in),
    }
}

/// Raw illuminance sums of one strip (`Calculator::illuminance` per row, before the factor).
#[inline(always)]
fn strip_raw(
    scheme: &Scheme,
    rows: &[RowP<'_>],
    xs: &[f64],
    ys: &[f64],
    vertical: bool,
) -> Vec<f64> {
    let rules = &scheme.rules;
    let mut v = Vec::with_capacity(xs.len() * ys.len() * rows.len() * 6);
    for &x in xs {
        for &y in ys {
            for row in rows {
                let q = row.illuminance_sums(rules, x, y, vertical);
                v.extend_from_slice(&q.unwrap_or([0.0; 6]));
            }
        }
    }
    v
}

/// Illuminance metrics [maintained, initial] of one strip (`IlluminanceGrids::metrics`).
fn strip_finish(
    raw: &[f64],
    nr: usize,
    factors: &[(f64, f64)],
    vertical: bool,
) -> (IlluminanceMetrics, IlluminanceMetrics) {
    let pi = std::f64::consts::PI;
    let np = raw.len() / (6 * nr.max(1));
    let mut acc = [[Acc::new(); 6]; 2];
    for p in 0..np {
        let mut out = [[0.0f64; 6]; 2];
        for (r, f) in factors.iter().enumerate() {
            let q = &raw[(p * nr + r) * 6..(p * nr + r) * 6 + 6];
            for (s, f) in [(0usize, f.0), (1usize, f.1)] {
                out[s][0] += q[0] * f;
                out[s][1] += q[1] * f;
                out[s][2] += q[2] * f / pi;
                out[s][3] += q[3] * f / pi;
                out[s][4] += q[4] * f;
                out[s][5] += q[5] * f;
            }
        }
        for s in 0..2 {
            for q in 0..6 {
                acc[s][q].push(out[s][q]);
            }
        }
    }
    let m = |a: &[Acc; 6]| {
        let eav = a[0].mean();
        let emin = a[0].min();
        let ehs_av = a[1].mean();
        let ehs_min = a[1].min();
        let (scp, scn, evp, evn) = if vertical {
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

// ---- Early rejection (the optimiser's search::LuminanceGate, docs/OPTIMISE.md), kept apart
// from the kernels above.

impl Raw<'_> {
    /// The worst values of every carriageway with fTI (call [`Raw::complete_ti`] first) and
    /// without EIR, as [`Raw::finish`] gives them: the same `lum_metrics`, `ti_finish` and
    /// `worst_of`. Index = position among the evaluated carriageways.
    pub fn ti_worst(&self, factors: &[(f64, f64)]) -> Vec<(usize, Worst)> {
        let results: Vec<Vec<ObserverResult>> = (0..self.cws.len())
            .map(|c| self.observer_results(c, self.lum_metrics(c, factors), factors))
            .collect();
        let worst = results
            .iter()
            .zip(&self.cws)
            .map(|(r, cw)| (cw.si, worst_of(r)))
            .collect();
        if self.ti.is_some() {
            self.observed.set(Some((factors.to_vec(), results)));
        }
        worst
    }

    /// The maintained worst L̄, Uo and Ul of every carriageway, as [`Raw::luminance_worst`] and
    /// [`Raw::finish`] give them, without the initial-state figures that compliance does not
    /// read: each point's Σ_r raw_r·f_Φ·MF in the same order (rows ascending), the same
    /// `lum_metrics` and `worst_of`. The TI fields are `None`.
    pub fn luminance_worst_maintained(&self, factors: &[(f64, f64)]) -> Vec<(usize, Worst)> {
        debug_assert_eq!(self.pending, Columns::None, "luminance points left");
        let rules = &self.scheme.rules;
        let nr = self.calc.rows.len();
        let mut lm = Vec::new();
        let mut out = Vec::with_capacity(self.cws.len());
        for cw in &self.cws {
            let no = cw.observers.len();
            let (nx, ny) = (self.xs.len(), cw.ny);
            lm.resize(nx * ny, 0.0);
            let mut obs = Vec::with_capacity(no);
            for (o, ob) in cw.observers.iter().enumerate() {
                for (p, l) in lm.iter_mut().enumerate() {
                    let base = (p * no + o) * nr;
                    let mut b = 0.0;
                    for (r, f) in factors.iter().enumerate() {
                        b += cw.lum[base + r] * f.1;
                    }
                    *l = b;
                }
                let ul_col = ul_column(ob, rules);
                let m = lum_metrics(&lm, nx, ny, ul_col);
                obs.push(observer_result(*ob, m, m, None));
            }
            out.push((cw.si, worst_of(&obs)));
        }
        out
    }
}

/// Which luminance points a pass computes: all of them, the Ul lines (each observer's lane
/// centre, the points Ul reads; STANDARDS.md §4.5), or the points off those lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Columns {
    All,
    UlLines,
    OffUlLines,
    /// Nothing (what is pending once every point is computed).
    None,
}

impl Columns {
    fn takes(self, on_ul_line: bool) -> bool {
        match self {
            Columns::All => true,
            Columns::UlLines => on_ul_line,
            Columns::OffUlLines => !on_ul_line,
            Columns::None => false,
        }
    }

    /// What is still pending after a pass over `done` (passes never overlap).
    fn after(self, done: Columns) -> Columns {
        match (self, done) {
            (_, Columns::All) => Columns::None,
            (Columns::All, Columns::UlLines) => Columns::OffUlLines,
            (Columns::All, Columns::OffUlLines) => Columns::UlLines,
            (Columns::UlLines, Columns::UlLines) | (Columns::OffUlLines, Columns::OffUlLines) => {
                Columns::None
            }
            (p, _) => p,
        }
    }
}

/// The luminance kernel (`RowCalc::luminance_row`) at the points of one carriageway whose
/// column `cols` takes: per point, each observer's plan azimuth towards it, then per row the
/// observers' Σ I·r · (1/H²) and, when EIR points are lane points, the row's E_h sum.
#[inline(always)]
fn luminance_points(
    calc: &Calculator<'_>,
    rules: &crate::scheme::Rules,
    xs: &[f64],
    look: &RLookup<'_>,
    cw: &mut CwRaw,
    cols: Columns,
) {
    let nr = calc.rows.len();
    let CwRaw {
        observers,
        ys,
        ny,
        lum,
        ul_lines,
        eir_from_lum,
        eh,
        ..
    } = cw;
    let (ny, no) = (*ny, observers.len());
    let with_eh = eir_from_lum.iter().any(Option::is_some);
    let mut sums = vec![[0.0f64; 2]; no];
    let mut span = vec![(0i64, -1i64); no];
    let mut phi_a = vec![0.0f64; no];
    for p in 0..xs.len() * ny {
        if !cols.takes(ul_lines[p % ny]) {
            continue;
        }
        let (x, y) = (xs[p / ny], ys[p % ny]);
        for (o, ob) in observers.iter().enumerate() {
            phi_a[o] = atan2_deg(y - ob.y, x - ob.x);
        }
        for (ri, row) in calc.rows.iter().enumerate() {
            sums.fill([0.0; 2]);
            let (computed, e) = row.luminance_row(
                look,
                rules,
                (x, y),
                observers,
                &mut span,
                (&phi_a, &[], false),
                &mut sums,
                with_eh,
            );
            if with_eh {
                eh[p * nr + ri] = e.unwrap_or(0.0);
            }
            if !computed {
                continue;
            }
            let inv_h2 = 1.0 / (row.h * row.h);
            for o in 0..no {
                lum[(p * no + o) * nr + ri] = sums[o][0] * inv_h2;
            }
        }
    }
}

// Ul first: the luminance pass in two parts, the Ul lines before the rest
// (docs/OPTIMISE.md, "Ul lines first").

impl<'a> Raw<'a> {
    /// [`Raw::luminance`] for the points of the Ul lines only (each observer's lane-centre
    /// line, the points its Ul reads); [`Raw::luminance_rest`] computes the others. Every
    /// point gets the number the whole pass gives it.
    pub fn luminance_ul_lines(scheme: &'a Scheme, needs: Needs) -> Self {
        Self::luminance_ul_lines_on(Isa::detect(), scheme, needs)
    }

    /// [`Raw::luminance_ul_lines`] with the kernels compiled for `isa` (same numbers).
    pub fn luminance_ul_lines_on(isa: Isa, scheme: &'a Scheme, needs: Needs) -> Self {
        let mut raw = Self::prepare(scheme, needs);
        raw.luminance_columns_on(isa, Columns::UlLines);
        raw
    }

    /// The luminance points [`Raw::luminance_ul_lines`] left (nothing when every point is
    /// computed already).
    pub fn luminance_rest(&mut self) {
        self.luminance_rest_on(Isa::detect())
    }

    /// [`Raw::luminance_rest`] with the kernels compiled for `isa` (same numbers).
    pub fn luminance_rest_on(&mut self, isa: Isa) {
        let pending = self.pending;
        self.luminance_columns_on(isa, pending);
    }

    fn luminance_columns_on(&mut self, isa: Isa, cols: Columns) {
        if cols == Columns::None {
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if isa == Isa::Avx2 && Isa::has_avx2() {
            #[target_feature(enable = "avx2")]
            fn avx2(raw: &mut Raw<'_>, cols: Columns) {
                raw.luminance_columns(cols)
            }
            // SAFETY: the CPU has AVX2 (checked in the condition), the call's only requirement.
            return unsafe { avx2(self, cols) };
        }
        let _ = isa;
        self.luminance_columns(cols)
    }

    /// The maintained worst Ul of every carriageway (the other [`Worst`] fields are not
    /// computed: L̄ and Uo 0, TI `None`), from the Ul lines alone: each line point's
    /// Σ_r raw_r·f_Φ·MF in the same order as [`Raw::luminance_worst_maintained`], the same
    /// minimum and maximum along the line and the same `worst_of`, so the same number.
    pub fn ul_worst_maintained(&self, factors: &[(f64, f64)]) -> Vec<(usize, Worst)> {
        let rules = &self.scheme.rules;
        let nr = self.calc.rows.len();
        let nx = self.xs.len();
        let mut out = Vec::with_capacity(self.cws.len());
        for cw in &self.cws {
            let no = cw.observers.len();
            let mut obs = Vec::with_capacity(no);
            for (o, ob) in cw.observers.iter().enumerate() {
                let ul = ul_column(ob, rules).map(|j| {
                    ul_of_line(nx, |i| {
                        let base = ((i * cw.ny + j) * no + o) * nr;
                        let mut b = 0.0;
                        for (r, f) in factors.iter().enumerate() {
                            b += cw.lum[base + r] * f.1;
                        }
                        b
                    })
                });
                let m = LuminanceMetrics {
                    lav: f64::INFINITY,
                    lmin: 0.0,
                    lmax: 0.0,
                    uo: f64::INFINITY,
                    ul,
                };
                obs.push(observer_result(*ob, m, m, None));
            }
            out.push((cw.si, worst_of(&obs)));
        }
        out
    }
}

/// Ul of one line of `nx` points (`value(i)` = L at point i): L_min / L_max as
/// `lum_metrics` forms it.
#[inline]
fn ul_of_line(nx: usize, value: impl Fn(usize) -> f64) -> f64 {
    let (mut mn, mut mx) = (f64::INFINITY, 0.0f64);
    for i in 0..nx {
        let v = value(i);
        mn = mn.min(v);
        mx = mx.max(v);
    }
    ratio(if mn.is_finite() { mn } else { 0.0 }, mx)
}
