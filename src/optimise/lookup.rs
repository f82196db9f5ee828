//! Look-ups of the optimiser's hot loop that return exactly what the engine's look-ups return
//! ([`crate::photometry::IntensityTable::intensity`], [`crate::surface::RTable::r`]) for the
//! arguments the evaluator passes (C in [0°, 360°] from `Attitude::c_gamma`, β in [0°, 180°]
//! from `beta_deg`), with the C wrap done by a compare instead of `%` and the r-table
//! interval found through a bucket index instead of a binary search. Same arithmetic on the
//! same nodes, so the results are bit-identical; `tests/optimise_fast.rs` compares them.

use crate::photometry::IntensityTable;
use crate::surface::{RTable, Surface};

/// `uniform_step` of the photometry model (an equidistant axis gets O(1) location).
fn uniform_step(v: &[f64]) -> Option<f64> {
    if v.len() < 2 {
        return None;
    }
    let step = (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64;
    if step <= 0.0 {
        return None;
    }
    let ok = v
        .iter()
        .enumerate()
        .all(|(i, &x)| (x - (v[0] + step * i as f64)).abs() <= 1e-9 * step.max(1.0));
    ok.then_some(step)
}

/// Bilinear I(C, γ) on one intensity table (STANDARDS.md §3.2).
#[derive(Debug, Clone)]
pub struct FastI<'a> {
    c: &'a [f64],
    g: &'a [f64],
    cd: &'a [f64],
    c_step: Option<f64>,
    g_step: Option<f64>,
    g0: f64,
    g_last: f64,
}

#[inline(always)]
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a * (1.0 - t) + b * t
}

#[inline(always)]
fn locate_i(axis: &[f64], step: Option<f64>, x: f64) -> (usize, f64) {
    let n = axis.len();
    let i = match step {
        Some(s) => (((x - axis[0]) / s) as usize).min(n - 2),
        None => axis
            .partition_point(|&a| a <= x)
            .saturating_sub(1)
            .min(n - 2),
    };
    let (a, b) = (axis[i], axis[i + 1]);
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    (i, t)
}

impl<'a> FastI<'a> {
    pub fn new(t: &'a IntensityTable) -> Self {
        let g = t.gamma_angles();
        Self {
            c: t.c_angles(),
            g,
            cd: t.values(),
            c_step: uniform_step(t.c_angles()),
            g_step: if g[0] == 0.0 { uniform_step(g) } else { None },
            g0: g[0],
            g_last: g[g.len() - 1],
        }
    }

    /// I(C, γ), cd, for C in [0°, 360°] (any other C is wrapped exactly like `c % 360`).
    #[inline]
    pub fn intensity(&self, c_deg: f64, gamma_deg: f64) -> f64 {
        let ng = self.g.len();
        if !(gamma_deg >= self.g0 - 1e-9 && gamma_deg <= self.g_last + 1e-9) {
            return 0.0;
        }
        let gamma_deg = gamma_deg.clamp(self.g0, self.g_last);
        let mut c = if (0.0..360.0).contains(&c_deg) {
            c_deg
        } else {
            c_deg % 360.0
        };
        if c < 0.0 {
            c += 360.0;
        }
        if !c.is_finite() {
            return 0.0;
        }
        let (ic, tc) = locate_i(self.c, self.c_step, c);
        if ng == 1 {
            return lerp(self.cd[ic], self.cd[ic + 1], tc);
        }
        let (ig, tg) = locate_i(self.g, self.g_step, gamma_deg);
        let base0 = ic * ng + ig;
        let base1 = base0 + ng;
        let i00 = self.cd[base0];
        let i01 = self.cd[base0 + 1];
        let i10 = self.cd[base1];
        let i11 = self.cd[base1 + 1];
        lerp(lerp(i00, i01, tg), lerp(i10, i11, tg), tc)
    }
}

/// An axis with a bucket index: the interval of x is found in O(1) on average.
#[derive(Debug, Clone)]
struct Axis<'a> {
    v: &'a [f64],
    first: f64,
    inv_q: f64,
    start: Vec<usize>,
}

