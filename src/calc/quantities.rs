//! Photometric quantities at a point (STANDARDS.md §2) on the hot path: no allocation, the
//! luminaire window of each row found by index arithmetic (`k_span`), not by scanning.

use crate::calc::frame::{Attitude, beta_deg};
use crate::photometry::Photometry;
use crate::scheme::{Direction, Scheme, State, k_span};
use crate::surface::Surface;

/// An observer for luminance (eye position, viewing direction along the road).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observer {
    pub x: f64,
    pub y: f64,
    /// Eye height above the road, m.
    pub z: f64,
    pub direction: Direction,
    /// Lane (index within its carriageway) the observer stands in, if any.
    pub lane: Option<usize>,
}

/// One row prepared for evaluation.
#[derive(Debug, Clone)]
pub(crate) struct RowCalc<'a> {
    pub phot: &'a Photometry,
    pub att: Attitude,
    pub spec: &'a crate::scheme::RowSpec,
    pub y: f64,
    pub h: f64,
    /// Factor on the rated intensity: initial (f_Φ) and maintained (f_Φ·MF).
    pub f_init: f64,
    pub f_maint: f64,
}

impl<'a> RowCalc<'a> {
    #[inline]
    pub fn x(&self, k: i64) -> f64 {
        self.spec.x_offset_m + k as f64 * self.spec.spacing_m
    }
    #[inline]
    pub fn span(&self, lo: f64, hi: f64) -> (i64, i64) {
        k_span(self.spec, lo, hi)
    }
    /// Rated intensity (cd) towards direction v = P − L.
    #[inline]
    pub fn intensity(&self, v: [f64; 3]) -> f64 {
        let (c, g) = self.att.c_gamma(v);
        self.phot.intensity(c, g)
    }
    #[inline]
    pub fn factor(&self, s: State) -> f64 {
        match s {
            State::Initial => self.f_init,
            State::Maintained => self.f_maint,
        }
    }
}

/// Illuminances at one point, each as [initial, maintained], lx.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PointIlluminance {
    /// Horizontal E_h at the road.
    pub eh: [f64; 2],
    /// Hemispherical E_hs at the road.
    pub ehs: [f64; 2],
    /// Semi-cylindrical E_sc at the vertical-plane height, curved face towards +x / −x.
    pub esc_facing_pos_x: [f64; 2],
    pub esc_facing_neg_x: [f64; 2],
    /// Vertical E_v at that height, plane normal +x / −x.
    pub ev_facing_pos_x: [f64; 2],
    pub ev_facing_neg_x: [f64; 2],
}

/// A scheme prepared for point calculations (rows' attitude vectors, factors).
/// Build once, then call the per-point functions as often as needed.
pub struct Calculator<'a> {
    pub(crate) scheme: &'a Scheme,
    pub(crate) rows: Vec<RowCalc<'a>>,
}

impl<'a> Calculator<'a> {
    pub fn new(scheme: &'a Scheme) -> Self {
        let rows = scheme
            .rows
            .iter()
            .map(|r| RowCalc {
                phot: &r.spec.photometry,
                att: Attitude::new(r.rotation_deg, r.tilt_delta_deg),
                spec: &r.spec,
                y: r.spec.y_m,
                h: r.spec.height_m,
                f_init: r.spec.flux_factor,
                f_maint: r.spec.flux_factor * r.spec.maintenance_factor,
            })
            .collect();
        Self { scheme, rows }
    }

