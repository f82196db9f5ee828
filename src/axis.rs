//! Look-ups on an ascending axis (the C and γ angles of an intensity table, the tan ε and β
//! of an r-table): which cell a value lies in and its fraction there. The tables build these
//! indices once, when they are made, so a calculation that uses a table many times (the
//! optimiser scores thousands of layouts with the same photometry and surface) does not
//! rebuild them.

/// The last cell's index of an axis as a float, an integer in [0, i32::MAX]: the bound of
/// [`floor_index`], made only by [`CellTop::new`], so that the truncation there is always in
/// range. The look-up tables store it, so the hot path does not convert it on every call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CellTop(f64);

impl CellTop {
    /// The bound for last cell index `last` (clamped to i32::MAX; no axis here comes near).
    pub(crate) fn new(last: usize) -> Self {
        CellTop(last.min(i32::MAX as usize) as f64)
    }

    /// The index as an integer.
    pub(crate) fn index(self) -> usize {
        self.0 as usize
    }
}

/// `(v as usize).min(top)` (NaN → 0, below 0 → 0) by one truncating conversion: Rust's
/// saturating `f64 as usize` costs a compare-and-fix sequence on x86-64, and it runs several
/// times per luminaire·point on the hot path (docs/PERFORMANCE.md). Clamping to
/// [0, top] first (`max` takes the number when v is NaN) leaves a value that truncates the
/// same way.
#[inline(always)]
pub(crate) fn floor_index(v: f64, top: CellTop) -> usize {
    let v = v.max(0.0).min(top.0);
    // SAFETY: v is in [0, top] ⊂ [0, i32::MAX] (a `CellTop` is an integer in that range),
    // so the truncation is in range.
    unsafe { v.to_int_unchecked::<i32>() as usize }
}

/// Equidistant step of an axis (nodes within 1e-9·step of a0 + i·step), if it is one.
pub(crate) fn uniform_step(v: &[f64]) -> Option<f64> {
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

/// 1/(a[i+1] − a[i]) for every cell of an ascending axis (one entry fewer than the axis).
pub(crate) fn inverse_gaps(axis: &[f64]) -> Vec<f64> {
    axis.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect()
}

/// A fraction within its cell, t clamped to [0, 1] by a max and a min (two instructions; the
/// `clamp` they replace tests each bound and keeps a NaN): the same number for every t that
/// is not NaN (t = −0 aside, which gives ±0, weights the interpolations identically), and 0
/// for NaN, so that a look-up never returns NaN from its fraction.
#[inline(always)]
#[allow(clippy::manual_clamp)] // `clamp` is what this replaces: it keeps a NaN and costs two tests
pub(crate) fn unit_fraction(t: f64) -> f64 {
    t.max(0.0).min(1.0)
}

/// Interval index of an ascending axis by buckets of half the smallest node gap: bucket m
/// holds the cell of its start, and a point of the bucket is at most one node away from it
/// (a bucket, rounding included, is shorter than any gap), so one compare each way finds
/// the cell without a loop or a data-dependent branch.
///
/// **Aligned buckets.** When the axis starts at 0 and every node is a multiple of a power
/// of two w (the CIE r-tables: β in whole degrees, w = 1°; tan ε in quarters, w = 0.25),
/// the buckets are w wide and start at nodes' multiples. Then x·(1/w) is exact (a power of
/// two), no node lies inside a bucket, and the bucket's start cell is x's cell: one load,
/// no compare (same cell, same fraction, so the same numbers bit for bit).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Bucket {
    /// The axis itself (n ≥ 2 nodes), so that [`Bucket::locate`] reads only arrays whose
    /// lengths it fixed: `start` holds cells ≤ n − 2, `inv_gap` has n − 1 entries.
    axis: Vec<f64>,
    first: f64,
    inv_w: f64,
    start: Vec<u16>,
    /// The last bucket's index (start.len() − 1), for [`floor_index`].
    top: CellTop,
    /// 1/(axis[i+1] − axis[i]): fractions by multiplication (see `locate_axis`).
    inv_gap: Vec<f64>,
    /// Buckets aligned with the nodes (see the type's doc): the start cell is the cell.
    aligned: bool,
}

/// Most buckets of an aligned index (β in 1° steps needs 181, tan ε in quarters to 12 needs 49).
const ALIGNED_MAX_BUCKETS: f64 = 4096.0;

