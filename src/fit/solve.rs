//! The least-squares system of the r-table fit and its non-negative solution.
//!
//! Normal equations H r = g of min Σ w (a·r − b)² + priors + differences, H dense (the
//! standard grid has 29 × 20 = 580 cells: 2.7 MB). Non-negativity r ≥ 0 by a primal–dual
//! active set (the semismooth Newton method for bound-constrained quadratics, Hintermüller,
//! Ito & Kunisch 2002): solve on the free cells, free the bound cells whose gradient pulls
//! inwards, bind the free cells that went negative, until neither changes. Each step is one
//! Cholesky factorisation of the free block (≈ 65 M multiply–adds at 580 cells); the prior
//! keeps H positive definite. Why not an NNLS crate or projected gradient: the system is small
//! and dense, the prior makes it well posed, and a handful of exact solves converges where
//! a first-order method would need thousands of iterations on this conditioning.

use std::sync::atomic::{AtomicBool, Ordering};

/// Most active-set steps before the last non-negative iterate is returned.
const MAX_STEPS: usize = 60;

#[derive(Clone)]
pub(super) struct System {
    n: usize,
    h: Vec<f64>,
    g: Vec<f64>,
}

impl System {
    pub(super) fn new(n: usize) -> Self {
        Self {
            n,
            h: vec![0.0; n * n],
            g: vec![0.0; n],
        }
    }

    /// Adds w·(Σ a_c r_c − 1)² (a relative residual: the terms already divided by the
    /// measured value).
    pub(super) fn add_equation(
        &mut self,
        terms: impl Iterator<Item = (usize, f64)> + Clone,
        w: f64,
    ) {
        let n = self.n;
        for (c, a) in terms.clone() {
            self.g[c] += w * a;
            for (d, b) in terms.clone() {
                self.h[c * n + d] += w * a * b;
            }
        }
    }

    /// Adds λ (r_c − r0)².
    pub(super) fn add_prior(&mut self, c: usize, lambda: f64, r0: f64) {
        self.h[c * self.n + c] += lambda;
        self.g[c] += lambda * r0;
    }

    /// Adds λ (u r_c − v r_d − k)².
    pub(super) fn add_difference(
        &mut self,
        (c, u): (usize, f64),
        (d, v): (usize, f64),
        k: f64,
        lambda: f64,
    ) {
        let n = self.n;
        self.h[c * n + c] += lambda * u * u;
        self.h[d * n + d] += lambda * v * v;
        self.h[c * n + d] -= lambda * u * v;
        self.h[d * n + c] -= lambda * u * v;
        self.g[c] += lambda * u * k;
        self.g[d] -= lambda * v * k;
    }

    /// The diagonal entry of cell c (the data's weight on it before priors are added).
    pub(super) fn diag(&self, c: usize) -> f64 {
        self.h[c * self.n + c]
    }

    /// min ½ rᵀ H r − gᵀ r subject to r ≥ 0 (module doc). `None` when cancelled.
    pub(super) fn solve_nonnegative(&self, cancel: &AtomicBool) -> Option<Vec<f64>> {
        self.solve_nonnegative_from(&vec![1.0; self.n], cancel)
    }

    /// [`Self::solve_nonnegative`] started from the free set of `start` (its cells > 0): a
    /// nearby problem's solution saves most active-set steps.
    #[allow(clippy::needless_range_loop)] // cells indexed in H, z and the free set alike
    pub(super) fn solve_nonnegative_from(
        &self,
        start: &[f64],
        cancel: &AtomicBool,
    ) -> Option<Vec<f64>> {
        let n = self.n;
        let mut free: Vec<bool> = start.iter().map(|&v| v > 0.0).collect();
        let mut best = vec![0.0; n];
        for _ in 0..MAX_STEPS {
            if cancel.load(Ordering::Relaxed) {
                return None;
            }
            let z = self.solve_free(&free)?;
            let mut changed = false;
            for c in 0..n {
                if free[c] && z[c] < 0.0 {
                    free[c] = false;
                    changed = true;
                }
            }
            if !changed {
                best.clone_from(&z);
                // gradient H z − g at the bound cells: negative = the objective falls inwards
                for c in 0..n {
                    if !free[c] {
                        let grad: f64 =
                            (0..n).map(|d| self.h[c * n + d] * z[d]).sum::<f64>() - self.g[c];
                        if grad < -1e-12 * self.g[c].abs().max(self.h[c * n + c]) {
                            free[c] = true;
                            changed = true;
                        }
                    }
                }
                if !changed {
                    return Some(z);
                }
            } else {
                best = z.iter().map(|v| v.max(0.0)).collect();
            }
        }
        Some(best)
    }