    /// The surface under (x, y): the surface of the strip containing y, if it has one.
    pub fn surface_at(&self, y: f64) -> Option<&'a Surface> {
        self.scheme
            .strips
            .iter()
            .find(|s| s.contains(y) && s.surface.is_some())
            .and_then(|s| s.surface.as_ref().map(|(_, sf)| sf))
    }

    /// Luminance L (cd/m²) at road point (x, y) seen by `obs`, as [initial, maintained]:
    /// L = Σ_k I_k(C, γ)·r(β, tan ε)/H_k² (STANDARDS.md §2), r at α = 1°, luminaires within
    /// the window `towards`·H towards the observer … `beyond`·H beyond the point (§4.4).
    #[inline]
    pub fn luminance(&self, surface: &Surface, x: f64, y: f64, obs: &Observer) -> [f64; 2] {
        self.luminance_with(x, y, obs, |b, t| surface.r(b, t))
    }

    #[inline]
    pub(crate) fn luminance_with<F: Fn(f64, f64) -> f64>(
        &self,
        x: f64,
        y: f64,
        obs: &Observer,
        r_of: F,
    ) -> [f64; 2] {
        let rules = &self.scheme.rules;
        let sigma = obs.direction.sign();
        let a = [x - obs.x, y - obs.y];
        let (mut li, mut lm) = (0.0, 0.0);
        for row in &self.rows {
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
            let mut sum = 0.0;
            for k in k0..=k1 {
                let dx = x - row.x(k);
                let tan_eps = (dx * dx + dy * dy).sqrt() / h;
                let beta = beta_deg(a, [-dx, -dy]);
                let r = r_of(beta, tan_eps);
                if r == 0.0 {
                    continue;
                }
                sum += row.intensity([dx, dy, -h]) * r;
            }
            li += sum * inv_h2 * row.f_init;
            lm += sum * inv_h2 * row.f_maint;
        }
        [li, lm]
    }

    /// All illuminances at (x, y) (STANDARDS.md §2): E_h = Σ I·cos³ε/H² = Σ I·H/d³;
    /// E_hs = Σ I·(1 + cos ε)/(4d²); at height z_v (1.5 m): E_sc = Σ I·(1 + cos α)·sin ε·cos²ε/(πH'²)
    /// = Σ I·(|b| + b·f)/(πd³) and E_v = Σ I·max(b·f, 0)/d³ (b = plan vector point → luminaire
    /// foot, f = facing direction, d at H' = H − z_v). Luminaires within `illum_window`·H
    /// horizontal distance (§4.4).
    #[inline]
    pub fn illuminance(&self, x: f64, y: f64) -> PointIlluminance {
        let rules = &self.scheme.rules;
        let zv = rules.vertical_plane_height_m;
        let mut out = PointIlluminance::default();
        for row in &self.rows {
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
                // ground point
                let i = row.intensity([dx, dy, -h]);
                if i > 0.0 {
                    let d2 = hd2 + h * h;
                    let d = d2.sqrt();
                    eh += i * h / (d2 * d);
                    ehs += i * (1.0 + h / d) / (4.0 * d2);
                }
                // point at the vertical-plane height
                if hv > 0.0 {
                    let iv = row.intensity([dx, dy, -hv]);
                    if iv > 0.0 {
                        let d2 = hd2 + hv * hv;
                        let d3 = d2 * d2.sqrt();
                        let bx = -dx; // plan vector point → foot, x component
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
            let pi = std::f64::consts::PI;
            for (s, f) in [(0usize, row.f_init), (1usize, row.f_maint)] {
                out.eh[s] += eh * f;
                out.ehs[s] += ehs * f;
                out.esc_facing_pos_x[s] += scp * f / pi;
                out.esc_facing_neg_x[s] += scn * f / pi;
                out.ev_facing_pos_x[s] += evp * f;
                out.ev_facing_neg_x[s] += evn * f;
            }
        }
        out
    }

    /// Horizontal illuminance at the road only (cheaper), [initial, maintained], lx.
    #[inline]
    pub fn eh(&self, x: f64, y: f64) -> [f64; 2] {
        let rules = &self.scheme.rules;
        let mut out = [0.0; 2];
        for row in &self.rows {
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
            out[0] += eh * row.f_init;
            out[1] += eh * row.f_maint;
        }
        out
    }
}

/// Luminance (cd/m²) at road point (x, y) for `observer`, in `state`, on the surface of the
/// strip containing y (0 where there is none). For repeated calls build a [`Calculator`].
pub fn luminance_at(scheme: &Scheme, x: f64, y: f64, observer: &Observer, state: State) -> f64 {
    let c = Calculator::new(scheme);
    let Some(s) = c.surface_at(y) else {
        return 0.0;
    };
    let l = c.luminance(s, x, y, observer);
    match state {
        State::Initial => l[0],
        State::Maintained => l[1],
    }
}

/// Horizontal illuminance (lx) at road point (x, y), in `state`.
pub fn illuminance_at(scheme: &Scheme, x: f64, y: f64, state: State) -> f64 {
    let e = Calculator::new(scheme).eh(x, y);
    match state {
        State::Initial => e[0],
        State::Maintained => e[1],
    }
}

/// r(β, tan ε) at observation angle `alpha_deg`: linear between the two α planes that bracket
/// it, clamped to the first/last plane (informative real-α luminance, issue 4 §3).
pub fn r_at_alpha(t: &crate::surface::RTable, alpha_deg: f64, beta: f64, tan_eps: f64) -> f64 {
    let planes = t.planes();
    let look = |p: &crate::surface::AlphaPlane| plane_bilinear(t, &p.r, beta, tan_eps);
    if planes.len() == 1 || alpha_deg <= planes[0].alpha_deg {
        return look(&planes[0]);
    }
    let last = planes.len() - 1;
    if alpha_deg >= planes[last].alpha_deg {
        return look(&planes[last]);
    }
    let i = planes
        .iter()
        .position(|p| p.alpha_deg > alpha_deg)
        .unwrap_or(last)
        .max(1);
    let (p0, p1) = (&planes[i - 1], &planes[i]);
    let f = (alpha_deg - p0.alpha_deg) / (p1.alpha_deg - p0.alpha_deg);
    let (a, b) = (look(p0), look(p1));
    a + (b - a) * f
}

/// Bilinear look-up on one plane of `t` (same rules as `RTable::r`: β folded, tan ε beyond the
/// table → 0).
fn plane_bilinear(t: &crate::surface::RTable, r: &[f64], beta_deg: f64, tan_eps: f64) -> f64 {
    let ta = t.tan_eps();
    let ba = t.beta();
    if tan_eps.is_nan()
        || tan_eps < 0.0
        || tan_eps > ta[ta.len() - 1] + 1e-12
        || !beta_deg.is_finite()
    {
        return 0.0;
    }
    let b = crate::surface::rtable::fold_beta(beta_deg).clamp(ba[0], ba[ba.len() - 1]);
    let tt = tan_eps.max(ta[0]);
    let loc = |axis: &[f64], v: f64| -> (usize, f64) {
        if axis.len() == 1 {
            return (0, 0.0);
        }
        let i = axis
            .partition_point(|&a| a <= v)
            .saturating_sub(1)
            .min(axis.len() - 2);
        (i, ((v - axis[i]) / (axis[i + 1] - axis[i])).clamp(0.0, 1.0))
    };
    let nb = ba.len();
    let (it, ft) = loc(ta, tt);
    let (ib, fb) = loc(ba, b);
    let ib1 = (ib + 1).min(nb - 1);
    let r00 = r[it * nb + ib];
    let r01 = r[it * nb + ib1];
    let r10 = r[(it + 1) * nb + ib];
    let r11 = r[(it + 1) * nb + ib1];
    let a = r00 + (r01 - r00) * fb;
    let c = r10 + (r11 - r10) * fb;
    a + (c - a) * ft
}
