//! Threshold increment fTI with the moving observer (STANDARDS.md §4.6, §5).

use std::sync::atomic::{AtomicBool, Ordering};

use crate::calc::Isa;
use crate::calc::frame::{atan2_deg_lanes, atan2_deg_lanes_first_quadrant};
use crate::calc::isa::on_isa;
use crate::calc::quantities::{BLOCK_MAX, Calculator, Observer, RowCalc, lanes4};
use crate::scheme::{Screening, State, TiRules};

/// Luminaires per block of the TI kernel: the lanes of the other kernels' blocks.
const B: usize = BLOCK_MAX;

/// Age factor of the veiling-luminance formula: 9.86·(1 + (A/66.4)⁴) (STANDARDS.md §5, [H]);
/// 10.0019 at the default age of 23 years.
pub fn age_factor(age_years: f64) -> f64 {
    9.86 * (1.0 + (age_years / 66.4).powi(4))
}

/// fTI in % (STANDARDS.md §5, EN 13201-3:2015 / CIE 140:2019): 65·L_v/L̄^0.8 for L̄ ≤ 5 cd/m²,
/// 95·L_v/L̄^1.05 above. 0 when L_v = 0; None when L̄ = 0 but L_v > 0 (undefined).
pub fn f_ti(lv: f64, lav: f64) -> Option<f64> {
    FTi::new(lav).of(lv)
}

/// [`f_ti`] for one L̄ and many L_v (the positions of a moving observer): the power of L̄
/// taken once, the same operations per L_v, so the same numbers.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FTi {
    /// (65, L̄^0.8) or (95, L̄^1.05); None when L̄ is 0, negative or NaN.
    scale: Option<(f64, f64)>,
}

impl FTi {
    pub(crate) fn new(lav: f64) -> Self {
        let scale = if lav.is_nan() || lav <= 0.0 {
            None
        } else if lav <= 5.0 {
            Some((65.0, lav.powf(0.8)))
        } else {
            Some((95.0, lav.powf(1.05)))
        };
        Self { scale }
    }

    pub(crate) fn of(&self, lv: f64) -> Option<f64> {
        if lv <= 0.0 {
            return Some(0.0);
        }
        let (k, p) = self.scale?;
        Some(k * lv / p)
    }
}

/// The moving observer's fTI over its positions (STANDARDS.md §4.6): the maximum, None as
/// soon as one position has none, and the L_v where it was reached (the first position's
/// when no later one is higher). Shared by the evaluator and the optimiser's scorer.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TiMax {
    pub ti: Option<f64>,
    pub lv: f64,
}

impl TiMax {
    pub(crate) fn new() -> Self {
        Self {
            ti: Some(0.0),
            lv: 0.0,
        }
    }

    /// Position `i` with veiling luminance `lv` and fTI `ti`.
    pub(crate) fn add(&mut self, i: usize, ti: Option<f64>, lv: f64) {
        self.ti = match (self.ti, ti) {
            (None, _) | (_, None) => None,
            (Some(a), Some(b)) => {
                if b > a || i == 0 {
                    self.lv = lv;
                    Some(b)
                } else {
                    Some(a)
                }
            }
        };
    }
}

/// A luminaire by row index and index k within the row, with its position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuminaireRef {
    pub row: usize,
    pub k: i64,
    pub x: f64,
    pub y: f64,
}

/// One observer position of the moving TI observer.
#[derive(Debug, Clone, PartialEq)]
pub struct TiPosition {
    /// Eye position, m.
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// Veiling luminance L_v, cd/m².
    pub lv: f64,
    /// fTI at this position, %.
    pub ti: Option<f64>,
    /// Luminaires ahead within the distance limit but hidden by the screen.
    pub screened: Vec<LuminaireRef>,
    /// Luminaires counted (not screened, θ in range).
    pub counted: usize,
}

/// TI of one observer lane.
#[derive(Debug, Clone, PartialEq)]
pub struct TiResult {
    /// Maximum fTI over the positions, %; None when undefined (L̄ = 0 with L_v > 0).
    pub ti: Option<f64>,
    /// L_v at the position giving the maximum, cd/m².
    pub lv: f64,
    /// L̄ used (of the observer's own luminance grid, in `state`).
    pub lav: f64,
    pub state: State,
    pub positions: Vec<TiPosition>,
}

