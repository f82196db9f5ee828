//! Photometric quantities at a point (STANDARDS.md §2) on the hot path: no allocation, the
//! luminaire window of each row found by index arithmetic (`k_span`), not by scanning.

use crate::axis::{Bucket, CellTop, floor_index, uniform_step, unit_fraction};
use crate::calc::frame::{
    Aim, Attitude, atan2_deg, atan2_deg_lanes, atan2_deg_lanes_first_quadrant,
};
use crate::scheme::{Direction, Scheme, State, k_span};
use crate::surface::{LookupOptions, Surface};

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

/// The intensity look-up of [`crate::photometry::IntensityTable::intensity`] restated for
/// the hot path: the same cells and the same bilinear formula, with the cell fractions formed
/// by stored reciprocals instead of divisions (so the same numbers to a few ulp, checked by a
/// test over every fixture file); the C cell can be found once and reused for several γ
/// (the ground point and the 1.5 m point share their plan azimuth), and C is known to lie in
/// [0°, 360°) already so no wrapping is needed (STANDARDS.md §3.2–§3.3).
#[derive(Debug, Clone)]
pub(crate) struct ITable<'a> {
    c: &'a [f64],
    g: &'a [f64],
    cd: &'a [f64],
    /// 1/step of an equidistant axis (cell index by one multiplication).
    c_inv_step: Option<f64>,
    g_inv_step: Option<f64>,
    /// 1/(a[i+1] − a[i]) per cell: the fraction in a cell by one multiplication.
    c_inv_gap: &'a [f64],
    g_inv_gap: &'a [f64],
    /// Number of γ angles, first and last γ (hoisted out of [`ITable::at`]).
    ng: usize,
    g0: f64,
    gl: f64,
    /// Index of the last cell of each axis (length − 2), for [`floor_index`].
    c_top: CellTop,
    g_top: CellTop,
    /// The last C cell's index (nc − 2): [`ITable::at`] clamps a [`CCell`] to it, so that
    /// a cell of another table cannot read past this one.
    c_last: usize,
}

/// Cell i with axis[i] ≤ x < axis[i+1] (clamped to the last cell) and the fraction in it,
/// with multiplications by the stored reciprocals instead of divisions: the divider is the
/// scarcest unit on the hot path (one division or square root every ~4.5 cycles), and a
/// reciprocal changes the fraction by an ulp at most. At a node the cell below may be
/// chosen (fraction 1 − ulp instead of 0 in the cell above): the value differs by an ulp.
/// `top` is the last cell's index (axis length − 2).
///
/// # Safety
/// `axis.len() ≥ 2`, `inv_gap.len() = axis.len() − 1` and `top = axis.len() − 2` (so
/// `axis.len() − 2 ≤ i32::MAX`; [`ITable::new`] checks them once); then every read below is
/// in bounds, and the hot path runs without its three bounds checks.
#[inline(always)]
unsafe fn locate_axis(
    axis: &[f64],
    inv_gap: &[f64],
    inv_step: Option<f64>,
    top: CellTop,
    x: f64,
) -> (usize, f64) {
    let n = axis.len();
    debug_assert!(n >= 2 && inv_gap.len() == n - 1 && top.index() == n - 2);
    let i = match inv_step {
        // SAFETY: n ≥ 2; floor_index clamps to top = n − 2.
        Some(s) => floor_index((x - unsafe { *axis.get_unchecked(0) }) * s, top),
        None => axis
            .partition_point(|&a| a <= x)
            .saturating_sub(1)
            .min(n - 2),
    };
    // SAFETY: i ≤ n − 2 on both branches, and inv_gap.len() = n − 1.
    let (a, g) = unsafe { (*axis.get_unchecked(i), *inv_gap.get_unchecked(i)) };
    (i, unit_fraction((x - a) * g))
}

#[inline(always)]
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a * (1.0 - t) + b * t
}

impl<'a> ITable<'a> {
    pub fn new(t: &'a crate::photometry::IntensityTable) -> Self {
        let c = t.c_angles();
        let g = t.gamma_angles();
        let (c_inv_gap, g_inv_gap) = (t.c_inv_gaps(), t.gamma_inv_gaps());
        // `locate_axis`'s contract, for C always and for γ when there is a γ cell (a
        // single γ angle is never located); `IntensityTable::new` guarantees it.
        assert!(c.len() >= 2 && c_inv_gap.len() == c.len() - 1 && c.len() - 2 <= i32::MAX as usize);
        assert!(
            g.len() < 2 || (g_inv_gap.len() == g.len() - 1 && g.len() - 2 <= i32::MAX as usize)
        );
        // `at`'s reads: the table is C-major, nc × ng values, ng ≥ 1
        assert!(!g.is_empty() && c.len().checked_mul(g.len()) == Some(t.values().len()));
        Self {
            c,
            g,
            cd: t.values(),
            c_inv_step: uniform_step(c).map(|s| 1.0 / s),
            g_inv_step: if g[0] == 0.0 {
                uniform_step(g).map(|s| 1.0 / s)
            } else {
                None
            },
            c_inv_gap,
            g_inv_gap,
            ng: g.len(),
            g0: g[0],
            gl: g[g.len() - 1],
            c_top: CellTop::new(c.len() - 2),
            g_top: CellTop::new(g.len().saturating_sub(2)),
            c_last: c.len() - 2,
        }
    }

    /// C cell and fraction for C in [0°, 360°).
    #[inline(always)]
    pub fn c_cell(&self, c: f64) -> CCell {
        // SAFETY: `new` checked the C axis against `locate_axis`'s contract.
        let (ic, tc) =
            unsafe { locate_axis(self.c, self.c_inv_gap, self.c_inv_step, self.c_top, c) };
        CCell { ic, tc }
    }

    /// I (cd) in C cell `cc` at γ (degrees); 0 outside the measured γ range.
    #[inline(always)]
    pub fn at(&self, cc: CCell, gamma: f64) -> f64 {
        let (ng, g0, gl) = (self.ng, self.g0, self.gl);
        if !(gamma >= g0 - 1e-9 && gamma <= gl + 1e-9) {
            return 0.0;
        }
        let CCell { ic, tc } = cc;
        // a cell of this table already is ≤ c_last; this keeps one of another table inside
        let ic = ic.min(self.c_last);
        let cd = self.cd;
        if ng == 1 {
            debug_assert!(ic + 1 < cd.len());
            // SAFETY: ic ≤ c_last = nc − 2 (clamped above), cd.len() = nc (checked in `new`).
            let (c0, c1) = unsafe { (*cd.get_unchecked(ic), *cd.get_unchecked(ic + 1)) };
            return lerp(c0, c1, tc);
        }
        // `clamp` without its min ≤ max check (g0 ≤ gl holds for every table)
        let gamma = if gamma < g0 { g0 } else { gamma };
        let gamma = if gamma > gl { gl } else { gamma };
        // SAFETY: ng ≥ 2 here, and `new` checked the γ axis against `locate_axis`'s contract.
        let (ig, tg) =
            unsafe { locate_axis(self.g, self.g_inv_gap, self.g_inv_step, self.g_top, gamma) };
        // The cell's four corners b0, b0 + 1, b0 + ng, b0 + ng + 1 (C cell ic and ic + 1,
        // γ cell ig and ig + 1).
        let b0 = ic * ng + ig;
        debug_assert!(b0 + ng + 1 < cd.len());
        // SAFETY: ic ≤ c_last = nc − 2 (clamped above) and ig ≤ ng − 2 (`locate_axis`),
        // so b0 + ng + 1 ≤ (nc − 2)·ng + ng − 2 + ng + 1 = nc·ng − 1 < cd.len() = nc·ng
        // (checked in `new`): all four indices are in bounds.
        let [c00, c01, c10, c11] = unsafe {
            [
                *cd.get_unchecked(b0),
                *cd.get_unchecked(b0 + 1),
                *cd.get_unchecked(b0 + ng),
                *cd.get_unchecked(b0 + ng + 1),
            ]
        };
        lerp(lerp(c00, c01, tg), lerp(c10, c11, tg), tc)
    }
}

impl ITable<'_> {
    /// [`ITable::at`]`(`[`ITable::c_cell`]`(c[l]), gamma[l])` for four lanes, the same IEEE
    /// operations per lane, so the same numbers bit for bit
    /// (`intensity_lanes_equal_one_by_one_look_ups`): the cells located, the fractions
    /// formed and the corners interpolated lane by lane in loops the compiler turns into
    /// vector arithmetic (the corner reads stay scalar loads), with the out-of-range test as
    /// a select instead of an early return. Tables with an irregular axis or a single γ take
    /// the one-by-one look-up.
    #[inline(always)]
    pub fn at_lanes(&self, c: [f64; 4], gamma: [f64; 4]) -> [f64; 4] {
        match self.uniform_steps() {
            Some((cs, gs)) => self.at_lanes_in(self.c_cells_lanes(c, cs), gamma, gs),
            None => std::array::from_fn(|l| self.at(self.c_cell(c[l]), gamma[l])),
        }
    }

    /// [`ITable::at_lanes`] at two γ per lane with the same C (`gamma_a`, `gamma_b`): the C
    /// cells located once, so the numbers of two `at_lanes` calls.
    #[inline(always)]
    pub fn at_lanes_pair(
        &self,
        c: [f64; 4],
        gamma_a: [f64; 4],
        gamma_b: [f64; 4],
    ) -> ([f64; 4], [f64; 4]) {
        match self.uniform_steps() {
            Some((cs, gs)) => {
                let cc = self.c_cells_lanes(c, cs);
                (
                    self.at_lanes_in(cc, gamma_a, gs),
                    self.at_lanes_in(cc, gamma_b, gs),
                )
            }
            None => (self.at_lanes(c, gamma_a), self.at_lanes(c, gamma_b)),
        }
    }

    /// 1/step of both axes when the lane look-ups apply: both axes equidistant and more
    /// than one γ (other tables take the one-by-one look-up).
    #[inline(always)]
    fn uniform_steps(&self) -> Option<(f64, f64)> {
        match (self.c_inv_step, self.g_inv_step) {
            (Some(cs), Some(gs)) if self.ng != 1 => Some((cs, gs)),
            _ => None,
        }
    }

    /// The C cells (index, fraction) of four lanes on an equidistant C axis of 1/step `cs`:
    /// the C part of [`ITable::at_lanes`].
    #[inline(always)]
    fn c_cells_lanes(&self, c: [f64; 4], cs: f64) -> ([usize; 4], [f64; 4]) {
        let c0 = self.c[0];
        let mut ic = [0usize; 4];
        for l in 0..4 {
            ic[l] = floor_index((c[l] - c0) * cs, self.c_top).min(self.c_last);
        }
        let mut tc = [0.0; 4];
        for l in 0..4 {
            debug_assert!(ic[l] < self.c_inv_gap.len());
            // SAFETY: ic ≤ c_last = nc − 2 (floor_index clamps to top); the axis has nc
            // nodes and nc − 1 gaps (checked in `new`).
            let (a, ga) = unsafe {
                (
                    *self.c.get_unchecked(ic[l]),
                    *self.c_inv_gap.get_unchecked(ic[l]),
                )
            };
            tc[l] = unit_fraction((c[l] - a) * ga);
        }
        (ic, tc)
    }

    /// The γ part of [`ITable::at_lanes`] in the C cells `(ic, tc)` of
    /// [`ITable::c_cells_lanes`], on an equidistant γ axis from 0° of 1/step `gs`.
    #[inline(always)]
    fn at_lanes_in(&self, (ic, tc): ([usize; 4], [f64; 4]), gamma: [f64; 4], gs: f64) -> [f64; 4] {
        let (ng, g0, gl) = (self.ng, self.g0, self.gl);
        let (mut inside, mut gm) = ([false; 4], [0.0; 4]);
        for l in 0..4 {
            inside[l] = gamma[l] >= g0 - 1e-9 && gamma[l] <= gl + 1e-9;
            // `clamp` without its min ≤ max check, as in `at`
            let g = if gamma[l] < g0 { g0 } else { gamma[l] };
            gm[l] = if g > gl { gl } else { g };
        }
        let mut ig = [0usize; 4];
        for l in 0..4 {
            // g0 = g[0] = 0 (a uniform γ axis is only used from 0°)
            ig[l] = floor_index((gm[l] - g0) * gs, self.g_top);
        }
        let mut tg = [0.0; 4];
        for l in 0..4 {
            debug_assert!(ig[l] < self.g_inv_gap.len());
            // SAFETY: ig ≤ g_top = ng − 2 (floor_index clamps to top); the axis has ng
            // nodes and ng − 1 gaps (checked in `new`).
            let (b, gb) = unsafe {
                (
                    *self.g.get_unchecked(ig[l]),
                    *self.g_inv_gap.get_unchecked(ig[l]),
                )
            };
            tg[l] = unit_fraction((gm[l] - b) * gb);
        }
        let mut corner = [[0.0; 4]; 4];
        let cd = self.cd;
        for l in 0..4 {
            let b0 = ic[l] * ng + ig[l];
            debug_assert!(b0 + ng + 1 < cd.len());
            // SAFETY: as in `at`: b0 + ng + 1 ≤ nc·ng − 1 < cd.len() = nc·ng.
            corner[l] = unsafe {
                [
                    *cd.get_unchecked(b0),
                    *cd.get_unchecked(b0 + 1),
                    *cd.get_unchecked(b0 + ng),
                    *cd.get_unchecked(b0 + ng + 1),
                ]
            };
        }
        let mut out = [0.0; 4];
        for l in 0..4 {
            let [c00, c01, c10, c11] = corner[l];
            let v = lerp(lerp(c00, c01, tg[l]), lerp(c10, c11, tg[l]), tc[l]);
            out[l] = if inside[l] { v } else { 0.0 };
        }
        out
    }
}