/// The largest power of two w ≤ the smallest gap `gap` of which every node of `axis` is an
/// exact multiple, for an axis starting at 0 with at most [`ALIGNED_MAX_BUCKETS`] buckets.
fn aligned_width(axis: &[f64], gap: f64, span: f64) -> Option<f64> {
    if axis[0] != 0.0 {
        return None;
    }
    // a power of two just above the gap, halved until it is not above it
    let mut w = 2f64.powi(gap.log2().ceil() as i32);
    while w > gap {
        w /= 2.0;
    }
    while span / w <= ALIGNED_MAX_BUCKETS && w.is_normal() {
        // a / w is exact (w a power of two, a normal): an integer iff a is a multiple of w
        if axis.iter().all(|&a| (a / w).fract() == 0.0) {
            return Some(w);
        }
        w /= 2.0;
    }
    None
}

impl Bucket {
    /// Bytes of its look-up arrays on the heap.
    pub(crate) fn heap_bytes(&self) -> usize {
        self.start.capacity() * std::mem::size_of::<u16>()
            + (self.inv_gap.capacity() + self.axis.capacity()) * std::mem::size_of::<f64>()
    }

    pub(crate) fn new(axis: &[f64]) -> Option<Self> {
        let n = axis.len();
        if !(2..=u16::MAX as usize).contains(&n) {
            return None;
        }
        let gap = axis
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        let span = axis[n - 1] - axis[0];
        // half the gap must be a normal number (the bucket width; subnormal gaps such as
        // [0, 5e-324] would give zero-width buckets)
        if gap.is_nan() || !(gap / 2.0).is_normal() || span / gap > 50_000.0 {
            return None;
        }
        let aligned = aligned_width(axis, gap, span);
        let (w, m) = match aligned {
            // span / w is an integer: the last bucket starts at the last node
            Some(w) => (w, (span / w) as usize),
            None => (gap / 2.0, (span / (gap / 2.0)).ceil() as usize + 1),
        };
        let start: Vec<u16> = (0..=m)
            .map(|b| Self::cell(axis, axis[0] + b as f64 * w) as u16)
            .collect();
        Some(Self {
            axis: axis.to_vec(),
            first: axis[0],
            inv_w: 1.0 / w,
            // at most 100 002 buckets (span/gap ≤ 50 000, two per gap)
            top: CellTop::new(start.len() - 1),
            start,
            inv_gap: inverse_gaps(axis),
            aligned: aligned.is_some(),
        })
    }

    /// The axis the index was built on.
    pub(crate) fn axis(&self) -> &[f64] {
        &self.axis
    }

    /// True when the buckets are aligned with the nodes (see the type's doc).
    pub(crate) fn is_aligned(&self) -> bool {
        self.aligned
    }

    /// The cell by binary search: largest i with axis[i] ≤ x, clamped to [0, n − 2].
    pub(crate) fn cell(axis: &[f64], x: f64) -> usize {
        axis.partition_point(|&a| a <= x)
            .saturating_sub(1)
            .min(axis.len() - 2)
    }

    /// Same cell as [`Bucket::cell`] on the bucket's own axis for x in [axis[0], axis[n − 1]],
    /// and its fraction. x lies within a bucket width (plus rounding) of its bucket's start,
    /// and no two nodes are that close, so the cell is the start's cell, one below (x rounded
    /// into the bucket from below a node) or one above (a node between the start and x).
    /// With aligned buckets the start's cell is the cell (b = ⌊x/w⌋ exactly, no node inside
    /// the bucket; below 0 and beyond the last node the clamped buckets give the clamped cells).
    ///
    /// The reads go without bounds checks: `new` fixed every length they depend on (see
    /// the SAFETY notes), and this look-up runs for every r value on the hot path.
    #[inline(always)]
    pub(crate) fn locate(&self, x: f64) -> (usize, f64) {
        let (axis, n) = (&self.axis, self.axis.len());
        let s = self.start_cell(x);
        let i = if self.aligned {
            s
        } else {
            // SAFETY: s ≤ n − 2 (every start is a `cell`, clamped to n − 2); i + 1 is read
            // only when i + 2 < n.
            unsafe {
                let i = s - (s > 0 && *axis.get_unchecked(s) > x) as usize;
                i + (i + 2 < n && *axis.get_unchecked(i + 1) <= x) as usize
            }
        };
        // i ≤ n − 2: s ≤ n − 2, one down only from s > 0, one up only when i + 2 < n
        (i, self.fraction(i, x))
    }