/// Veiling luminance L_v (cd/m²) at eye `e` looking along the road in `obs.direction`, 1° (rule)
/// below horizontal: L_v = Σ k_age·E_eye,k/θ_k², E_eye = I·cos θ/d², θ in degrees, only
/// θ_min ≤ θ ≤ θ_max, luminaires ahead up to the distance limit, screened ones excluded
/// (STANDARDS.md §4.6, §5; TESTCASES T4.21).
#[inline(always)]
pub fn veiling_luminance(
    calc: &Calculator<'_>,
    obs: &Observer,
    rules: &TiRules,
    state: State,
    screened: &mut Vec<LuminaireRef>,
) -> (f64, usize) {
    let sight = Sight::new(obs.direction.sign(), rules);
    veiling_luminance_in(calc, obs, rules, state, &sight, screened)
}

/// [`veiling_luminance`] with the line of sight given (the same for every position of a
/// moving observer).
#[inline(always)]
fn veiling_luminance_in(
    calc: &Calculator<'_>,
    obs: &Observer,
    rules: &TiRules,
    state: State,
    sight: &Sight,
    screened: &mut Vec<LuminaireRef>,
) -> (f64, usize) {
    let k_age = sight.k_age();
    let mut lv = 0.0;
    let mut counted = 0;
    for (ri, row) in calc.rows.iter().enumerate() {
        let (sum, n) = row_veiling_sum(row, obs, sight, rules, |k, x| {
            screened.push(LuminaireRef {
                row: ri,
                k,
                x,
                y: row.y,
            })
        });
        counted += n;
        lv += k_age * sum * row.factor(state);
    }
    (lv, counted)
}

/// The eye's line of sight, shared by every row: unit vector `sight_down_deg` below the
/// horizontal in the viewing direction σ (±1), tan of the screening angle (STANDARDS.md
/// §4.6), and the age factor k_age of the rules (§5).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sight {
    sigma: f64,
    s: [f64; 3],
    tan_screen: f64,
    k_age: f64,
}

impl Sight {
    /// The age factor k_age of the rules (STANDARDS.md §5).
    pub(crate) fn k_age(&self) -> f64 {
        self.k_age
    }

    pub(crate) fn new(sigma: f64, rules: &TiRules) -> Self {
        let (sd, cd) = rules.sight_down_deg.to_radians().sin_cos();
        Self {
            sigma,
            s: [sigma * cd, 0.0, -sd],
            tan_screen: rules.screen_angle_deg.to_radians().tan(),
            k_age: age_factor(rules.age_years),
        }
    }
}

/// Σ_k E_eye,k/θ_k² of one row for the eye at `eye` (STANDARDS.md §4.6, §5): luminaires ahead
/// within `max_distance_m`, k ascending; screened ones are reported to `screened(k, x)` and
/// skipped, θ outside [θ_min, θ_max] skipped. Returns the sum (before k_age and the row
/// factor) and the number counted. The one kernel of the evaluator and the optimiser's scorer.
///
/// First each luminaire's visibility (ahead, not screened; the screened reported), then the
/// geometry and terms of the visible ones in blocks. The visible ones are consecutive in k
/// for every rule (ahead and the screen tests are monotone in k along a row: x_k, the
/// distance ahead and the products and roots of it are monotone under rounding), and then a
/// block's geometry goes in whole lanes; where they are not (no rule of today), they are
/// gathered one by one. The same luminaires, operations and order either way.
#[inline(always)]
pub(crate) fn row_veiling_sum(
    row: &RowCalc<'_>,
    eye: &Observer,
    sight: &Sight,
    rules: &TiRules,
    screened: impl FnMut(i64, f64),
) -> (f64, usize) {
    row_veiling_sum_in::<false>(row, eye, sight, rules, screened)
}

