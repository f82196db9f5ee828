//! Quality characteristics from grids (STANDARDS.md §5). Sequential reductions in a fixed
//! order, so results are bit-identical whatever the thread count.

/// A grid of values: the value at (x[i], y[j]) is `values[i·ny + j]` ([`Grid::at`]), x-major.
/// One flat vector, not one per x: an evaluation builds some 25 grids, and a vector per grid
/// row was a tenth of the standard case's time in the allocator.
/// The coordinate vectors are shared between the grids of one area (`Arc`), not copied.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Grid {
    pub x: std::sync::Arc<[f64]>,
    pub y: std::sync::Arc<[f64]>,
    pub values: Vec<f64>,
}

impl Grid {
    /// The value at (x[i], y[j]).
    #[inline]
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.values[i * self.y.len() + j]
    }
    /// The values at x[i], for every y (one slice per x, in x order).
    pub fn rows(&self) -> impl Iterator<Item = &[f64]> + '_ {
        self.values.chunks(self.y.len().max(1))
    }
    /// Arithmetic mean over all points (0 for an empty grid).
    pub fn mean(&self) -> f64 {
        let (mut s, mut n) = (0.0, 0usize);
        for v in &self.values {
            s += v;
            n += 1;
        }
        if n == 0 { 0.0 } else { s / n as f64 }
    }
    /// Minimum (0 for an empty grid).
    pub fn min(&self) -> f64 {
        let m = self.values.iter().copied().fold(f64::INFINITY, f64::min);
        if m.is_finite() { m } else { 0.0 }
    }
    pub fn max(&self) -> f64 {
        self.values.iter().copied().fold(0.0, f64::max)
    }
    /// Column j (all x at y[j]).
    pub fn column(&self, j: usize) -> impl Iterator<Item = f64> + '_ {
        self.rows().map(move |r| r[j])
    }
}

/// min / mean, 0 when the mean is 0 (no light, no NaN).
pub fn ratio(num: f64, den: f64) -> f64 {
    if den > 0.0 { num / den } else { 0.0 }
}

/// Luminance figures of one observer (STANDARDS.md §5): L̄, Uo = L_min/L̄ over the carriageway,
/// Ul = L_min/L_max along the centre line of the observer's lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuminanceMetrics {
    pub lav: f64,
    pub lmin: f64,
    pub lmax: f64,
    pub uo: f64,
    /// None when the observer stands in no lane of this carriageway.
    pub ul: Option<f64>,
}

impl LuminanceMetrics {
    /// `ul_column`: index of the lane-centre column of the observer's lane.
    pub fn of(g: &Grid, ul_column: Option<usize>) -> Self {
        let lav = g.mean();
        let lmin = g.min();
        let lmax = g.max();
        let ul = ul_column.map(|j| {
            let (mut mn, mut mx) = (f64::INFINITY, 0.0f64);
            for v in g.column(j) {
                mn = mn.min(v);
                mx = mx.max(v);
            }
            ratio(if mn.is_finite() { mn } else { 0.0 }, mx)
        });
        Self {
            lav,
            lmin,
            lmax,
            uo: ratio(lmin, lav),
            ul,
        }
    }
}

/// Illuminance figures of one strip (STANDARDS.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IlluminanceMetrics {
    pub eav: f64,
    pub emin: f64,
    pub emax: f64,
    /// Emin / Ē.
    pub uo: f64,
    pub ehs_av: f64,
    pub ehs_min: f64,
    pub ehs_uo: f64,
    /// Minimum E_sc with the curved face towards +x, towards −x, and of both.
    pub esc_min_facing_pos_x: f64,
    pub esc_min_facing_neg_x: f64,
    pub esc_min: f64,
    /// Minimum E_v on planes facing +x, −x, and of both.
    pub ev_min_facing_pos_x: f64,
    pub ev_min_facing_neg_x: f64,
    pub ev_min: f64,
}

/// Grids of all illuminances of one strip in one state.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IlluminanceGrids {
    pub eh: Grid,
    pub ehs: Grid,
    pub esc_facing_pos_x: Grid,
    pub esc_facing_neg_x: Grid,
    pub ev_facing_pos_x: Grid,
    pub ev_facing_neg_x: Grid,
}

/// Sums, minima and maximum of one state's point illuminances, accumulated in point order
/// (so the means are the sums in grid order over n, as [`IlluminanceGrids::metrics`]).
struct PointFold {
    n: usize,
    eh_sum: f64,
    eh_min: f64,
    eh_max: f64,
    ehs_sum: f64,
    ehs_min: f64,
    /// Minima of E_sc facing +x, −x and E_v facing +x, −x.
    vertical_min: [f64; 4],
}

/// `m.min(v)` for a running minimum m that is never NaN (it starts at +∞ and only takes
/// values v that are smaller): a NaN v keeps m, as `f64::min` does. One `minsd` instead
/// of `f64::min`'s NaN fix-up, once per point and figure. Equal values keep m: the two
/// differ only for m = ±0, v = ∓0, and the illuminance sums start at +0 and add
/// non-negative terms, so they are never −0.
#[inline(always)]
fn lower(m: f64, v: f64) -> f64 {
    if v < m { v } else { m }
}

/// `m.max(v)` for a running maximum that is never NaN (see [`lower`]).
#[inline(always)]
fn higher(m: f64, v: f64) -> f64 {
    if v > m { v } else { m }
}