    /// [`Bucket::locate`] of four values: on aligned buckets the same operations lane by
    /// lane, in loops the compiler turns into vector arithmetic (the reads stay scalar
    /// loads), so the same cells and fractions bit for bit; other buckets locate lane by lane.
    #[inline(always)]
    pub(crate) fn locate_lanes(&self, x: [f64; 4]) -> ([usize; 4], [f64; 4]) {
        if !self.aligned {
            let [a, b, c, d] = x.map(|v| self.locate(v));
            return ([a.0, b.0, c.0, d.0], [a.1, b.1, c.1, d.1]);
        }
        self.locate_lanes_aligned(x)
    }

    /// [`Bucket::locate_lanes`] for buckets known to be aligned ([`Bucket::is_aligned`];
    /// debug builds assert it), without the test: the start cell is the cell.
    #[inline(always)]
    pub(crate) fn locate_lanes_aligned(&self, x: [f64; 4]) -> ([usize; 4], [f64; 4]) {
        debug_assert!(self.aligned);
        let i = x.map(|v| self.start_cell(v));
        let mut f = [0.0; 4];
        for l in 0..4 {
            f[l] = self.fraction(i[l], x[l]);
        }
        (i, f)
    }

    /// The cell at the start of x's bucket, ≤ n − 2 (x's cell when the buckets are aligned).
    #[inline(always)]
    fn start_cell(&self, x: f64) -> usize {
        let b = floor_index((x - self.first) * self.inv_w, self.top);
        debug_assert!(b < self.start.len());
        // SAFETY: b ≤ top = start.len() − 1 (floor_index clamps to top).
        let s = unsafe { *self.start.get_unchecked(b) } as usize;
        debug_assert!(s + 2 <= self.axis.len() && self.inv_gap.len() == self.axis.len() - 1);
        s
    }