/// [`row_veiling_sum`]; `GATHER` takes the one-by-one path even for consecutive luminaires
/// (for the test that the two agree).
#[inline(always)]
fn row_veiling_sum_in<const GATHER: bool>(
    row: &RowCalc<'_>,
    eye: &Observer,
    sight: &Sight,
    rules: &TiRules,
    mut screened: impl FnMut(i64, f64),
) -> (f64, usize) {
    let (lo, hi) = if sight.sigma > 0.0 {
        (eye.x, eye.x + rules.max_distance_m)
    } else {
        (eye.x - rules.max_distance_m, eye.x)
    };
    let (k0, k1) = row.span(lo, hi);
    let view = View {
        row,
        eye,
        sight,
        dy: row.y - eye.y,
        dz: row.h - eye.z,
    };
    let (mut first, mut last, mut n) = (0i64, -1i64, 0i64);
    for kj in k0..=k1 {
        match view.visibility(kj, rules.screening) {
            Visibility::Behind => {}
            Visibility::Screened(lx) => screened(kj, lx),
            Visibility::Seen => {
                if n == 0 {
                    first = kj;
                }
                last = kj;
                n += 1;
            }
        }
    }
    let mut acc = (0.0, 0);
    if !GATHER && last - first + 1 == n {
        let mut k = first;
        while k <= last {
            let m = ((last - k + 1) as usize).min(B);
            let g = view.consecutive(k, m);
            view.add_terms(&g, rules, &mut acc);
            k += m as i64;
        }
    } else {
        let mut g = Geometry::empty();
        for kj in first..=last {
            if matches!(view.visibility(kj, rules.screening), Visibility::Seen) {
                let j = g.m;
                view.put(&mut g, j, kj);
                g.m += 1;
                if g.m == B {
                    view.add_terms(&g, rules, &mut acc);
                    g = Geometry::empty();
                }
            }
        }
        if g.m > 0 {
            view.add_terms(&g, rules, &mut acc);
        }
    }
    acc
}

/// A row seen from one eye: the eye's line of sight, and the row's offsets from the eye
/// across (`dy`) and up (`dz`), m.
struct View<'r, 'a> {
    row: &'r RowCalc<'a>,
    eye: &'r Observer,
    sight: &'r Sight,
    dy: f64,
    dz: f64,
}

/// Where a luminaire is for the eye (STANDARDS.md §4.6): behind (or level with) it, ahead
/// but hidden by the screen (with its x), or seen.
enum Visibility {
    Behind,
    Screened(f64),
    Seen,
}

/// The geometry of up to [`B`] seen luminaires
/// (lanes 0..m): dx, squared distance d², w·s and |w × s| with the line of sight s (for θ),
/// horizontal distance. Lanes past m hold pairs whose angles are not read (the empty
/// geometry's, or the luminaires that follow; an irregular pair takes the arc tangent's exact
/// fallback, lane by lane).
struct Geometry {
    m: usize,
    dxs: [f64; B],
    dots: [f64; B],
    d2s: [f64; B],
    crs: [f64; B],
    hds: [f64; B],
}

impl Geometry {
    /// No luminaire; the lanes hold the pairs (0, 1), (−dy, 1) and (0, dz) of the arc
    /// tangents (regular unless dz = 0, when the exact fallback takes them).
    fn empty() -> Self {
        Geometry {
            m: 0,
            dxs: [-1.0; B],
            dots: [1.0; B],
            d2s: [0.0; B],
            crs: [0.0; B],
            hds: [0.0; B],
        }
    }
}

impl View<'_, '_> {
    /// Luminaire k's visibility: ahead when σ·(x_k − x_eye) > 0, hidden when the screen of
    /// `screening` covers it.
    #[inline(always)]
    fn visibility(&self, kj: i64, screening: Screening) -> Visibility {
        let lx = self.row.x(kj);
        let ahead = self.sight.sigma * (lx - self.eye.x);
        if ahead <= 0.0 {
            return Visibility::Behind;
        }
        let dx = lx - self.eye.x;
        let tan_screen = self.sight.tan_screen;
        let hidden = match screening {
            Screening::TransversePlane => self.dz > tan_screen * ahead,
            Screening::TrueElevation => self.dz > tan_screen * (dx * dx + self.dy * self.dy).sqrt(),
        };
        if hidden {
            Visibility::Screened(lx)
        } else {
            Visibility::Seen
        }
    }