/// A C cell of an [`ITable`] and the fraction in it, made only by [`ITable::c_cell`] (so
/// `ic` ≤ number of C angles − 2; [`ITable::at`] clamps it to its own table's last cell,
/// one `min`, so that a cell of another table cannot make it read out of bounds).
#[derive(Debug, Clone, Copy)]
pub(crate) struct CCell {
    ic: usize,
    tc: f64,
}

/// One row prepared for evaluation.
#[derive(Debug, Clone)]
pub(crate) struct RowCalc<'a> {
    pub itab: ITable<'a>,
    pub att: Attitude,
    /// Rotation ψ in degrees, in (−180°, 180°] so that azimuth − ψ lies in (−360°, 360°) and one
    /// turn brings it into [0°, 360°); and whether the row is untilted and unrolled (then C = azimuth − ψ and
    /// γ = atan2(horizontal, vertical), two arc tangents that the plan azimuth can share).
    pub psi: f64,
    pub untilted: bool,
    pub spec: &'a crate::scheme::RowSpec,
    pub y: f64,
    pub h: f64,
    /// Factor on the rated intensity: initial (f_Φ) and maintained (f_Φ·MF).
    pub f_init: f64,
    pub f_maint: f64,
}

impl<'a> RowCalc<'a> {
    /// Luminaires k of this row inside the luminance window (STANDARDS.md §4.4) of each
    /// observer looking at a point at x, dy across from the row: each observer's span goes
    /// into `span[o]`, the union is returned; `None` when the lateral window excludes the row.
    #[inline(always)]
    pub(crate) fn luminance_spans(
        &self,
        rules: &crate::scheme::Rules,
        x: f64,
        dy: f64,
        obs: &[Observer],
        span: &mut [(i64, i64)],
    ) -> Option<(i64, i64)> {
        if let Some(lat) = rules.window_lateral_h
            && dy.abs() > lat * self.h
        {
            return None;
        }
        let (mut k_lo, mut k_hi) = (i64::MAX, i64::MIN);
        for (o, ob) in obs.iter().enumerate() {
            // the window depends on the viewing direction alone: an observer looking the way
            // of the one before (the lanes of a one-way road) has its span
            span[o] = match o.checked_sub(1) {
                Some(p) if obs[p].direction == ob.direction => span[p],
                _ => {
                    let (lo, hi) = window(rules, ob.direction.sign(), x, self.h);
                    self.span(lo, hi)
                }
            };
            k_lo = k_lo.min(span[o].0);
            k_hi = k_hi.max(span[o].1);
        }
        Some((k_lo, k_hi))
    }