const BUCKETS: usize = 512;

impl<'a> Axis<'a> {
    fn new(v: &'a [f64]) -> Self {
        let n = v.len();
        let first = v[0];
        let span = v[n - 1] - first;
        let inv_q = if span > 0.0 {
            BUCKETS as f64 / span
        } else {
            0.0
        };
        let start = (0..=BUCKETS)
            .map(|b| {
                let x = first + b as f64 / inv_q.max(f64::MIN_POSITIVE);
                v.partition_point(|&a| a <= x).saturating_sub(1)
            })
            .collect();
        Self {
            v,
            first,
            inv_q,
            start,
        }
    }

    /// `rtable::locate`: largest i with v[i] ≤ x (0 if none), at most n − 2, and the fraction.
    #[inline(always)]
    fn locate(&self, x: f64) -> (usize, f64) {
        let v = self.v;
        let n = v.len();
        if n == 1 {
            return (0, 0.0);
        }
        let b = ((x - self.first) * self.inv_q).clamp(0.0, BUCKETS as f64) as usize;
        let mut i = self.start[b.min(BUCKETS)];
        while i > 0 && v[i] > x {
            i -= 1;
        }
        while i + 1 < n && v[i + 1] <= x {
            i += 1;
        }
        let i = i.min(n - 2);
        let (a, c) = (v[i], v[i + 1]);
        (i, ((x - a) / (c - a)).clamp(0.0, 1.0))
    }
}

/// r(β, tan ε) at α = 1° (the reference plane, undefined cells 0), bilinear.
#[derive(Debug, Clone)]
pub enum FastR<'a> {
    Table {
        tan: Axis<'a>,
        beta: Axis<'a>,
        r: &'a [f64],
        tan_last: f64,
        beta_first: f64,
        beta_last: f64,
    },
    Other(&'a Surface),
}

impl<'a> FastR<'a> {
    pub fn new(s: &'a Surface) -> Self {
        match s {
            Surface::Table(t) => Self::table(t),
            _ => FastR::Other(s),
        }
    }

    fn table(t: &'a RTable) -> Self {
        let (ta, ba) = (t.tan_eps(), t.beta());
        FastR::Table {
            tan: Axis::new(ta),
            beta: Axis::new(ba),
            r: &t.reference_plane().r,
            tan_last: ta[ta.len() - 1],
            beta_first: ba[0],
            beta_last: ba[ba.len() - 1],
        }
    }

    /// r in sr⁻¹ for β in [0°, 180°] (other β folded like `fold_beta`).
    #[inline]
    pub fn r(&self, beta_deg: f64, tan_eps: f64) -> f64 {
        match self {
            FastR::Other(s) => s.r(beta_deg, tan_eps),
            FastR::Table {
                tan,
                beta,
                r,
                tan_last,
                beta_first,
                beta_last,
            } => {
                if tan_eps.is_nan()
                    || tan_eps < 0.0
                    || tan_eps > tan_last + 1e-12
                    || !beta_deg.is_finite()
                {
                    return 0.0;
                }
                let folded = if (0.0..=180.0).contains(&beta_deg) {
                    beta_deg
                } else {
                    crate::surface::rtable::fold_beta(beta_deg)
                };
                let b = folded.clamp(*beta_first, *beta_last);
                let t = tan_eps.max(tan.first);
                let nb = beta.v.len();
                let (it, ft) = tan.locate(t);
                let (ib, fb) = beta.locate(b);
                let ib1 = (ib + 1).min(nb - 1);
                let r00 = r[it * nb + ib];
                let r01 = r[it * nb + ib1];
                let r10 = r[(it + 1) * nb + ib];
                let r11 = r[(it + 1) * nb + ib1];
                let a = r00 + (r01 - r00) * fb;
                let c = r10 + (r11 - r10) * fb;
                a + (c - a) * ft
            }
        }
    }
}