    /// Luminaire k's geometry into lane `j` of `g`.
    #[inline(always)]
    fn put(&self, g: &mut Geometry, j: usize, kj: i64) {
        let (s, dy, dz) = (self.sight.s, self.dy, self.dz);
        let dx = self.row.x(kj) - self.eye.x;
        let w = [dx, dy, dz];
        let cx = w[1] * s[2] - w[2] * s[1];
        let cy = w[2] * s[0] - w[0] * s[2];
        let cz = w[0] * s[1] - w[1] * s[0];
        g.dxs[j] = dx;
        g.d2s[j] = dx * dx + dy * dy + dz * dz;
        g.dots[j] = w[0] * s[0] + w[1] * s[1] + w[2] * s[2];
        g.crs[j] = (cx * cx + cy * cy + cz * cz).sqrt();
        g.hds[j] = (dx * dx + dy * dy).sqrt();
    }

    /// The geometry of the m consecutive luminaires from k, in whole steps of four lanes
    /// (vector arithmetic, no one-by-one rest): the lanes past m up to the next multiple of
    /// four get the luminaires that follow (their values are not read).
    #[inline(always)]
    fn consecutive(&self, k: i64, m: usize) -> Geometry {
        let mut g = Geometry::empty();
        g.m = m;
        for q in 0..B / 4 {
            let j = 4 * q;
            if j >= m {
                break;
            }
            for j in j..j + 4 {
                self.put(&mut g, j, k + j as i64);
            }
        }
        g
    }

    /// Adds the terms E_eye/θ² of the luminaires of `g` to `acc` (sum, number counted), in
    /// lane order: θ to the line of sight and the luminaire's plan azimuth and γ towards the
    /// eye four luminaires per call and one kind of angle per call (full-width vector
    /// arithmetic), the intensities, then E_eye/θ² = I·cos θ/(d²·θ²) with cos θ = dot/d, one
    /// division, θ outside [θ_min, θ_max] as a select. A term left out is +0, and sum + 0 =
    /// sum (a sum that started at +0 is never −0 in round to nearest): the same number as
    /// adding only the luminaires seen.
    #[inline(always)]
    fn add_terms(&self, g: &Geometry, rules: &TiRules, acc: &mut (f64, usize)) {
        let (row, m, dy, dz) = (self.row, g.m, self.dy, self.dz);
        let (mut th, mut ph, mut ga) = ([0.0; B], [0.0; B], [0.0; B]);
        for q in 0..B / 4 {
            let j = 4 * q;
            if j >= m {
                break;
            }
            let neg = |v: [f64; 4]| v.map(|x| -x);
            [th[j], th[j + 1], th[j + 2], th[j + 3]] =
                atan2_deg_lanes(lanes4(&g.crs, j), lanes4(&g.dots, j));
            [ph[j], ph[j + 1], ph[j + 2], ph[j + 3]] =
                atan2_deg_lanes([-dy; 4], neg(lanes4(&g.dxs, j)));
            // a luminaire above the eye (the usual case) has its γ in the first quadrant
            [ga[j], ga[j + 1], ga[j + 2], ga[j + 3]] = if dz > 0.0 {
                atan2_deg_lanes_first_quadrant(lanes4(&g.hds, j), [dz; 4])
            } else {
                atan2_deg_lanes(lanes4(&g.hds, j), [dz; 4])
            };
        }
        let seen = |theta: f64| !(theta < rules.theta_min_deg || theta > rules.theta_max_deg);
        // an untilted row's intensities four per call, a tilted one's one by one
        let ii = if row.untilted {
            row.plan_intensities_of(m, &ph, &ga)
        } else {
            let mut ii = [0.0; B];
            for j in (0..m).filter(|&j| seen(th[j])) {
                ii[j] = row.intensity([-g.dxs[j], -dy, -dz]);
            }
            ii
        };
        for q in 0..B / 4 {
            let j = 4 * q;
            if j >= m {
                break;
            }
            let (t, i, dot, d2) = (
                lanes4(&th, j),
                lanes4(&ii, j),
                lanes4(&g.dots, j),
                lanes4(&g.d2s, j),
            );
            let mut term = [0.0; 4];
            for l in 0..4 {
                term[l] = i[l] * dot[l] / (d2[l] * d2[l].sqrt() * (t[l] * t[l]));
            }
            for l in 0..(m - j).min(4) {
                let is_seen = seen(t[l]);
                acc.0 += if is_seen { term[l] } else { 0.0 };
                acc.1 += is_seen as usize;
            }
        }
    }
}