    /// x's fraction in cell i ≤ n − 2, in [0, 1].
    #[inline(always)]
    fn fraction(&self, i: usize, x: f64) -> f64 {
        debug_assert!(i + 2 <= self.axis.len());
        // SAFETY: i ≤ n − 2 (the callers' cells), axis.len() = n, inv_gap.len() = n − 1 (`new`).
        let (a, g) = unsafe { (*self.axis.get_unchecked(i), *self.inv_gap.get_unchecked(i)) };
        unit_fraction((x - a) * g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::{Surface, builtin_names};

    /// `unit_fraction` is `clamp(0, 1)` (the sign of a zero aside) on sampled numbers: the
    /// infinities, tiny ones, a grid across [−1.25, 1.25] and each grid value's neighbours one
    /// ulp away; and 0 for NaN.
    #[test]
    fn unit_fraction_is_the_clamp() {
        let mut vs = vec![f64::INFINITY, f64::NEG_INFINITY, 1e-300, -1e-300, 1.0, 0.0];
        for k in -40..=40 {
            let v = k as f64 / 32.0;
            vs.extend([v, v.next_up(), v.next_down()]);
        }
        for v in vs {
            assert_eq!(unit_fraction(v), v.clamp(0.0, 1.0), "{v:e}");
        }
        assert_eq!(unit_fraction(f64::NAN), 0.0);
        assert_eq!(unit_fraction(-0.0), 0.0);
    }

    /// `floor_index` is the saturating cast it replaces, clamped to `top`: NaN, infinities,
    /// negatives, values just below and above integers and beyond `top`.
    #[test]
    fn floor_index_is_the_saturating_cast() {
        let mut vs = vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            0.0,
            -1e300,
            1e300,
        ];
        for k in -3..=40 {
            let k = k as f64;
            vs.extend([k, k.next_up(), k.next_down(), k + 0.5, k - 1e-9]);
        }
        for top in [0usize, 1, 7, 8, 35, i32::MAX as usize] {
            for &v in &vs {
                assert_eq!(
                    floor_index(v, CellTop::new(top)),
                    (v as usize).min(top),
                    "v = {v:e}, top = {top}"
                );
            }
        }
    }

    /// The bucket cell is the binary-search cell on every axis of the built-in tables and the
    /// fixture photometry, at nodes, one ulp either side of them, between them and at random.
    /// Axes whose smallest gap is subnormal (or whose half-gap rounds to zero) get no bucket
    /// index, and no panic: their look-ups fall back to the binary search.
    #[test]
    fn subnormal_gaps_get_no_bucket() {
        for axis in [
            vec![0.0, 5e-324],
            vec![0.0, 1e-310, 1.0],
            vec![1.0, 1.0 + f64::EPSILON],
        ] {
            let b = Bucket::new(&axis);
            if let Some(b) = &b {
                for x in [axis[0], axis[axis.len() - 1], f64::NAN] {
                    assert!(b.locate(x).0 + 2 <= axis.len(), "{axis:?} at {x}");
                }
            }
            assert!(b.is_none() || axis[1] - axis[0] > 1e-300, "{axis:?}");
        }
    }

    #[test]
    fn bucket_cell_equals_binary_search() {
        let mut axes: Vec<Vec<f64>> = Vec::new();
        for name in builtin_names() {
            if let Surface::Table(t) = Surface::builtin(name).unwrap() {
                let Some((tan_idx, beta_idx)) = t.axis_index() else {
                    panic!("{name}: the standard grid is bucketed");
                };
                // tan ε in quarters, β in whole degrees, both from 0: one load per look-up
                assert!(
                    tan_idx.is_aligned() && beta_idx.is_aligned(),
                    "{name}: aligned buckets"
                );
                axes.push(t.tan_eps().to_vec());
                axes.push(t.beta().to_vec());
            }
        }
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/photometry");
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let Ok(text) = std::fs::read_to_string(&p) else {
                continue;
            };
            if let Ok(parsed) = crate::photometry::parse(&text, &Default::default()) {
                let t = &parsed.photometry.table;
                axes.extend([t.c_angles().to_vec(), t.gamma_angles().to_vec()]);
            }
        }
        axes.push(vec![0.0, 0.1, 0.3, 0.30000000000000004 + 0.1, 7.0]);
        axes.push((0..=360).map(|i| i as f64 * 0.1).collect());
        // aligned: 2.5° steps (w = 0.5), quarters then halves; not aligned: from 1, thirds
        let aligned = [
            (0..=72).map(|i| i as f64 * 2.5).collect::<Vec<_>>(),
            vec![0.0, 0.25, 0.5, 1.0, 1.5, 2.5, 12.0],
        ];
        let unaligned = [
            vec![1.0, 2.0, 4.0, 8.0],
            vec![0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0],
        ];
        for a in &aligned {
            assert!(Bucket::new(a).unwrap().is_aligned(), "{a:?} aligned");
        }
        for a in &unaligned {
            assert!(!Bucket::new(a).unwrap().is_aligned(), "{a:?} not aligned");
        }
        axes.extend(aligned);
        axes.extend(unaligned);
        let mut seed = 99u64;
        for axis in axes {
            let Some(bk) = Bucket::new(&axis) else {
                continue;
            };
            let (lo, hi) = (axis[0], axis[axis.len() - 1]);
            let mut xs = vec![lo, hi];
            for &a in &axis {
                xs.extend([a, a.next_down(), a.next_up()]);
            }
            for _ in 0..20_000 {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                xs.push(lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64));
            }
            if bk.is_aligned() {
                // aligned buckets clamp like the binary search outside the axis too
                xs.extend([lo.next_down(), lo - 1.0, hi.next_up(), hi + 100.0, 1e300]);
            } else {
                xs.retain(|x| (lo..=hi).contains(x));
            }
            for x in &xs {
                assert_eq!(
                    bk.locate(*x).0,
                    Bucket::cell(&axis, *x),
                    "x {x} on {axis:?}"
                );
            }
            // four at a time: the same cell and fraction bits as one by one, lanes mixed
            // (NaN and values beyond the axis in with regular ones)
            xs.extend([
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                lo - 1.0,
                hi + 1.0,
            ]);
            for w in xs.windows(4).step_by(3) {
                let x4 = [w[0], w[1], w[2], w[3]];
                let (i4, f4) = bk.locate_lanes(x4);
                for l in 0..4 {
                    let (i, f) = bk.locate(x4[l]);
                    assert_eq!(
                        (i4[l], f4[l].to_bits()),
                        (i, f.to_bits()),
                        "{x4:?} on {axis:?}"
                    );
                }
            }
        }
    }
}