    /// Σ_k I·r for one row at road point (x, y) (`dy` = y − row y), per observer: the
    /// luminance kernel of STANDARDS.md §2 before the 1/H² and the row factor. Luminaires k
    /// run ascending over `k_lo..=k_hi` (the union of the observers' windows, `span[o]` each
    /// observer's own, from [`RowCalc::luminance_spans`]); the intensity towards the point is
    /// looked up once and shared by the observers, which differ only in β (`phi_a[o]` =
    /// azimuth observer → point). `sum[o][0]` gets Σ I·r(α = 1°), `sum[o][1]` (only when
    /// `REAL_ALPHA`) Σ I·r at the observer's real α `alpha[o]`. The one kernel of the
    /// evaluator and the optimiser's scorer, so both give the same numbers bit for bit.
    ///
    /// With `EH`, `eh` also gets this row's [`RowCalc::eh_sum`] at the same point from the same
    /// intensities (luminaires k in `eh_sum`'s span `(e_lo, e_hi)` within horizontal distance
    /// √`reach2`): the same luminaires, operations and order, so the same number, when
    /// `k_lo..=k_hi` covers that span (the caller checks). EIR strips whose points are the lane points use it.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn luminance_sums<const REAL_ALPHA: bool, const EH: bool, const TILTED: bool>(
        &self,
        look: &RLookup<'_>,
        x: f64,
        dy: f64,
        (k_lo, k_hi): (i64, i64),
        span: &[(i64, i64)],
        phi_a: &[f64],
        alpha: &[f64],
        sum: &mut [[f64; 2]],
        (reach2, (e_lo, e_hi), eh): (f64, (i64, i64), &mut f64),
    ) {
        let h = self.h;
        let inv_h = 1.0 / h;
        let mut k = k_lo;
        while k <= k_hi {
            let blk = Block::new(self, x, dy, k, k_hi, h);
            let frame = TILTED.then(|| FrameAngles::new(&blk, &self.att, dy, h));
            // first the luminaires (tan ε cell, intensity, E_h), then each observer's Σ I·r
            // over its own luminaires: every sum still runs with k ascending
            let ii = self.intensities(&blk, frame.as_ref());
            if let (false, Some(f)) = (REAL_ALPHA, &look.fast) {
                let cells = look.tan_cells_lanes(f, &blk.hd, inv_h, blk.n);
                if EH {
                    add_eh_terms(&blk, &ii, (k, e_lo, e_hi), (dy, h, reach2), eh);
                }
                add_r_terms(f, &blk, (&cells, &ii), (k, span, phi_a), sum);
                k += blk.n as i64;
                continue;
            }
            let mut tcs = [TanCell::Zero; Block::MAX];
            for (tc, &hd) in tcs.iter_mut().zip(&blk.hd[..blk.n]) {
                let tan_eps = hd * inv_h;
                if !look.beyond(tan_eps) {
                    *tc = look.tan_cell(tan_eps);
                }
            }
            // exactly the luminaires `eh_sum` sums: its span, then the radial reach
            if EH {
                add_eh_terms(&blk, &ii, (k, e_lo, e_hi), (dy, h, reach2), eh);
            }
            for (o, (&(s_lo, s_hi), sum)) in span.iter().zip(sum.iter_mut()).enumerate() {
                let j0 = (s_lo - k).max(0) as usize;
                let j1 = ((s_hi - k + 1).max(0) as usize).min(blk.n);
                for j in j0..j1 {
                    let tc = &tcs[j];
                    if matches!(tc, TanCell::Zero) {
                        continue;
                    }
                    let beta = beta_from_azimuths(blk.phi[j], phi_a[o]);
                    let r = look.r_in(tc, beta);
                    let i = ii[j];
                    if r != 0.0 {
                        sum[0] += i * r;
                    }
                    if REAL_ALPHA {
                        let tan_eps = blk.hd[j] * inv_h;
                        sum[1] += i * look
                            .surface
                            .r_alpha_with(beta, tan_eps, alpha[o], &look.opts);
                    }
                }
            }
            k += blk.n as i64;
        }
    }

    /// One row's part of [`Calculator::luminance_multi`] at road point `(x, y)`: the observers'
    /// windows into `span` and their Σ I·r into `sum` ([`RowCalc::luminance_sums`]; returns
    /// false, `sum` untouched, when the lateral window excludes the row); with `want_eh` also
    /// this row's [`RowCalc::eh_sum`] at the point (None when out of reach), from the
    /// luminance pass's intensities when its window covers the illuminance window, else
    /// computed — the same number either way. `angles` = (φ_a per observer, real α per
    /// observer, whether to sum at the real α).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn luminance_row(
        &self,
        look: &RLookup<'_>,
        rules: &crate::scheme::Rules,
        (x, y): (f64, f64),
        obs: &[Observer],
        span: &mut [(i64, i64)],
        (phi_a, alpha, real_alpha): (&[f64], &[f64], bool),
        sum: &mut [[f64; 2]],
        want_eh: bool,
    ) -> (bool, Option<f64>) {
        let h = self.h;
        let dy = y - self.y;
        let reach = rules.illum_window_h * h;
        let want_eh = want_eh && dy.abs() <= reach;
        let Some(ks) = self.luminance_spans(rules, x, dy, obs, span) else {
            return (false, want_eh.then(|| self.eh_sum(rules, x, y)).flatten());
        };
        let no = obs.len();
        let (e_lo, e_hi) = self.span(x - reach, x + reach);
        let covered = e_lo >= ks.0 && e_hi <= ks.1;
        let mut eh = 0.0;
        let e = (reach * reach, (e_lo, e_hi), &mut eh);
        let (sp, pa) = (&span[..no], &phi_a[..no]);
        let al: &[f64] = if real_alpha { &alpha[..no] } else { &[] };
        // the row's attitude as a constant of the kernel: an untilted row's kernel has no
        // frame angles at all (`FrameAngles`)
        macro_rules! sums {
            ($r:literal, $e:literal) => {
                if self.untilted {
                    self.luminance_sums::<$r, $e, false>(look, x, dy, ks, sp, pa, al, sum, e)
                } else {
                    self.luminance_sums::<$r, $e, true>(look, x, dy, ks, sp, pa, al, sum, e)
                }
            };
        }
        match (real_alpha, want_eh && covered) {
            (true, true) => sums!(true, true),
            (true, false) => sums!(true, false),
            (false, true) => sums!(false, true),
            (false, false) => sums!(false, false),
        }
        let eh = match (want_eh, covered) {
            (false, _) => None,
            (true, true) => Some(eh),
            (true, false) => self.eh_sum(rules, x, y),
        };
        (true, eh)
    }

    /// Σ_k I·H/d³ of this row at road point (x, y) over the luminaires within the illuminance
    /// window `illum_window_h`·H horizontal distance (STANDARDS.md §2, §4.4), before the row
    /// factor; None when the whole row is out of reach.
    #[inline(always)]
    pub(crate) fn eh_sum(&self, rules: &crate::scheme::Rules, x: f64, y: f64) -> Option<f64> {
        if self.untilted {
            self.eh_sum_in::<false>(rules, x, y)
        } else {
            self.eh_sum_in::<true>(rules, x, y)
        }
    }

    /// [`RowCalc::eh_sum`] with the row's attitude as a constant (`TILTED`: frame angles).
    #[inline(always)]
    fn eh_sum_in<const TILTED: bool>(
        &self,
        rules: &crate::scheme::Rules,
        x: f64,
        y: f64,
    ) -> Option<f64> {
        let h = self.h;
        let reach = rules.illum_window_h * h;
        let dy = y - self.y;
        if dy.abs() > reach {
            return None;
        }
        let reach2 = reach * reach;
        let (k0, k1) = self.span(x - reach, x + reach);
        let mut eh = 0.0;
        let mut k = k0;
        while k <= k1 {
            let blk = Block::new(self, x, dy, k, k1, h);
            let frame = TILTED.then(|| FrameAngles::new(&blk, &self.att, dy, h));
            let ii = self.intensities(&blk, frame.as_ref());
            add_eh_terms(&blk, &ii, (k, k0, k1), (dy, h, reach2), &mut eh);
            k += blk.n as i64;
        }
        Some(eh)
    }

    /// The illuminance sums of this row at road point (x, y) (STANDARDS.md §2), before the
    /// row factor: [Σ I·H/d³, Σ I·(1 + cos ε)/(4d²), Σ I·(|b| + b_x)/d'³, Σ I·(|b| − b_x)/d'³,
    /// Σ I·max(b_x, 0)/d'³, Σ I·max(−b_x, 0)/d'³] with b the plan vector point → luminaire
    /// foot and d' the distance from the point at `vertical_plane_height_m` (the E_sc sums
    /// still lack their 1/π). The vertical-plane sums only when `vertical` (else 0). None when
    /// the whole row is out of reach.
    #[inline(always)]
    pub(crate) fn illuminance_sums(
        &self,
        rules: &crate::scheme::Rules,
        x: f64,
        y: f64,
        vertical: bool,
    ) -> Option<[f64; 6]> {
        if self.untilted {
            self.illuminance_sums_in::<false>(rules, x, y, vertical)
        } else {
            self.illuminance_sums_in::<true>(rules, x, y, vertical)
        }
    }

    /// [`RowCalc::illuminance_sums`] with the row's attitude as a constant (`TILTED`).
    #[inline(always)]
    fn illuminance_sums_in<const TILTED: bool>(
        &self,
        rules: &crate::scheme::Rules,
        x: f64,
        y: f64,
        vertical: bool,
    ) -> Option<[f64; 6]> {
        let h = self.h;
        let reach = rules.illum_window_h * h;
        let dy = y - self.y;
        if dy.abs() > reach {
            return None;
        }
        let reach2 = reach * reach;
        let (k0, k1) = self.span(x - reach, x + reach);
        let hv = h - rules.vertical_plane_height_m;
        let vertical = vertical && hv > 0.0;
        let mut sums = [0.0; 6];
        let mut k = k0;
        while k <= k1 {
            let blk = Block::new(self, x, dy, k, k1, h);
            let frame = TILTED.then(|| FrameAngles::new(&blk, &self.att, dy, h));
            // γ towards the point at the vertical-plane height, four luminaires per call (the
            // lanes past n see (0, hv), a regular pair: hv > 0 here)
            let mut gvs = [0.0; Block::MAX];
            if vertical {
                for q in 0..Block::MAX / 4 {
                    let j = 4 * q;
                    if j >= blk.n {
                        break;
                    }
                    let hd4 = [blk.hd[j], blk.hd[j + 1], blk.hd[j + 2], blk.hd[j + 3]];
                    [gvs[j], gvs[j + 1], gvs[j + 2], gvs[j + 3]] =
                        atan2_deg_lanes_first_quadrant(hd4, [hv; 4]);
                }
            }
            // the intensities towards the road point, and for an untilted row towards the
            // point at the vertical-plane height (same C, located once); a tilted row's
            // second ones go one by one
            let (ii, iv) = match (vertical, &frame) {
                (true, None) => self.plan_intensities_pair(&blk, &gvs),
                (true, Some(_)) => {
                    let mut iv = [0.0; Block::MAX];
                    for (j, v) in iv[..blk.n].iter_mut().enumerate() {
                        let dx = blk.dx[j];
                        if dx * dx + dy * dy <= reach2 {
                            *v = self.intensity([dx, dy, -hv]);
                        }
                    }
                    (self.intensities(&blk, frame.as_ref()), iv)
                }
                (false, _) => (self.intensities(&blk, frame.as_ref()), [0.0; Block::MAX]),
            };
            add_illuminance_terms(&blk, (&ii, &iv), (dy, h, hv, reach2), vertical, &mut sums);
            k += blk.n as i64;
        }
        Some(sums)
    }

    #[inline]
    pub fn x(&self, k: i64) -> f64 {
        self.spec.x_offset_m + k as f64 * self.spec.spacing_m
    }
    #[inline]
    pub fn span(&self, lo: f64, hi: f64) -> (i64, i64) {
        k_span(self.spec, lo, hi)
    }
    /// Rated intensity (cd) towards direction v = P − L: (C, γ) in the row's tilted frame
    /// (STANDARDS.md §1.2), then the table's bilinear look-up through [`ITable`], the
    /// reciprocal-gap form of the untilted rows (within a few ulp of the model's
    /// `Photometry::intensity`: `restated_intensity_lookup_equals_the_photometry_model`).
    /// C from `c_gamma` is in [0°, 360°].
    #[inline(always)]
    pub fn intensity(&self, v: [f64; 3]) -> f64 {
        let (c, g) = self.att.c_gamma(v);
        self.itab.at(self.itab.c_cell(c), g)
    }

    /// Rated intensity (cd) towards v = P − L given its horizontal length `hd` and plan
    /// azimuth `phi_deg` = atan2(v_y, v_x) in degrees (shared with β and other heights).
    #[inline(always)]
    pub fn intensity_plan(&self, v: [f64; 3], hd: f64, phi_deg: f64) -> f64 {
        if self.untilted {
            self.itab.at(self.c_cell(phi_deg), atan2_deg(hd, -v[2]))
        } else {
            self.intensity(v)
        }
    }

    /// Rated intensities (cd) towards the road point from every luminaire of `blk`: by the
    /// plan angles for an untilted row (`frame` None), by the frame's (C, γ) for a tilted or
    /// rolled one; the same number as [`RowCalc::intensity`] of (dx, dy, −H) for each (the
    /// same operations per lane, [`ITable::at_lanes`]), four luminaires per call. Entries
    /// past `blk.n` are not meaningful.
    #[inline(always)]
    fn intensities(&self, blk: &Block, frame: Option<&FrameAngles>) -> [f64; Block::MAX] {
        match frame {
            None => self.plan_intensities(blk, &blk.gamma),
            Some(f) => self.lanes_of(blk.n, &f.c, &f.gamma),
        }
    }

    /// An untilted row's rated intensities (cd) from the luminaires of `blk` towards the
    /// points below them at γ `gamma[j]` on the same vertical line (C from the block's plan
    /// azimuths): the numbers of `itab.at(c_cell(φ), γ)` for each.
    #[inline(always)]
    fn plan_intensities(&self, blk: &Block, gamma: &[f64; Block::MAX]) -> [f64; Block::MAX] {
        self.plan_intensities_of(blk.n, &blk.phi, gamma)
    }

    /// An untilted row's rated intensities (cd) from the luminaires of `blk` at γ
    /// `blk.gamma[j]` and at γ `gamma_b[j]` on the same vertical line: the numbers of two
    /// [`RowCalc::plan_intensities`] calls, the C of each luminaire and its cell found once
    /// ([`ITable::at_lanes_pair`]).
    #[inline(always)]
    fn plan_intensities_pair(
        &self,
        blk: &Block,
        gamma_b: &[f64; Block::MAX],
    ) -> ([f64; Block::MAX], [f64; Block::MAX]) {
        let (mut ia, mut ib) = ([0.0; Block::MAX], [0.0; Block::MAX]);
        for q in 0..Block::MAX / 4 {
            let j = 4 * q;
            if j >= blk.n {
                break;
            }
            let c = lanes4(&blk.phi, j).map(|phi| self.c_of_azimuth(phi));
            let (a, b) = self
                .itab
                .at_lanes_pair(c, lanes4(&blk.gamma, j), lanes4(gamma_b, j));
            ia[j..j + 4].copy_from_slice(&a);
            ib[j..j + 4].copy_from_slice(&b);
        }
        (ia, ib)
    }

    /// An untilted row's rated intensities (cd) in the directions of plan azimuth `phi[j]`
    /// and γ `gamma[j]` for j < n (four per call): `itab.at(c_cell(φ), γ)` of each, the
    /// intensity of [`RowCalc::intensity_plan`] with γ computed already.
    #[inline(always)]
    pub(crate) fn plan_intensities_of(
        &self,
        n: usize,
        phi: &[f64; BLOCK_MAX],
        gamma: &[f64; BLOCK_MAX],
    ) -> [f64; BLOCK_MAX] {
        let mut c = [0.0; Block::MAX];
        for q in 0..Block::MAX / 4 {
            let j = 4 * q;
            if j >= n {
                break;
            }
            for l in j..j + 4 {
                c[l] = self.c_of_azimuth(phi[l]);
            }
        }
        self.lanes_of(n, &c, gamma)
    }

    /// [`ITable::at_lanes`] over the first `n` entries of (C, γ), four per call.
    #[inline(always)]
    fn lanes_of(
        &self,
        n: usize,
        c: &[f64; Block::MAX],
        gamma: &[f64; Block::MAX],
    ) -> [f64; Block::MAX] {
        let mut ii = [0.0; Block::MAX];
        for q in 0..Block::MAX / 4 {
            let j = 4 * q;
            if j >= n {
                break;
            }
            let l4 = |v: &[f64; Block::MAX]| [v[j], v[j + 1], v[j + 2], v[j + 3]];
            [ii[j], ii[j + 1], ii[j + 2], ii[j + 3]] = self.itab.at_lanes(l4(c), l4(gamma));
        }
        ii
    }

    /// C cell of an untilted row for plan azimuth `phi_deg` (C = azimuth − ψ, in [0°, 360°)).
    #[inline(always)]
    fn c_cell(&self, phi_deg: f64) -> CCell {
        self.itab.c_cell(self.c_of_azimuth(phi_deg))
    }

    /// C of an untilted row for plan azimuth `phi_deg` in (−180°, 180°]: φ − ψ brought into
    /// [0°, 360°) by one turn at most (ψ is in (−180°, 180°]).
    #[inline(always)]
    fn c_of_azimuth(&self, phi_deg: f64) -> f64 {
        let mut c = phi_deg - self.psi;
        if c < 0.0 {
            c += 360.0;
        }
        if c >= 360.0 {
            c -= 360.0;
        }
        c
    }
    #[inline]
    pub fn factor(&self, s: State) -> f64 {
        match s {
            State::Initial => self.f_init,
            State::Maintained => self.f_maint,
        }
    }
}

/// An angle in degrees brought into (−180°, 180°] (exact: ψ − 360° for ψ in (180°, 540°]
/// has no rounding, Sterbenz).
fn half_turn_range(deg: f64) -> f64 {
    let r = deg.rem_euclid(360.0);
    if r > 180.0 { r - 360.0 } else { r }
}

/// Up to [`Block::MAX`] consecutive luminaires of a row seen from one point: dx, horizontal
/// distance and the two arc tangents every kernel needs (plan azimuth φ = atan2(dy, dx) and
/// γ = atan2(hd, H) towards the road point), the arc tangents computed four luminaires per
/// call, one kind of angle per call ([`atan2_deg_lanes`]; a lane's value does not depend on
/// its neighbours, so the values are those of one-by-one calls). The lanes from `n` up to the
/// next multiple of four hold the luminaires that follow (finite numbers; the lane steps
/// compute them, but no kernel uses their values: sums and results stop at `n`), the ones
/// beyond dx = 1.0 and hd = 0. A tilted or rolled row reads
/// only φ (for β): its intensities go by the angles of its own frame, [`FrameAngles`].
struct Block {
    n: usize,
    dx: [f64; Block::MAX],
    hd: [f64; Block::MAX],
    phi: [f64; Block::MAX],
    gamma: [f64; Block::MAX],
}