/// Where the moving TI observer goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiPath {
    /// Field start in the viewing direction (x of the reference row's first luminaire), m.
    pub field_start: f64,
    /// Mounting height of the reference row, m.
    pub h_ref: f64,
    /// Step between positions, m, and number of positions.
    pub step: f64,
    pub positions: usize,
}

/// The moving TI observer in the lane of `obs` (STANDARDS.md §4.6): first position
/// `factor`·(H_ref − eye) before the field start (in the viewing direction), then `positions`
/// steps of `step`; fTI = maximum over the positions, with L̄ = `lav`.
pub fn moving_observer_ti(
    calc: &Calculator<'_>,
    obs: &Observer,
    path: TiPath,
    lav: f64,
    rules: &TiRules,
) -> TiResult {
    let never = AtomicBool::new(false);
    moving_observer_ti_with(calc, obs, path, lav, rules, &never)
        .expect("a flag that is never set does not cancel")
}

/// [`moving_observer_ti`] that stops (None) as soon as `cancel` is set: the flag is read
/// before every observer position.
pub fn moving_observer_ti_with(
    calc: &Calculator<'_>,
    obs: &Observer,
    path: TiPath,
    lav: f64,
    rules: &TiRules,
    cancel: &AtomicBool,
) -> Option<TiResult> {
    moving_observer_ti_on(Isa::detect(), calc, obs, path, lav, rules, cancel)
}

/// [`moving_observer_ti_with`] with each position's veiling luminance compiled for `isa`
/// (the same numbers, see [`Isa`]).
pub fn moving_observer_ti_on(
    isa: Isa,
    calc: &Calculator<'_>,
    obs: &Observer,
    path: TiPath,
    lav: f64,
    rules: &TiRules,
    cancel: &AtomicBool,
) -> Option<TiResult> {
    let TiPath {
        field_start,
        h_ref,
        step,
        positions,
    } = path;
    let sigma = obs.direction.sign();
    let first = field_start - sigma * rules.first_position_factor * (h_ref - obs.z);
    // the whole path in one call compiled for `isa` (not one call per position)
    let (out, best, best_lv) = on_isa!(isa, (
        calc: &Calculator<'_> = calc,
        obs: &Observer = obs,
        rules: &TiRules = rules,
        cancel: &AtomicBool = cancel,
        first: f64 = first,
        step: f64 = step,
        positions: usize = positions,
        lav: f64 = lav,
    ) -> Option<(Vec<TiPosition>, Option<f64>, f64)> {
        ti_positions(calc, obs, rules, cancel, (first, step, positions), lav)
    })?;
    Some(TiResult {
        ti: best,
        lv: best_lv,
        lav,
        state: rules.state,
        positions: out,
    })
}