impl PointFold {
    /// One pass over the points (the figures of [`IlluminanceMetrics::of_points`]).
    fn of(pts: &[crate::calc::PointIlluminance], s: usize) -> Self {
        let inf = f64::INFINITY;
        let mut f = PointFold {
            n: pts.len(),
            eh_sum: 0.0,
            eh_min: inf,
            eh_max: 0.0,
            ehs_sum: 0.0,
            ehs_min: inf,
            vertical_min: [inf; 4],
        };
        for p in pts {
            f.eh_sum += p.eh[s];
            f.eh_min = lower(f.eh_min, p.eh[s]);
            f.eh_max = higher(f.eh_max, p.eh[s]);
            f.ehs_sum += p.ehs[s];
            f.ehs_min = lower(f.ehs_min, p.ehs[s]);
            let v = [
                p.esc_facing_pos_x[s],
                p.esc_facing_neg_x[s],
                p.ev_facing_pos_x[s],
                p.ev_facing_neg_x[s],
            ];
            for (m, v) in f.vertical_min.iter_mut().zip(v) {
                *m = lower(*m, v);
            }
        }
        if f.n == 0 {
            // no points: every figure 0 (means and minima alike)
            f.eh_min = 0.0;
            f.ehs_min = 0.0;
            f.vertical_min = [0.0; 4];
        }
        f
    }

    /// Mean of a sum over the points (0 when there are none).
    fn mean(&self, sum: f64) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            sum / self.n as f64
        }
    }
}

impl IlluminanceMetrics {
    /// Every figure NaN: a strip whose illuminance was not computed (the optimiser's scorer
    /// skips strips nothing reads).
    pub fn nan() -> Self {
        let n = f64::NAN;
        Self {
            eav: n,
            emin: n,
            emax: n,
            uo: n,
            ehs_av: n,
            ehs_min: n,
            ehs_uo: n,
            esc_min_facing_pos_x: n,
            esc_min_facing_neg_x: n,
            esc_min: n,
            ev_min_facing_pos_x: n,
            ev_min_facing_neg_x: n,
            ev_min: n,
        }
    }

    /// Figures straight from the point values (grid order), state `s` (0 initial,
    /// 1 maintained) — the same numbers as [`IlluminanceGrids::metrics`] on the grids.
    pub fn of_points(pts: &[crate::calc::PointIlluminance], s: usize) -> Self {
        let f = PointFold::of(pts, s);
        Self::of_figures(
            [f.mean(f.eh_sum), f.eh_min, f.eh_max],
            [f.mean(f.ehs_sum), f.ehs_min],
            f.vertical_min,
        )
    }

    /// The figures from the measured ones, [Ē, E_min, E_max], [Ē_hs, E_hs,min] and the
    /// minima [E_sc +x, E_sc −x, E_v +x, E_v −x]: the uniformities and the minima over
    /// both facings derived here, once for the point and the grid paths.
    fn of_figures(
        [eav, emin, emax]: [f64; 3],
        [ehs_av, ehs_min]: [f64; 2],
        [scp, scn, evp, evn]: [f64; 4],
    ) -> Self {
        IlluminanceMetrics {
            eav,
            emin,
            emax,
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
    }
}

impl IlluminanceGrids {
    pub fn metrics(&self) -> IlluminanceMetrics {
        IlluminanceMetrics::of_figures(
            [self.eh.mean(), self.eh.min(), self.eh.max()],
            [self.ehs.mean(), self.ehs.min()],
            [
                self.esc_facing_pos_x.min(),
                self.esc_facing_neg_x.min(),
                self.ev_facing_pos_x.min(),
                self.ev_facing_neg_x.min(),
            ],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calc::PointIlluminance;

    /// The one-pass figures of the points equal the grids' figures bit for bit, for both
    /// states, with point values that make the order of the sums matter, and with no point.
    #[test]
    fn point_figures_equal_the_grid_figures() {
        let pts: Vec<PointIlluminance> = (0..37)
            .map(|i| {
                let v = |k: u32| {
                    let t = (i as f64 * 0.618_033_988_7 + k as f64 * 0.414_213_562).fract();
                    t * 10f64.powi(i % 7 - 3) + if i % 11 == 0 { 1e9 } else { 0.0 }
                };
                PointIlluminance {
                    eh: [v(0), v(1)],
                    ehs: [v(2), v(3)],
                    esc_facing_pos_x: [v(4), v(5)],
                    esc_facing_neg_x: [v(6), v(7)],
                    ev_facing_pos_x: [v(8), v(9)],
                    ev_facing_neg_x: [v(10), if i == 5 { 0.0 } else { v(11) }],
                }
            })
            .collect();
        for pts in [&pts[..], &pts[..1], &[]] {
            for s in 0..2 {
                let (xs, ys): (std::sync::Arc<[f64]>, std::sync::Arc<[f64]>) =
                    ((0..pts.len()).map(|i| i as f64).collect(), [0.0].into());
                let grid = |f: fn(&PointIlluminance) -> [f64; 2]| Grid {
                    x: xs.clone(),
                    y: ys.clone(),
                    values: pts.iter().map(|p| f(p)[s]).collect(),
                };
                let grids = IlluminanceGrids {
                    eh: grid(|p| p.eh),
                    ehs: grid(|p| p.ehs),
                    esc_facing_pos_x: grid(|p| p.esc_facing_pos_x),
                    esc_facing_neg_x: grid(|p| p.esc_facing_neg_x),
                    ev_facing_pos_x: grid(|p| p.ev_facing_pos_x),
                    ev_facing_neg_x: grid(|p| p.ev_facing_neg_x),
                };
                let (a, b) = (IlluminanceMetrics::of_points(pts, s), grids.metrics());
                assert_eq!(
                    format!("{a:?}"),
                    format!("{b:?}"),
                    "{} points, state {s}",
                    pts.len()
                );
                assert_eq!(a, b);
            }
        }
    }
}