/// The most luminaires a kernel handles per block ([`Block::MAX`]), for the kernels outside
/// this module that use the four-lane look-ups ([`RowCalc::plan_intensities_of`]).
pub(crate) const BLOCK_MAX: usize = Block::MAX;

// the four-lane calls over a block read lanes j..j + 4 for j < n in steps of four
const _: () = assert!(Block::MAX.is_multiple_of(4));

impl Block {
    /// Typical windows hold 3–9 luminaires; longer ones take several blocks.
    const MAX: usize = 12;

    /// Luminaires k, k + 1, … (at most up to `k_end`) of `row` from point (x, row y + dy);
    /// h = mounting height (γ towards the road point).
    #[inline(always)]
    fn new(row: &RowCalc<'_>, x: f64, dy: f64, k: i64, k_end: i64, h: f64) -> Self {
        let n = ((k_end - k + 1).max(0) as usize).min(Self::MAX);
        let mut b = Block {
            n,
            dx: [1.0; Self::MAX],
            hd: [0.0; Self::MAX],
            phi: [0.0; Self::MAX],
            gamma: [0.0; Self::MAX],
        };
        // whole steps of four lanes (vector arithmetic, no one-by-one rest): the lanes past
        // n up to the next multiple of four get the luminaires that follow, k + j (finite
        // numbers, whose values nothing uses)
        for q in 0..Self::MAX / 4 {
            let j = 4 * q;
            if j >= n {
                break;
            }
            for j in j..j + 4 {
                let dx = x - row.x(k + j as i64);
                b.dx[j] = dx;
                b.hd[j] = (dx * dx + dy * dy).sqrt();
            }
        }
        // four luminaires' φ in one call and their γ in another: a call's lanes hold one
        // kind of angle, so the arithmetic runs at the full vector width (calls of mixed
        // [φ, γ, φ, γ] lanes ran as 128-bit halves). The lanes past n are regular pairs or
        // take the exact fallback (a zero pair); their angles are not read.
        for q in 0..Self::MAX / 4 {
            let j = 4 * q;
            if j >= n {
                break;
            }
            let dx4 = [b.dx[j], b.dx[j + 1], b.dx[j + 2], b.dx[j + 3]];
            let hd4 = [b.hd[j], b.hd[j + 1], b.hd[j + 2], b.hd[j + 3]];
            [b.phi[j], b.phi[j + 1], b.phi[j + 2], b.phi[j + 3]] = atan2_deg_lanes([dy; 4], dx4);
            [b.gamma[j], b.gamma[j + 1], b.gamma[j + 2], b.gamma[j + 3]] =
                atan2_deg_lanes_first_quadrant(hd4, [h; 4]);
        }
        b
    }
}

/// Four lanes j..j + 4 of a block array.
#[inline(always)]
pub(crate) fn lanes4(v: &[f64; Block::MAX], j: usize) -> [f64; 4] {
    [v[j], v[j + 1], v[j + 2], v[j + 3]]
}

/// Adds each observer's luminance terms I·r of one [`Block`] (its first luminaire `k`) to
/// `sum[o][0]` (STANDARDS.md §2), in k order, over the observer's span `span[o]`: the loop
/// of [`RowCalc::luminance_sums`] for a fast r-table at α = 1°, with the block's tan ε
/// cells as lanes ([`RLookup::tan_cells_lanes`]) and the look-up's table known. The same
/// operations in the same order, so the same numbers.
///
/// An observer whose span covers the whole block (the usual case: the observers of a
/// carriageway look one way, and the block runs over the union of their spans), on a table
/// whose β buckets are aligned (those of the CIE tables, whose β are whole degrees), takes its r
/// values four luminaires per step ([`FastTable::r_at_lanes`], the operations of
/// [`FastTable::r_at`] lane by lane) and adds I·r for every lane, with I = +0 in the lanes
/// left out (no tan ε cell, β not finite, past the block's end). A term left out is then
/// I·r = +0 (r is finite), and so is a kept term whose r is 0 (I is finite and ≥ 0,
/// `IntensityTable`); s + 0 = s for a sum that started at +0 (round to nearest gives −0
/// only for −0 + −0), so these are the numbers of adding only the terms with r ≠ 0. Other
/// observers go one luminaire at a time.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // j indexes five arrays of the block, as in the one-by-one loop
fn add_r_terms(
    f: &FastTable<'_>,
    blk: &Block,
    (cells, ii): (&TanCells, &[f64; Block::MAX]),
    (k, span, phi_a): (i64, &[(i64, i64)], &[f64]),
    sum: &mut [[f64; 2]],
) {
    let n = blk.n;
    // the intensities of the lanes with a cell, +0 in the others and past n (whole steps of
    // four lanes, as the block's)
    let mut lit = [0.0; Block::MAX];
    for q in 0..Block::MAX / 4 {
        let j = 4 * q;
        if j >= n {
            break;
        }
        for jl in j..j + 4 {
            lit[jl] = if (jl < n) & cells.cell[jl] {
                ii[jl]
            } else {
                0.0
            };
        }
    }
    for ((&(s_lo, s_hi), sum), &pa) in span.iter().zip(sum.iter_mut()).zip(phi_a) {
        let j0 = (s_lo - k).max(0) as usize;
        let j1 = ((s_hi - k + 1).max(0) as usize).min(n);
        if j0 == 0 && j1 == n && f.beta_aligned {
            for q in 0..Block::MAX / 4 {
                let j = 4 * q;
                if j >= n {
                    break;
                }
                let beta = lanes4(&blk.phi, j).map(|phi| beta_from_azimuths(phi, pa));
                let r = f.r_at_lanes(lanes4_of(&cells.row0, j), lanes4(&cells.ft, j), beta);
                let i = lanes4(&lit, j);
                let mut t = [0.0; 4];
                for l in 0..4 {
                    // `r_at` gives 0 for a β that is not finite: that lane is left out
                    let finite = beta[l].abs() <= f64::MAX;
                    t[l] = if finite { i[l] } else { 0.0 } * r[l];
                }
                for t in t {
                    sum[0] += t;
                }
            }
            continue;
        }
        for j in j0..j1 {
            if !cells.cell[j] {
                continue;
            }
            let tc = TanIdx {
                row0: cells.row0[j],
                ft: cells.ft[j],
            };
            let r = f.r_at(tc, beta_from_azimuths(blk.phi[j], pa));
            if r != 0.0 {
                sum[0] += ii[j] * r;
            }
        }
    }
}

/// Four lanes j..j + 4 of a block array of indices.
#[inline(always)]
fn lanes4_of(v: &[usize; Block::MAX], j: usize) -> [usize; 4] {
    [v[j], v[j + 1], v[j + 2], v[j + 3]]
}

/// Adds the E_h terms I·H/d³ of one [`Block`] (its first luminaire `k`) to `eh`
/// (STANDARDS.md §2), in k order, for the luminaires in `e_lo..=e_hi` within horizontal
/// distance √`reach2` of the point: [`RowCalc::eh_sum`]'s terms, four lanes per step, the
/// arithmetic first (vector operations), the conditions as a select. A term left out is +0,
/// and s + 0 = s for any sum s that started at +0 (round to nearest gives −0 only for
/// −0 + −0): the same number as adding only the luminaires within reach.
#[inline(always)]
fn add_eh_terms(
    blk: &Block,
    ii: &[f64; Block::MAX],
    (k, e_lo, e_hi): (i64, i64, i64),
    (dy, h, reach2): (f64, f64, f64),
    eh: &mut f64,
) {
    for q in 0..Block::MAX / 4 {
        let j = 4 * q;
        if j >= blk.n {
            break;
        }
        let m = (blk.n - j).min(4);
        let (dx, i) = (lanes4(&blk.dx, j), lanes4(ii, j));
        let (mut hd2, mut te) = ([0.0; 4], [0.0; 4]);
        for l in 0..4 {
            hd2[l] = dx[l] * dx[l] + dy * dy;
            let d2 = hd2[l] + h * h;
            te[l] = i[l] * h * (1.0 / (d2 * d2.sqrt()));
        }
        for l in 0..4 {
            let kj = k + (j + l) as i64;
            let in_reach = kj >= e_lo && kj <= e_hi && hd2[l] <= reach2;
            te[l] = if in_reach { te[l] } else { 0.0 };
        }
        for &t in &te[..m] {
            *eh += t;
        }
    }
}

/// Adds the per-luminaire terms of [`RowCalc::illuminance_sums`] for one [`Block`] to `sums`
/// (STANDARDS.md §2), in k order: I·H/d³, I·(1 + cos ε)/(4d²), and at the vertical-plane
/// height I·(|b| ± b_x)/d'³ and I·max(±b_x, 0)/d'³. Four lanes per step with the conditions
/// as selects, so that the square roots and divisions run as vector operations; each lane's
/// operations are those of the one-by-one form. A term left out is +0, and s + 0 = s for
/// every sum here (each starts at +0 and adds terms ≥ +0, so none is −0): the same numbers.
/// `ii`, `iv`: the intensities towards the road point and the point at the vertical-plane
/// height (cd); `dy` across from the row, `h` the mounting height, `hv` its height above the
/// vertical plane, `reach2` the squared horizontal reach (m, m²).
#[inline(always)]
fn add_illuminance_terms(
    blk: &Block,
    (ii, iv): (&[f64; Block::MAX], &[f64; Block::MAX]),
    (dy, h, hv, reach2): (f64, f64, f64, f64),
    vertical: bool,
    sums: &mut [f64; 6],
) {
    for q in 0..Block::MAX / 4 {
        let j = 4 * q;
        if j >= blk.n {
            break;
        }
        let m = (blk.n - j).min(4);
        let (dx, hd, i, v) = (
            lanes4(&blk.dx, j),
            lanes4(&blk.hd, j),
            lanes4(ii, j),
            lanes4(iv, j),
        );
        // the arithmetic of every lane first (vector operations), then the selects
        let mut hd2 = [0.0; 4];
        for l in 0..4 {
            hd2[l] = dx[l] * dx[l] + dy * dy;
        }
        // one division per point: 1/d³, then 1/d² = d/d³ and cos ε = H/d = H·d²/d³
        let (mut e_h, mut e_hs) = ([0.0; 4], [0.0; 4]);
        for l in 0..4 {
            let d2 = hd2[l] + h * h;
            let d = d2.sqrt();
            let inv_d3 = 1.0 / (d2 * d);
            e_h[l] = i[l] * h * inv_d3;
            e_hs[l] = i[l] * (1.0 + h * d2 * inv_d3) * (d * inv_d3) * 0.25;
        }
        for l in 0..4 {
            let lit = hd2[l] <= reach2 && i[l] > 0.0;
            e_h[l] = if lit { e_h[l] } else { 0.0 };
            e_hs[l] = if lit { e_hs[l] } else { 0.0 };
        }
        for l in 0..m {
            sums[0] += e_h[l];
            sums[1] += e_hs[l];
        }
        if !vertical {
            continue;
        }
        let (mut sc_pos, mut sc_neg, mut ev_pos, mut ev_neg) =
            ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
        for l in 0..4 {
            let d2 = hd2[l] + hv * hv;
            let inv_d3 = 1.0 / (d2 * d2.sqrt());
            let bx = -dx[l]; // plan vector point → foot, x component
            let bl = hd[l];
            sc_pos[l] = v[l] * (bl + bx) * inv_d3;
            sc_neg[l] = v[l] * (bl - bx) * inv_d3;
            ev_pos[l] = v[l] * bx * inv_d3;
            ev_neg[l] = v[l] * (-bx) * inv_d3;
        }
        for l in 0..4 {
            let lit = hd2[l] <= reach2 && v[l] > 0.0;
            let pos = -dx[l] > 0.0;
            sc_pos[l] = if lit { sc_pos[l] } else { 0.0 };
            sc_neg[l] = if lit { sc_neg[l] } else { 0.0 };
            ev_pos[l] = if lit && pos { ev_pos[l] } else { 0.0 };
            ev_neg[l] = if lit && !pos { ev_neg[l] } else { 0.0 };
        }
        for l in 0..m {
            sums[2] += sc_pos[l];
            sums[3] += sc_neg[l];
            sums[4] += ev_pos[l];
            sums[5] += ev_neg[l];
        }
    }
}