/// The positions of [`moving_observer_ti_on`]: the eye at `first` + σ·`step`·i for
/// i < `positions`, each position's veiling luminance and TI, and the maximum TI (None as
/// soon as one position has none) with its L_v; None when `cancel` is set (read before
/// every position).
#[inline(always)]
fn ti_positions(
    calc: &Calculator<'_>,
    obs: &Observer,
    rules: &TiRules,
    cancel: &AtomicBool,
    (first, step, positions): (f64, f64, usize),
    lav: f64,
) -> Option<(Vec<TiPosition>, Option<f64>, f64)> {
    let sigma = obs.direction.sign();
    let (sight, fti) = (Sight::new(sigma, rules), FTi::new(lav));
    let mut out = Vec::with_capacity(positions);
    let mut best = TiMax::new();
    for i in 0..positions {
        if cancel.load(Ordering::Relaxed) {
            return None;
        }
        let x = first + sigma * step * i as f64;
        let eye = Observer { x, ..*obs };
        let mut screened = Vec::new();
        let (lv, counted) =
            veiling_luminance_in(calc, &eye, rules, rules.state, &sight, &mut screened);
        let ti = fti.of(lv);
        best.add(i, ti, lv);
        out.push(TiPosition {
            x,
            y: obs.y,
            z: obs.z,
            lv,
            ti,
            screened,
            counted,
        });
    }
    Some((out, best.ti, best.lv))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photometry::Photometry;
    use crate::scheme::{Direction, RowSpec, Rules, Scheme, SchemeSpec, StripSpec};
    use std::sync::Arc;

    /// One row of cos-distribution luminaires (H 10 m, S 30 m, from x = 0 over a 7 m road),
    /// tilted by `tilt` degrees, for the TI geometry.
    fn scheme(tilt: f64) -> Scheme {
        let p = Photometry::analytic("cos", |_, g| 1000.0 * g.to_radians().cos().max(0.0));
        let mut row = RowSpec::new(Arc::new(p), 0.0, 30.0, 10.0);
        row.tilt_deg = tilt;
        Scheme::new(SchemeSpec {
            profile: vec![StripSpec::carriageway("c", 7.0, 2, "R3")],
            rows: vec![row],
            rules: Rules::default(),
            ..Default::default()
        })
        .unwrap()
    }

    /// Eyes along and across the road, below and above the luminaires (dz of both signs),
    /// looking both ways, with both screening rules and screen angles of both signs.
    fn cases() -> Vec<(Observer, TiRules)> {
        let mut out = Vec::new();
        let mut seed = 99u64;
        for i in 0..300 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            let direction = if i % 2 == 0 {
                Direction::PosX
            } else {
                Direction::NegX
            };
            let eye = Observer {
                x: -200.0 + 600.0 * u,
                y: 1.75 + 3.5 * (i % 3) as f64 / 2.0,
                z: [1.5, 10.0, 12.0][i % 3],
                direction,
                lane: None,
            };
            let rules = TiRules {
                screening: if i % 4 < 2 {
                    Screening::TransversePlane
                } else {
                    Screening::TrueElevation
                },
                screen_angle_deg: [20.0, 0.0, -30.0, 89.0, 45.0][i % 5],
                max_distance_m: [500.0, 95.0, 1000.0][i % 3],
                ..TiRules::default()
            };
            out.push((eye, rules));
        }
        out
    }

    /// The luminaires seen (ahead, not screened) are consecutive in k for every case, so
    /// that `row_veiling_sum` takes the whole-lane path.
    #[test]
    fn seen_luminaires_are_consecutive() {
        let s = scheme(0.0);
        let calc = Calculator::new(&s);
        let row = &calc.rows[0];
        let mut any_screened = false;
        for (eye, rules) in cases() {
            let sight = Sight::new(eye.direction.sign(), &rules);
            let view = View {
                row,
                eye: &eye,
                sight: &sight,
                dy: row.y - eye.y,
                dz: row.h - eye.z,
            };
            let (k0, k1) = row.span(eye.x - 2000.0, eye.x + 2000.0);
            let seen: Vec<i64> = (k0..=k1)
                .filter(|&k| {
                    let v = view.visibility(k, rules.screening);
                    any_screened |= matches!(v, Visibility::Screened(_));
                    matches!(v, Visibility::Seen)
                })
                .collect();
            assert!(
                seen.windows(2).all(|w| w[1] == w[0] + 1),
                "{eye:?} {rules:?}: {seen:?}"
            );
        }
        assert!(any_screened, "the cases screen some luminaires");
    }

    /// The one-by-one path gives the sums, counts and screened luminaires of the whole-lane
    /// path bit for bit, untilted and tilted rows alike.
    #[test]
    fn gathered_blocks_equal_consecutive_blocks() {
        for tilt in [0.0, 15.0] {
            let s = scheme(tilt);
            let calc = Calculator::new(&s);
            let row = &calc.rows[0];
            let mut counted = 0;
            for (eye, rules) in cases() {
                let sight = Sight::new(eye.direction.sign(), &rules);
                let (mut sa, mut sb) = (Vec::new(), Vec::new());
                let a =
                    row_veiling_sum_in::<false>(row, &eye, &sight, &rules, |k, x| sa.push((k, x)));
                let b =
                    row_veiling_sum_in::<true>(row, &eye, &sight, &rules, |k, x| sb.push((k, x)));
                assert_eq!(
                    (a.0.to_bits(), a.1),
                    (b.0.to_bits(), b.1),
                    "{eye:?} {rules:?}"
                );
                assert_eq!(sa, sb);
                counted += a.1;
            }
            assert!(counted > 1000, "tilt {tilt}: {counted} luminaires counted");
        }
    }
}