    /// The diagonal of H⁻¹ (the posterior variance of each cell in the units of the
    /// equations' weights), from the Cholesky factor: (H⁻¹)_cc = Σ_k (L⁻¹)_kc². `None` when
    /// H is not positive definite.
    pub(super) fn inverse_diagonal(&self) -> Option<Vec<f64>> {
        let n = self.n;
        let sc: Vec<f64> = (0..n)
            .map(|c| 1.0 / self.h[c * n + c].max(f64::MIN_POSITIVE).sqrt())
            .collect();
        let mut l = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                l[i * n + j] = self.h[i * n + j] * sc[i] * sc[j];
            }
        }
        cholesky_in_place(&mut l, n)?;
        // columns of L⁻¹ by forward substitution of the unit vectors
        let mut out = vec![0.0; n];
        let mut y = vec![0.0; n];
        for c in 0..n {
            y.iter_mut().for_each(|v| *v = 0.0);
            y[c] = 1.0 / l[c * n + c];
            let mut sum = y[c] * y[c];
            for i in c + 1..n {
                let mut v = 0.0;
                for k in c..i {
                    v -= l[i * n + k] * y[k];
                }
                y[i] = v / l[i * n + i];
                sum += y[i] * y[i];
            }
            // (H⁻¹)_cc = sc_c² · ((S H S)⁻¹)_cc and ((S H S)⁻¹)_cc = Σ_i (L⁻¹)_ic²
            out[c] = sum * sc[c] * sc[c];
        }
        Some(out)
    }

    /// Solves H_FF r_F = g_F with r = 0 on the bound cells, by Cholesky with Jacobi scaling.
    fn solve_free(&self, free: &[bool]) -> Option<Vec<f64>> {
        let n = self.n;
        let idx: Vec<usize> = (0..n).filter(|&c| free[c]).collect();
        let m = idx.len();
        let mut out = vec![0.0; n];
        if m == 0 {
            return Some(out);
        }
        let sc: Vec<f64> = idx
            .iter()
            .map(|&c| 1.0 / self.h[c * n + c].max(f64::MIN_POSITIVE).sqrt())
            .collect();
        let mut l = vec![0.0; m * m];
        for i in 0..m {
            for j in 0..=i {
                l[i * m + j] = self.h[idx[i] * n + idx[j]] * sc[i] * sc[j];
            }
        }
        cholesky_in_place(&mut l, m)?;
        let mut y: Vec<f64> = (0..m).map(|i| self.g[idx[i]] * sc[i]).collect();
        // L y' = y, then Lᵀ x = y'
        for i in 0..m {
            let mut v = y[i];
            for k in 0..i {
                v -= l[i * m + k] * y[k];
            }
            y[i] = v / l[i * m + i];
        }
        for i in (0..m).rev() {
            let mut v = y[i];
            for k in i + 1..m {
                v -= l[k * m + i] * y[k];
            }
            y[i] = v / l[i * m + i];
        }
        for i in 0..m {
            out[idx[i]] = y[i] * sc[i];
        }
        Some(out)
    }
}

/// Lower Cholesky factor in place (row-major, lower triangle used); `None` when the matrix is
/// not positive definite.
fn cholesky_in_place(a: &mut [f64], m: usize) -> Option<()> {
    for j in 0..m {
        let mut d = a[j * m + j];
        for k in 0..j {
            d -= a[j * m + k] * a[j * m + k];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        a[j * m + j] = d;
        for i in j + 1..m {
            let mut v = a[i * m + j];
            for k in 0..j {
                v -= a[i * m + k] * a[j * m + k];
            }
            a[i * m + j] = v / d;
        }
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small problem whose unconstrained optimum is negative in one cell: the active set
    /// binds it at 0 and the rest solve the reduced system exactly.
    #[test]
    fn bound_cell_is_zero_and_the_rest_exact() {
        // min (r0 − 1)² + (r1 + 1)² + 0.1 (r0 − r1)²
        let mut s = System::new(2);
        s.add_prior(0, 1.0, 1.0);
        s.add_prior(1, 1.0, -1.0);
        s.add_difference((0, 1.0), (1, 1.0), 0.0, 0.1);
        let r = s.solve_nonnegative(&AtomicBool::new(false)).unwrap();
        assert_eq!(r[1], 0.0);
        // with r1 = 0: (r0 − 1)² + 0.1 r0² → r0 = 1/1.1
        assert!((r[0] - 1.0 / 1.1).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn unconstrained_positive_optimum_is_the_linear_solution() {
        let mut s = System::new(3);
        s.add_equation([(0, 1.0), (1, 2.0)].into_iter(), 1.0);
        s.add_equation([(1, 1.0), (2, 1.0)].into_iter(), 1.0);
        s.add_equation([(0, 0.5), (2, 1.5)].into_iter(), 1.0);
        for c in 0..3 {
            s.add_prior(c, 1e-9, 0.0);
        }
        let r = s.solve_nonnegative(&AtomicBool::new(false)).unwrap();
        // the exact solution (0.2, 0.4, 0.6) is positive: the active set stays empty
        for (k, want) in [0.2, 0.4, 0.6].into_iter().enumerate() {
            assert!((r[k] - want).abs() < 1e-6, "{r:?}");
        }
    }

    #[test]
    fn cancel_stops_the_solver() {
        let mut s = System::new(1);
        s.add_prior(0, 1.0, 1.0);
        assert!(s.solve_nonnegative(&AtomicBool::new(true)).is_none());
    }
}