/// The photometric (C, γ) of a tilted or rolled row's own frame towards the road point, for
/// the luminaires of a [`Block`]: the operations of [`Attitude::c_gamma`] for
/// v = (dx, dy, −H), the arc tangents four luminaires per call, one kind per call, so the numbers
/// are `c_gamma`'s (a lane's value does not depend on its neighbours). Untilted rows need
/// none (C = φ − ψ, γ the plan γ of the block).
struct FrameAngles {
    c: [f64; Block::MAX],
    gamma: [f64; Block::MAX],
}

impl FrameAngles {
    #[inline(always)]
    fn new(blk: &Block, att: &Attitude, dy: f64, h: f64) -> Self {
        let n = blk.n;
        // whole steps of four lanes, as in `Block::new`: the lanes from n to the next multiple
        // of four take the block's luminaires that follow (regular pairs or the exact
        // fallback), the ones beyond the pairs (0, 1) and (0, 1); their angles are not read
        let (mut a, mut b, mut down, mut horiz) = (
            [1.0; Block::MAX],
            [0.0; Block::MAX],
            [1.0; Block::MAX],
            [0.0; Block::MAX],
        );
        for q in 0..Block::MAX / 4 {
            let j = 4 * q;
            if j >= n {
                break;
            }
            for j in j..j + 4 {
                (a[j], b[j], down[j]) = att.components([blk.dx[j], dy, -h]);
                horiz[j] = (a[j] * a[j] + b[j] * b[j]).sqrt();
            }
        }
        let mut f = FrameAngles {
            c: [0.0; Block::MAX],
            gamma: [0.0; Block::MAX],
        };
        // four luminaires per call, one kind of angle per call (as in `Block::new`)
        for q in 0..Block::MAX / 4 {
            let j = 4 * q;
            if j >= n {
                break;
            }
            let l4 = |v: &[f64; Block::MAX]| [v[j], v[j + 1], v[j + 2], v[j + 3]];
            [f.c[j], f.c[j + 1], f.c[j + 2], f.c[j + 3]] = atan2_deg_lanes(l4(&b), l4(&a));
            [f.gamma[j], f.gamma[j + 1], f.gamma[j + 2], f.gamma[j + 3]] =
                atan2_deg_lanes(l4(&horiz), l4(&down));
        }
        for c in &mut f.c[..n] {
            if *c < 0.0 {
                *c += 360.0;
            }
        }
        f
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
    /// r-table look-up options from the rules (interpolation, undefined cells).
    pub(crate) lookup: LookupOptions,
}

impl<'a> Calculator<'a> {
    pub fn new(scheme: &'a Scheme) -> Self {
        let rows = scheme
            .rows
            .iter()
            .map(|r| RowCalc {
                itab: ITable::new(&r.spec.photometry.table),
                att: Attitude::aimed(Aim::of_row(r)),
                psi: half_turn_range(r.rotation_deg),
                untilted: r.tilt_delta_deg == 0.0 && r.roll_deg == 0.0,
                spec: &r.spec,
                y: r.spec.y_m,
                h: r.spec.height_m,
                f_init: r.spec.flux_factor,
                f_maint: r.spec.flux_factor * r.spec.maintenance_factor,
            })
            .collect();
        let lookup = LookupOptions {
            interpolation: scheme.rules.interpolation,
            undefined: scheme.rules.undefined_cells,
        };
        Self {
            scheme,
            rows,
            lookup,
        }
    }

    /// About how many luminaires of all rows fall in one observer's luminance window
    /// (STANDARDS.md §4.4): a work estimate for scheduling only, never used in a result.
    pub(crate) fn luminance_window_luminaires(&self) -> f64 {
        let r = &self.scheme.rules;
        self.rows
            .iter()
            .map(|row| (r.window_towards_h + r.window_beyond_h) * row.h / row.spec.spacing_m + 1.0)
            .sum()
    }

    /// About how many luminaires of all rows fall in the illuminance window of a point
    /// (STANDARDS.md §4.4): a work estimate for scheduling only.
    pub(crate) fn illuminance_window_luminaires(&self) -> f64 {
        let r = &self.scheme.rules;
        self.rows
            .iter()
            .map(|row| 2.0 * r.illum_window_h * row.h / row.spec.spacing_m + 1.0)
            .sum()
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
    /// the window `towards`·H towards the observer … `beyond`·H beyond the point (§4.4);
    /// r-table interpolation and undefined cells as set in the rules (§3.2, §3.3).
    #[inline]
    pub fn luminance(&self, surface: &Surface, x: f64, y: f64, obs: &Observer) -> [f64; 2] {
        let look = RLookup::new(surface, self.lookup);
        let mut out = [0.0; 3];
        self.luminance_multi(
            &look,
            x,
            y,
            std::slice::from_ref(obs),
            false,
            &mut out,
            None,
        );
        [out[0], out[1]]
    }

    /// The luminance at road point (x, y) seen by `obs` as its terms (STANDARDS.md §2):
    /// L = Σ r(β, tan ε)·w over the luminaires of the luminance window (§4.4), one
    /// `(β in degrees, tan ε, w = I·f/H² in cd/m² per sr⁻¹)` per luminaire, f the row factor
    /// of `state`. The evaluator's own windows, attitude and intensities, one luminaire at a
    /// time (not its lane-batched kernels: the same numbers to a few ulp). L is linear in
    /// the r-table's values; the r-table fit builds its equations from these terms.
    pub fn luminance_terms(
        &self,
        x: f64,
        y: f64,
        obs: &Observer,
        state: State,
        out: &mut Vec<(f64, f64, f64)>,
    ) {
        let rules = &self.scheme.rules;
        let a = [x - obs.x, y - obs.y];
        for row in &self.rows {
            let dy = y - row.y;
            let mut span = [(0i64, -1i64)];
            let Some((lo, hi)) =
                row.luminance_spans(rules, x, dy, std::slice::from_ref(obs), &mut span)
            else {
                continue;
            };
            let (lo, hi) = (lo.max(span[0].0), hi.min(span[0].1));
            let w0 = row.factor(state) / (row.h * row.h);
            for k in lo..=hi {
                let dx = x - row.x(k);
                let i = row.intensity([dx, dy, -row.h]);
                let tan_eps = (dx * dx + dy * dy).sqrt() / row.h;
                let beta = crate::calc::frame::beta_deg(a, [-dx, -dy]);
                out.push((beta, tan_eps, i * w0));
            }
        }
    }

    /// Luminance with r at observation angle `alpha_deg` (informative real-α luminance,
    /// issue 4 §3): r linear in α between the bracketing α planes of the table.
    pub fn luminance_at_alpha(
        &self,
        surface: &Surface,
        x: f64,
        y: f64,
        obs: &Observer,
        alpha_deg: f64,
    ) -> [f64; 2] {
        let rules = &self.scheme.rules;
        let sigma = obs.direction.sign();
        let a = [x - obs.x, y - obs.y];
        let (mut li, mut lm) = (0.0, 0.0);
        for row in &self.rows {
            let h = row.h;
            let (lo, hi) = window(rules, sigma, x, h);
            let dy = y - row.y;
            if let Some(lat) = rules.window_lateral_h
                && dy.abs() > lat * h
            {
                continue;
            }
            let (k0, k1) = row.span(lo, hi);
            let inv_h2 = 1.0 / (h * h);
            let mut sum = 0.0;
            let phi_a = atan2_deg(a[1], a[0]);
            for k in k0..=k1 {
                let dx = x - row.x(k);
                let hd = (dx * dx + dy * dy).sqrt();
                let tan_eps = hd / h;
                let phi = atan2_deg(dy, dx);
                let beta = beta_from_azimuths(phi, phi_a);
                let r = surface.r_alpha_with(beta, tan_eps, alpha_deg, &self.lookup);
                if r == 0.0 {
                    continue;
                }
                sum += row.intensity_plan([dx, dy, -h], hd, phi) * r;
            }
            li += sum * inv_h2 * row.f_init;
            lm += sum * inv_h2 * row.f_maint;
        }
        [li, lm]
    }

    /// Luminance at (x, y) for several observers at once: the intensity towards the point is
    /// looked up once per luminaire and shared by the observers (only β differs). `out` gets 3
    /// slots per observer: [initial, maintained, maintained at the real α] — the last only when
    /// `real_alpha` (else left untouched). Each observer's sum runs over its own window in the
    /// same order as a single-observer evaluation, so the values are the same bit for bit.
    /// With `eh_out`, it also gets the maintained E_h at the point, the same number as
    /// [`Calculator::eh`]`(x, y)[1]`, from the luminance pass's intensities where the
    /// luminance window covers the illuminance window (the default rules), else computed.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn luminance_multi(
        &self,
        look: &RLookup<'_>,
        x: f64,
        y: f64,
        observers: &[Observer],
        real_alpha: bool,
        out: &mut [f64],
        mut eh_out: Option<&mut f64>,
    ) {
        // observers per pass over the luminaires (one per lane of the carriageway: eight
        // cover carriageways of up to eight lanes, wider ones take a second pass). The
        // per-point arrays are this long, and zeroing them is work on every point: 8
        // measured 1.4 k instructions per standard evaluation fewer than 16
        // (docs/PERFORMANCE.md, "Eleventh session")
        const CHUNK: usize = 8;
        let rules = &self.scheme.rules;
        for (ci, obs) in observers.chunks(CHUNK).enumerate() {
            let no = obs.len();
            let out = &mut out[3 * CHUNK * ci..3 * (CHUNK * ci + no)];
            let mut acc = [[0.0f64; 3]; CHUNK];
            let mut span = [(0i64, -1i64); CHUNK];
            let mut alpha = [0.0f64; CHUNK];
            let mut phi_a = [0.0f64; CHUNK];
            // φ_a of two observers per call (a lane's value does not depend on its neighbour)
            for (o, pair) in obs.chunks(2).enumerate() {
                let (ax, ay) = (x - pair[0].x, y - pair[0].y);
                let (bx, by) = pair.get(1).map_or((1.0, 0.0), |b| (x - b.x, y - b.y));
                let [pa, pb] = atan2_deg_lanes([ay, by], [ax, bx]);
                phi_a[2 * o] = pa;
                if pair.len() == 2 {
                    phi_a[2 * o + 1] = pb;
                }
            }
            if real_alpha {
                for (o, ob) in obs.iter().enumerate() {
                    let a = [x - ob.x, y - ob.y];
                    alpha[o] = atan2_deg(ob.z, (a[0] * a[0] + a[1] * a[1]).sqrt());
                }
            }
            // E_h only with the first chunk of observers
            let mut eh_acc = if ci == 0 { eh_out.take() } else { None };
            for row in &self.rows {
                let mut sum = [[0.0f64; 2]; CHUNK];
                let (lum, eh) = row.luminance_row(
                    look,
                    rules,
                    (x, y),
                    obs,
                    &mut span,
                    (&phi_a, &alpha, real_alpha),
                    &mut sum[..no],
                    eh_acc.is_some(),
                );
                if let (Some(acc), Some(e)) = (eh_acc.as_mut(), eh) {
                    **acc += e * row.f_maint;
                }
                if !lum {
                    continue;
                }
                let inv_h2 = 1.0 / (row.h * row.h);
                for o in 0..no {
                    acc[o][0] += sum[o][0] * inv_h2 * row.f_init;
                    acc[o][1] += sum[o][0] * inv_h2 * row.f_maint;
                    acc[o][2] += sum[o][1] * inv_h2 * row.f_maint;
                }
            }
            for o in 0..no {
                out[3 * o] = acc[o][0];
                out[3 * o + 1] = acc[o][1];
                if real_alpha {
                    out[3 * o + 2] = acc[o][2];
                }
            }
        }
    }

    /// All illuminances at (x, y) (STANDARDS.md §2): E_h = Σ I·cos³ε/H² = Σ I·H/d³;
    /// E_hs = Σ I·(1 + cos ε)/(4d²); at height z_v (1.5 m): E_sc = Σ I·(1 + cos α)·sin ε·cos²ε/(πH'²)
    /// = Σ I·(|b| + b·f)/(πd³) and E_v = Σ I·max(b·f, 0)/d³ (b = plan vector point → luminaire
    /// foot, f = facing direction, d at H' = H − z_v). Luminaires within `illum_window`·H
    /// horizontal distance (§4.4).
    #[inline(always)]
    pub fn illuminance(&self, x: f64, y: f64) -> PointIlluminance {
        let rules = &self.scheme.rules;
        let mut out = PointIlluminance::default();
        for row in &self.rows {
            let Some([eh, ehs, scp, scn, evp, evn]) = row.illuminance_sums(rules, x, y, true)
            else {
                continue;
            };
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
    #[inline(always)]
    pub fn eh(&self, x: f64, y: f64) -> [f64; 2] {
        let rules = &self.scheme.rules;
        let mut out = [0.0; 2];
        for row in &self.rows {
            if let Some(eh) = row.eh_sum(rules, x, y) {
                out[0] += eh * row.f_init;
                out[1] += eh * row.f_maint;
            }
        }
        out
    }
}

/// β in degrees, [0°, 180°] (STANDARDS.md §1.3), from plan azimuths in (−180°, 180°]: `phi`
/// of luminaire foot → point and `phi_a` of observer → point. β is the angle between
/// observer → point and point → foot, whose azimuth is phi + 180°, folded since
/// r(β) = r(360° − β): with e = phi − phi_a in [−360°, 360°], β = 180° − |e| for |e| ≤ 180°
/// and |e| − 180° beyond, that is |180° − |e||: four operations and no branch.
#[inline]
pub fn beta_from_azimuths(phi: f64, phi_a: f64) -> f64 {
    (180.0 - (phi - phi_a).abs()).abs()
}

/// Luminance window along the road (STANDARDS.md §4.4): from `towards`·H towards the observer
/// to `beyond`·H beyond the point, for viewing direction `sigma` (±1).
#[inline]
fn window(rules: &crate::scheme::Rules, sigma: f64, x: f64, h: f64) -> (f64, f64) {
    if sigma > 0.0 {
        (
            x - rules.window_towards_h * h,
            x + rules.window_beyond_h * h,
        )
    } else {
        (
            x - rules.window_beyond_h * h,
            x + rules.window_towards_h * h,
        )
    }
}

/// The tan ε cell of an r look-up ([`RLookup::tan_cell`]).
#[derive(Debug, Clone, Copy)]
pub(crate) enum TanCell {
    /// No fast table: the surface's own look-up at this tan ε.
    Slow(f64),
    /// r = 0 for every β (tan ε beyond the table, negative or NaN).
    Zero,
    /// Interval index and fraction on the tan ε axis.
    Cell(TanIdx),
}

/// A tan ε cell of the fast table and the fraction in it, made only by
/// [`RLookup::tan_cell`]: `row0` = it·nb, the offset of the cell's first row (it ≤ number of
/// tan ε rows − 2), found once and shared by every β at this tan ε; [`RLookup::r_in`] clamps
/// it to its own table's last cell row, one `min`, so that a cell of another table cannot
/// make it read out of bounds.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TanIdx {
    row0: usize,
    ft: f64,
}

/// The tan ε cells of a block's luminaires as lanes ([`RLookup::tan_cells_lanes`]):
/// luminaire j has [`TanIdx`] { row0[j], ft[j] } where `cell[j]`, r = 0 for every β
/// otherwise.
struct TanCells {
    row0: [usize; Block::MAX],
    ft: [f64; Block::MAX],
    cell: [bool; Block::MAX],
}

/// r look-up prepared for the hot path. For a tabulated surface with the default options
/// (bilinear, undefined cells = 0) the cells are found through bucket indices instead of a
/// binary search; the interpolation formula is the one of `crate::surface` (bilinear in
/// (β, tan ε), STANDARDS.md §3.2–§3.3), so values agree with [`Surface::r_with`].
pub(crate) struct RLookup<'s> {
    pub surface: &'s Surface,
    pub opts: LookupOptions,
    fast: Option<FastTable<'s>>,
    tan_max: f64,
}

/// The r-table of a tabulated surface for the default options, r row-major by tan ε
/// (nt rows of nb values), with the β range hoisted out of the look-up.
struct FastTable<'s> {
    r: &'s [f64],
    tan_idx: &'s Bucket,
    beta_idx: &'s Bucket,
    /// First tan ε and the offset of the last tan ε cell's first row ((nt − 2)·nb); number
    /// of β angles, first and last β.
    t0: f64,
    row_last: usize,
    nb: usize,
    b0: f64,
    bl: f64,
    /// The β buckets are aligned with the nodes, so that β goes four lanes per step
    /// ([`FastTable::r_at_lanes`]).
    beta_aligned: bool,
}

impl<'s> RLookup<'s> {
    pub fn new(surface: &'s Surface, opts: LookupOptions) -> Self {
        let mut fast = None;
        let mut tan_max = f64::INFINITY;
        if let Surface::Table(t) = surface {
            tan_max = t.tan_max() + 1e-12;
            if opts == LookupOptions::default()
                && let Some((tan_idx, beta_idx)) = t.axis_index()
            {
                let (tan, beta) = (tan_idx.axis(), beta_idx.axis());
                let r = &t.reference_plane().r;
                // `r_in`'s reads: nt × nb values, both axes with at least two nodes (a
                // `Bucket` has them)
                assert!(
                    tan.len() >= 2
                        && beta.len() >= 2
                        && tan.len().checked_mul(beta.len()) == Some(r.len())
                );
                fast = Some(FastTable {
                    r,
                    tan_idx,
                    beta_idx,
                    t0: tan[0],
                    row_last: (tan.len() - 2) * beta.len(),
                    nb: beta.len(),
                    b0: beta[0],
                    bl: beta[beta.len() - 1],
                    beta_aligned: beta_idx.is_aligned(),
                });
            }
        }
        Self {
            surface,
            opts,
            fast,
            tan_max,
        }
    }

    /// True when r is 0 for every β at this tan ε (beyond the table, STANDARDS.md §3.3).
    #[inline]
    pub fn beyond(&self, tan_eps: f64) -> bool {
        tan_eps > self.tan_max
    }

    /// r(β, tan ε), sr⁻¹, β in [0°, 180°] as produced by [`beta_deg`].
    #[cfg(test)]
    pub fn r(&self, beta: f64, tan_eps: f64) -> f64 {
        self.r_in(&self.tan_cell(tan_eps), beta)
    }

    /// The tan ε part of [`RLookup::r`], found once and shared by every β at this tan ε
    /// (several observers looking at one point past one luminaire): same cell, same
    /// fraction, so `r_in(&tan_cell(t), β)` is `r(β, t)` bit for bit.
    #[inline(always)]
    pub fn tan_cell(&self, tan_eps: f64) -> TanCell {
        let Some(f) = &self.fast else {
            return TanCell::Slow(tan_eps);
        };
        if tan_eps.is_nan() || tan_eps < 0.0 || tan_eps > self.tan_max {
            return TanCell::Zero;
        }
        let t = tan_eps.max(f.t0);
        let (it, ft) = f.tan_idx.locate(t);
        TanCell::Cell(TanIdx {
            row0: it * f.nb,
            ft,
        })
    }

    /// The tan ε cells of a block's luminaires at horizontal distances `hd[j]` (tan ε =
    /// hd·`inv_h`), four per step, for a fast table `f` of this look-up: `cell[j]` false
    /// where [`RLookup::tan_cell`] gives [`TanCell::Zero`] (NaN, negative or beyond the
    /// table), else the cell it gives, the same operations lane by lane, so the same
    /// numbers (`tan_cells_lanes_equal_tan_cell`). Lanes from `n` up to the next multiple
    /// of four are computed too and not meaningful.
    #[inline(always)]
    fn tan_cells_lanes(
        &self,
        f: &FastTable<'_>,
        hd: &[f64; Block::MAX],
        inv_h: f64,
        n: usize,
    ) -> TanCells {
        let mut c = TanCells {
            row0: [0; Block::MAX],
            ft: [0.0; Block::MAX],
            cell: [false; Block::MAX],
        };
        for q in 0..Block::MAX / 4 {
            let j = 4 * q;
            if j >= n {
                break;
            }
            let mut t = [0.0; 4];
            for l in 0..4 {
                let te = hd[j + l] * inv_h;
                // not NaN, not negative, not beyond (`beyond` and `tan_cell`'s tests)
                c.cell[j + l] = (te >= 0.0) & (te <= self.tan_max);
                t[l] = te.max(f.t0);
            }
            let (it, ft) = f.tan_idx.locate_lanes(t);
            for l in 0..4 {
                c.row0[j + l] = it[l] * f.nb;
                c.ft[j + l] = ft[l];
            }
        }
        c
    }

    /// r(β, tan ε) with the tan ε cell from [`RLookup::tan_cell`].
    #[inline(always)]
    pub fn r_in(&self, tc: &TanCell, beta: f64) -> f64 {
        let TanIdx { row0, ft } = match *tc {
            TanCell::Slow(tan_eps) => return self.surface.r_with(beta, tan_eps, &self.opts),
            TanCell::Zero => return 0.0,
            TanCell::Cell(c) => c,
        };
        let Some(f) = &self.fast else {
            unreachable!("a tan ε cell comes from the fast table")
        };
        f.r_at(TanIdx { row0, ft }, beta)
    }
}

impl FastTable<'_> {
    /// [`RLookup::r_in`] of a tan ε cell of this table, for kernels that checked once that
    /// their look-up is fast.
    #[inline(always)]
    fn r_at(&self, TanIdx { row0, ft }: TanIdx, beta: f64) -> f64 {
        // finite (not NaN or ±∞) by one compare of |β| (`is_finite` compiles to integer steps)
        let finite = beta.abs() <= f64::MAX;
        if !finite {
            return 0.0;
        }
        let nb = self.nb;
        // `clamp` without its min ≤ max check (the β axis ascends)
        let b = if beta < self.b0 { self.b0 } else { beta };
        let b = if b > self.bl { self.bl } else { b };
        let (ib, fb) = self.beta_idx.locate(b);
        // The cell's corners in tan ε rows it and it + 1 (offsets row0 = it·nb and
        // row0 + nb), β columns ib and ib + 1. A cell of this table already has
        // row0 ≤ row_last; this keeps one of another table inside.
        let (row0, r) = (row0.min(self.row_last), self.r);
        debug_assert!(row0 + nb + ib + 1 < r.len());
        // SAFETY: row0 ≤ row_last = (nt − 2)·nb (clamped above) and ib ≤ nb − 2 (a
        // `Bucket` cell), so the largest index, row0 + nb + ib + 1, is at most
        // (nt − 2)·nb + nb + nb − 1 = nt·nb − 1 < r.len() = nt·nb (checked in `new`).
        let [r00, r01, r10, r11] = unsafe {
            [
                *r.get_unchecked(row0 + ib),
                *r.get_unchecked(row0 + ib + 1),
                *r.get_unchecked(row0 + nb + ib),
                *r.get_unchecked(row0 + nb + ib + 1),
            ]
        };
        // Same weighted form as `surface::rtable::bilinear` (fractions by reciprocals: a few ulp).
        let a = r00 * (1.0 - fb) + r01 * fb;
        let c = r10 * (1.0 - fb) + r11 * fb;
        a * (1.0 - ft) + c * ft
    }

    /// [`FastTable::r_at`] of four (tan ε cell, β) lanes, cell `row0[l]`, `ft[l]`, on a table
    /// whose β buckets are aligned (`beta_aligned`): the same operations lane by lane (vector
    /// arithmetic, scalar reads), so the same numbers for finite β. A lane whose β is not
    /// finite (where `r_at` gives 0) gets the finite value of a clamped cell: the caller
    /// leaves it out.
    #[inline(always)]
    fn r_at_lanes(&self, row0: [usize; 4], ft: [f64; 4], beta: [f64; 4]) -> [f64; 4] {
        let (nb, r) = (self.nb, self.r);
        let mut b = [0.0; 4];
        for l in 0..4 {
            let v = if beta[l] < self.b0 { self.b0 } else { beta[l] };
            b[l] = if v > self.bl { self.bl } else { v };
        }
        // a NaN β stays NaN through the clamp and takes cell 0, fraction 0 (`locate`)
        let (ib, fb) = self.beta_idx.locate_lanes_aligned(b);
        let (mut r00, mut r01, mut r10, mut r11) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
        for l in 0..4 {
            let o = row0[l].min(self.row_last) + ib[l];
            debug_assert!(o + nb + 1 < r.len());
            // SAFETY: as in `r_at`: row0 ≤ row_last = (nt − 2)·nb and ib ≤ nb − 2, so
            // o + nb + 1 ≤ nt·nb − 1 < r.len().
            unsafe {
                r00[l] = *r.get_unchecked(o);
                r01[l] = *r.get_unchecked(o + 1);
                r10[l] = *r.get_unchecked(o + nb);
                r11[l] = *r.get_unchecked(o + nb + 1);
            }
        }
        let mut out = [0.0; 4];
        for l in 0..4 {
            let a = r00[l] * (1.0 - fb[l]) + r01[l] * fb[l];
            let c = r10[l] * (1.0 - fb[l]) + r11[l] * fb[l];
            out[l] = a * (1.0 - ft[l]) + c * ft[l];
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photometry::Photometry;
    use crate::surface::{RInterpolation, UndefinedCells, builtin_names};

    /// Every photometry of the fixtures that parses, and an analytic cosine table.
    fn fixture_photometries() -> Vec<Photometry> {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/photometry");
        let mut tables = vec![Photometry::analytic("cos", |_, g| {
            1000.0 * g.to_radians().cos().max(0.0)
        })];
        for e in std::fs::read_dir(dir).unwrap() {
            let Ok(text) = std::fs::read_to_string(e.unwrap().path()) else {
                continue;
            };
            if let Ok(parsed) = crate::photometry::parse(&text, &Default::default()) {
                tables.push(parsed.photometry);
            }
        }
        tables
    }

    /// Uniform numbers in [0, 1) from a 64-bit LCG (Knuth's MMIX constants), reproducible.
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The bucketed look-up must give the values of `crate::surface` (same cell, same formula,
    /// to a few ulp: reciprocals instead of divisions) on nodes, between nodes, at the edges
    /// and beyond the table.
    #[test]
    fn fast_r_lookup_equals_surface_lookup() {
        for name in builtin_names() {
            let s = Surface::builtin(name).unwrap();
            let look = RLookup::new(&s, LookupOptions::default());
            assert!(
                look.fast.is_some(),
                "{name}: standard grid must take the fast path"
            );
            let Surface::Table(t) = &s else {
                unreachable!()
            };
            let mut probes: Vec<(f64, f64)> = Vec::new();
            for &te in t.tan_eps() {
                for &b in t.beta() {
                    probes.push((b, te));
                    probes.push((b + 0.37, te + 0.061));
                    probes.push((b - 1e-13, te - 1e-13));
                }
            }
            let mut next = uniform(12345);
            for _ in 0..5000 {
                let (u, v) = (next(), next());
                probes.push((180.0 * u, 12.5 * v));
            }
            probes.extend([
                (0.0, 12.0),
                (180.0, 12.0),
                (90.0, 12.0 + 1e-9),
                (10.0, 13.0),
            ]);
            // The fractions are formed with stored reciprocals instead of divisions, so the
            // values may differ by a few ulp of the largest r in the table, never more.
            let r_max = t
                .reference_plane()
                .r
                .iter()
                .fold(0.0f64, |m, &v| m.max(v.abs()));
            let tol = 8.0 * f64::EPSILON * r_max;
            for (b, te) in probes {
                if !(0.0..=180.0).contains(&b) || te < 0.0 {
                    continue;
                }
                let want = s.r_with(b, te, &LookupOptions::default());
                let got = look.r(b, te);
                assert!(
                    (got - want).abs() <= tol && (got == 0.0) == (want == 0.0),
                    "{name} β {b} tan ε {te}: {got} vs {want}"
                );
            }
        }
    }

    /// A β that is not finite (NaN, ±∞) gives r = 0 on the fast table, as the surface's
    /// own look-up treats an undefined direction: with the test left out, ±∞ would take the
    /// table's end columns and NaN an arbitrary cell.
    #[test]
    fn non_finite_beta_gives_zero_r() {
        for name in builtin_names() {
            let s = Surface::builtin(name).unwrap();
            let look = RLookup::new(&s, LookupOptions::default());
            assert!(look.fast.is_some(), "{name}");
            for te in [0.0, 0.25, 1.0, 3.0] {
                assert!(
                    look.r(180.0, te) > 0.0,
                    "{name}: r(180°, {te}) is not a probe"
                );
                for beta in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let r = look.r(beta, te);
                    assert_eq!(
                        r.to_bits(),
                        0.0f64.to_bits(),
                        "{name}: r({beta}, {te}) = {r}"
                    );
                }
            }
        }
    }

    /// r in lanes is `r_at`'s, bit for bit, for finite β: four (tan ε cell, β) lanes at a
    /// time, at the β nodes, one ulp either side, beyond both ends, at random, with cells
    /// of every tan ε row (and of a row past the table, which `r_at` clamps); a lane whose
    /// β is not finite gets a finite number. The CIE tables' β buckets are aligned (their β
    /// are whole degrees), so their luminance takes the lanes.
    #[test]
    fn r_at_lanes_equal_r_at() {
        for name in builtin_names() {
            let s = Surface::builtin(name).unwrap();
            let look = RLookup::new(&s, LookupOptions::default());
            let (Some(f), Surface::Table(t)) = (&look.fast, &s) else {
                panic!("{name}: a fast table")
            };
            assert!(f.beta_aligned, "{name}: aligned β buckets");
            let mut betas = vec![-1.0, -0.0, 181.0, 1e300, f64::NAN, f64::INFINITY];
            for &b in t.beta() {
                betas.extend([b, b.next_up(), b.next_down(), b + 0.37]);
            }
            let mut next = uniform(777);
            betas.extend((0..400).map(|_| 180.0 * next()));
            let rows = t.tan_eps().len();
            let mut cells: Vec<TanIdx> = (0..=rows)
                .map(|it| TanIdx {
                    row0: it * f.nb,
                    ft: next(),
                })
                .collect();
            cells.extend((0..100).map(|_| match look.tan_cell(12.0 * next()) {
                TanCell::Cell(c) => c,
                other => panic!("{name}: {other:?}"),
            }));
            for (q, b4) in betas.chunks_exact(4).enumerate() {
                let c4: Vec<TanIdx> = (0..4)
                    .map(|l| cells[(5 * q + 7 * l) % cells.len()])
                    .collect();
                let beta = [b4[0], b4[1], b4[2], b4[3]];
                let got = f.r_at_lanes(
                    std::array::from_fn(|l| c4[l].row0),
                    std::array::from_fn(|l| c4[l].ft),
                    beta,
                );
                for l in 0..4 {
                    if beta[l].is_finite() {
                        let want = f.r_at(c4[l], beta[l]);
                        assert_eq!(got[l].to_bits(), want.to_bits(), "{name}: β {}", beta[l]);
                    } else {
                        assert!(got[l].is_finite(), "{name}: β {}", beta[l]);
                    }
                }
            }
        }
    }

    /// The tan ε cells in lanes are `tan_cell`'s, bit for bit: at every node, one ulp either
    /// side, between nodes, at random, beyond the table, negative, −0, NaN and infinite,
    /// mixed in one block (blocks of every length up to `Block::MAX`).
    #[test]
    fn tan_cells_lanes_equal_tan_cell() {
        for name in builtin_names() {
            let s = Surface::builtin(name).unwrap();
            let look = RLookup::new(&s, LookupOptions::default());
            let (Some(f), Surface::Table(t)) = (&look.fast, &s) else {
                panic!("{name}: the standard grid takes the fast path")
            };
            let h = 8.0;
            let mut tans: Vec<f64> = vec![f64::NAN, f64::INFINITY, -1.0, -0.0, 0.0, 13.0, 1e300];
            for &a in t.tan_eps() {
                tans.extend([a, a.next_down(), a.next_up(), a + 0.1]);
            }
            let mut next = uniform(5);
            tans.extend((0..200).map(|_| 12.5 * next()));
            for w in (1..=Block::MAX).flat_map(|n| tans.chunks(n)) {
                let n = w.len();
                let mut hd = [0.0; Block::MAX];
                for (j, &te) in w.iter().enumerate() {
                    hd[j] = te * h;
                }
                let cells = look.tan_cells_lanes(f, &hd, 1.0 / h, n);
                for (j, &hdj) in hd.iter().enumerate().take(n) {
                    let te = hdj * (1.0 / h);
                    let want = if look.beyond(te) {
                        TanCell::Zero
                    } else {
                        look.tan_cell(te)
                    };
                    match want {
                        TanCell::Cell(c) => assert!(
                            cells.cell[j]
                                && cells.row0[j] == c.row0
                                && cells.ft[j].to_bits() == c.ft.to_bits(),
                            "{name}: tan ε {te}"
                        ),
                        _ => assert!(!cells.cell[j], "{name}: tan ε {te}"),
                    }
                }
            }
        }
    }

    /// The unchecked reads of the hot-path look-ups stay inside their tables for any input
    /// a bug upstream could send: NaN, infinities, huge values, both ends of every axis and
    /// one ulp beyond. In this debug build the index bounds are `debug_assert`ed at each
    /// read, so a cell outside a table fails here instead of reading past it.
    #[test]
    fn unchecked_look_ups_stay_inside_their_tables() {
        let hostile = |axis: &[f64]| -> Vec<f64> {
            let (lo, hi) = (axis[0], axis[axis.len() - 1]);
            let mut v = vec![
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                -1e300,
                1e300,
                -0.0,
                0.0,
                lo,
                hi,
                lo.next_down(),
                hi.next_up(),
                hi + 1e-9,
                lo - 1.0,
                hi + 1.0,
            ];
            v.extend(axis.iter().flat_map(|&a| [a.next_down(), a, a.next_up()]));
            v
        };
        let tables = fixture_photometries();
        assert!(tables.len() > 10);
        for p in &tables {
            let it = ITable::new(&p.table);
            let (cs, gs) = (hostile(p.table.c_angles()), hostile(p.table.gamma_angles()));
            for &c in &cs {
                let cc = it.c_cell(c);
                assert!(cc.ic + 2 <= p.table.c_angles().len(), "C {c}");
                for &g in &gs {
                    let v = it.at(cc, g);
                    assert!(
                        v.is_nan() || v >= 0.0,
                        "{}: C {c} γ {g}: {v}",
                        p.meta.luminaire
                    );
                }
            }
        }
        // a cell of a table with more C angles, given to one with fewer, stays inside too
        let nc = |p: &&Photometry| p.table.c_angles().len();
        let small = tables.iter().min_by_key(nc).unwrap();
        let large = tables.iter().max_by_key(nc).unwrap();
        assert!(large.table.c_angles().len() > small.table.c_angles().len());
        let (its, itl) = (ITable::new(&small.table), ITable::new(&large.table));
        for &c in &hostile(large.table.c_angles()) {
            for &g in &hostile(small.table.gamma_angles()) {
                let v = its.at(itl.c_cell(c), g);
                assert!(v.is_nan() || v >= 0.0, "C {c} γ {g}: {v}");
            }
        }
        for name in builtin_names() {
            let s = Surface::builtin(name).unwrap();
            let look = RLookup::new(&s, LookupOptions::default());
            let Surface::Table(t) = &s else {
                unreachable!()
            };
            for te in hostile(t.tan_eps()) {
                let tc = look.tan_cell(te);
                if let TanCell::Cell(c) = tc {
                    let nb = t.beta().len();
                    assert!(
                        c.row0 % nb == 0 && c.row0 / nb + 2 <= t.tan_eps().len(),
                        "{name}: tan ε {te}"
                    );
                }
                for b in hostile(t.beta()) {
                    let r = look.r_in(&tc, b);
                    assert!(r.is_finite() && r >= 0.0, "{name}: β {b} tan ε {te}: {r}");
                }
            }
        }
    }

    /// The restated intensity look-up gives `IntensityTable::intensity` (to a few ulp of the
    /// peak: reciprocals instead of divisions) for C in [0°, 360°) and any γ, on every
    /// fixture photometry (fails if the model's interpolation changes and this copy is not
    /// updated).
    #[test]
    fn restated_intensity_lookup_equals_the_photometry_model() {
        let tables = fixture_photometries();
        assert!(tables.len() > 10);
        let mut next = uniform(42);
        for p in &tables {
            let it = ITable::new(&p.table);
            let mut probes: Vec<(f64, f64)> = Vec::new();
            for &c in p.table.c_angles() {
                for &g in p.table.gamma_angles() {
                    if c < 360.0 {
                        probes.push((c, g));
                        probes.push(((c + 0.3).min(359.9), g + 0.2));
                    }
                }
            }
            for _ in 0..3000 {
                probes.push((360.0 * next(), 181.0 * next()));
            }
            // reciprocals instead of divisions for the fractions: a few ulp of the peak at most
            let i_max = p.table.values().iter().fold(0.0f64, |m, &v| m.max(v.abs()));
            let tol = 8.0 * f64::EPSILON * i_max;
            for (c, g) in probes {
                let want = p.intensity(c, g);
                let got = it.at(it.c_cell(c), g);
                assert!(
                    (got - want).abs() <= tol,
                    "{} C {c} γ {g}: {got} vs {want}",
                    p.meta.luminaire
                );
            }
        }
    }

    /// The four-lane intensity look-up and its two-γ form ([`ITable::at_lanes_pair`]) give the
    /// one-by-one look-up's numbers bit for bit,
    /// over every fixture photometry (uniform axes take the lanes; irregular ones, uniform γ
    /// axes that do not start at 0° and single-γ tables the one-by-one path): on and between
    /// nodes, at C just below 360°, at γ beyond
    /// either end of the table (0 cd) and within the 1e-9° tolerance, NaN and infinite angles,
    /// and lanes of different cells side by side.
    #[test]
    fn intensity_lanes_equal_one_by_one_look_ups() {
        let tables = fixture_photometries();
        let mut next = uniform(7);
        let (mut lanes_taken, mut compared) = (0, 0);
        for p in &tables {
            let it = ITable::new(&p.table);
            lanes_taken += usize::from(it.c_inv_step.is_some() && it.g_inv_step.is_some());
            let (gl, cs) = (it.gl, p.table.c_angles());
            let mut probes: Vec<(f64, f64)> = vec![
                (0.0, -1e-10),
                (0.0, -1e-8),
                (359.999_999, gl + 1e-10),
                (10.0, gl + 1e-8),
                (f64::NAN, 10.0),
                (10.0, f64::NAN),
                (f64::INFINITY, 10.0),
                (10.0, f64::NEG_INFINITY),
            ];
            for &c in cs.iter().filter(|&&c| c < 360.0) {
                for &g in p.table.gamma_angles() {
                    probes.extend([(c, g), ((c + 0.37).min(359.9), g + 0.21)]);
                }
            }
            for _ in 0..2000 {
                probes.push((360.0 * next(), 200.0 * next() - 10.0));
            }
            for q in probes.chunks(4) {
                let mut c = [0.0; 4];
                let mut g = [0.0; 4];
                for (l, &(cl, gl)) in q.iter().enumerate() {
                    (c[l], g[l]) = (cl, gl);
                }
                // the pair look-up's second γ: the lanes' γ in reverse order
                let g2 = [g[3], g[2], g[1], g[0]];
                let (pa, pb) = it.at_lanes_pair(c, g, g2);
                for (got, g) in [(it.at_lanes(c, g), g), (pa, g), (pb, g2)] {
                    for l in 0..4 {
                        let want = it.at(it.c_cell(c[l]), g[l]);
                        // NaN for NaN (the payload is not the point), else the same bits
                        let same = if want.is_nan() {
                            got[l].is_nan()
                        } else {
                            got[l].to_bits() == want.to_bits()
                        };
                        assert!(
                            same,
                            "{} C {} γ {}: {} vs {want}",
                            p.meta.luminaire, c[l], g[l], got[l]
                        );
                        compared += 1;
                    }
                }
            }
        }
        assert!(
            lanes_taken >= 5 && compared > 150_000,
            "{lanes_taken} tables, {compared}"
        );
    }

    /// A block's plan angles are those of one arc tangent per luminaire, bit for bit: φ =
    /// atan2(dy, dx) and γ = atan2(hd, H), for blocks of every length (whole calls of four
    /// lanes and the padded last one), points on either side of the row and on its line
    /// (dy = 0, where the luminaire straight ahead or behind gives φ = 0° or 180°), and a
    /// point right under a luminaire (the zero pair, exact fallback).
    #[test]
    fn plan_angles_of_a_block_equal_one_by_one_arc_tangents() {
        use crate::scheme::{RowSpec, SchemeSpec, StripSpec};
        let p = std::sync::Arc::new(Photometry::analytic("cos", |_, g| {
            1000.0 * g.to_radians().cos().max(0.0)
        }));
        let scheme = Scheme::new(SchemeSpec {
            profile: vec![StripSpec::carriageway("c", 7.0, 2, "R3")],
            rows: vec![RowSpec::new(p, 0.0, 6.3, 10.0)],
            arrangements: vec![],
            rules: Default::default(),
        })
        .unwrap();
        let calc = Calculator::new(&scheme);
        let row = &calc.rows[0];
        for n in 1..=Block::MAX as i64 {
            for (x, dy) in [(1.7, 3.5), (-2.2, -7.25), (0.9, 0.0), (2.0 * 6.3, 0.0)] {
                let blk = Block::new(row, x, dy, -3, -3 + n - 1, row.h);
                assert_eq!(blk.n as i64, n);
                for j in 0..blk.n {
                    let dx = x - row.x(-3 + j as i64);
                    let hd = (dx * dx + dy * dy).sqrt();
                    let (phi, gamma) = (atan2_deg(dy, dx), atan2_deg(hd, row.h));
                    assert_eq!(
                        (blk.phi[j].to_bits(), blk.gamma[j].to_bits()),
                        (phi.to_bits(), gamma.to_bits()),
                        "n {n}, j {j}, x {x}, dy {dy}: ({}, {}) vs ({phi}, {gamma})",
                        blk.phi[j],
                        blk.gamma[j]
                    );
                }
            }
        }
    }

    /// The frame angles of a block are `Attitude::c_gamma`'s, bit for bit, for blocks of
    /// every length (whole calls of four lanes and the padded last one), tilted, rolled and
    /// rotated frames, and
    /// points on either side of the row.
    #[test]
    fn frame_angles_of_a_block_equal_c_gamma() {
        let aims = [
            (0.0, 90.0, 10.0, 0.0),
            (33.0, 270.0, 15.0, 4.0),
            (-120.0, 0.0, -5.0, -3.0),
        ];
        for (rotation_deg, street_side_c_deg, tilt_deg, roll_deg) in aims {
            let att = Attitude::aimed(Aim {
                rotation_deg,
                street_side_c_deg,
                tilt_deg,
                roll_deg,
            });
            for n in 1..=Block::MAX {
                for (dy, h) in [(3.5, 10.0), (-7.25, 6.0), (0.0, 12.0)] {
                    let mut blk = Block {
                        n,
                        dx: [0.0; Block::MAX],
                        hd: [0.0; Block::MAX],
                        phi: [0.0; Block::MAX],
                        gamma: [0.0; Block::MAX],
                    };
                    for j in 0..n {
                        blk.dx[j] = -40.0 + 6.3 * j as f64;
                    }
                    let f = FrameAngles::new(&blk, &att, dy, h);
                    for j in 0..n {
                        let (c, g) = att.c_gamma([blk.dx[j], dy, -h]);
                        assert_eq!(
                            (f.c[j].to_bits(), f.gamma[j].to_bits()),
                            (c.to_bits(), g.to_bits()),
                            "n {n}, j {j}, dy {dy}: ({}, {}) vs ({c}, {g})",
                            f.c[j],
                            f.gamma[j]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn other_options_fall_back_to_the_surface_lookup() {
        let s = Surface::builtin("R3").unwrap();
        for opts in [
            LookupOptions {
                interpolation: RInterpolation::Quadratic,
                undefined: UndefinedCells::Zero,
            },
            LookupOptions {
                interpolation: RInterpolation::Bilinear,
                undefined: UndefinedCells::ClampToLastDefined,
            },
        ] {
            let look = RLookup::new(&s, opts);
            assert!(look.fast.is_none());
            assert_eq!(look.r(33.3, 4.4), s.r_with(33.3, 4.4, &opts));
        }
    }

    /// The branch-free β equals the wrap-then-fold form (azimuth of point → foot minus the
    /// observer's, into [0°, 360°), then folded at 180°) to rounding, and stays in [0°, 180°],
    /// over the whole domain of the azimuths and at its edges.
    #[test]
    fn beta_from_azimuths_is_the_folded_difference() {
        fn wrap_then_fold(phi: f64, phi_a: f64) -> f64 {
            let d = (phi + 180.0 - phi_a).rem_euclid(360.0);
            if d > 180.0 { 360.0 - d } else { d }
        }
        let mut next = uniform(7);
        let edges = [
            180.0,
            (-180.0f64).next_up(),
            0.0,
            -0.0,
            90.0,
            -90.0,
            179.999_999,
        ];
        let mut pairs: Vec<(f64, f64)> = (0..20_000)
            .map(|_| (360.0 * next() - 180.0, 360.0 * next() - 180.0))
            .collect();
        pairs.extend(
            edges
                .iter()
                .flat_map(|&a| edges.iter().map(move |&b| (a, b))),
        );
        for (phi, phi_a) in pairs {
            let (b, w) = (beta_from_azimuths(phi, phi_a), wrap_then_fold(phi, phi_a));
            assert!((0.0..=180.0).contains(&b), "β({phi}, {phi_a}) = {b}");
            assert!(
                (b - w).abs() <= 1e-12,
                "β({phi}, {phi_a}) = {b}, folded {w}"
            );
        }
    }

    #[test]
    fn beta_from_azimuths_matches_plan_angle() {
        use crate::calc::frame::beta_deg;
        let cases: [([f64; 2], [f64; 2]); 4] = [
            ([50.0, 0.0], [10.0, 0.0]),
            ([50.0, 3.0], [-10.0, 4.0]),
            ([60.0, -2.0], [1.0, -9.0]),
            ([-40.0, 1.0], [7.0, 7.0]),
        ];
        for (a, b) in cases {
            let phi = (-b[1]).atan2(-b[0]).to_degrees(); // foot → point is −b
            let phi_a = a[1].atan2(a[0]).to_degrees();
            assert!((beta_from_azimuths(phi, phi_a) - beta_deg(a, b)).abs() < 1e-12);
        }
    }
}
