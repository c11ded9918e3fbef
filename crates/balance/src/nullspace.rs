//! `NullSpace`: orthonormal null-space basis and minimum-norm particular solution of a
//! wide matrix `A` (m x n, m <= n) by Householder QR of `A^T`, in preallocated buffers.
//!
//! Used to eliminate the fixed-feet equalities `A y = b` from the balancer QP:
//! `y = y_p + N z` with `A N = 0`, `N^T N = I`, `y_p` the minimum-norm solution.

use nalgebra::{DMatrix, DVector};

/// Householder factorisation workspace for a fixed shape (m x n).
#[derive(Debug, Clone)]
pub struct NullSpace {
    m: usize,
    n: usize,
    /// `A^T` reduced in place: R in the top m x m upper triangle.
    work: DMatrix<f64>,
    /// Householder vectors (column k has zeros above row k).
    v: DMatrix<f64>,
    beta: DVector<f64>,
    basis: DMatrix<f64>,
    w: DVector<f64>,
    rank_deficient: bool,
}

impl NullSpace {
    /// Workspace for `m` constraints on `n` unknowns (`m <= n`).
    pub fn new(m: usize, n: usize) -> Self {
        assert!(m <= n, "NullSpace needs m <= n");
        Self {
            m,
            n,
            work: DMatrix::zeros(n, m),
            v: DMatrix::zeros(n, m),
            beta: DVector::zeros(m),
            basis: DMatrix::zeros(n, n - m),
            w: DVector::zeros(m),
            rank_deficient: false,
        }
    }

    /// Factorises `a` (m x n); afterwards `basis()` spans (a subspace of) its null space.
    pub fn factor(&mut self, a: &DMatrix<f64>) {
        debug_assert_eq!(a.shape(), (self.m, self.n));
        let (m, n) = (self.m, self.n);
        self.work.tr_copy_from(a);
        self.v.fill(0.0);
        let scale = a.amax().max(f64::MIN_POSITIVE);
        self.rank_deficient = false;
        for k in 0..m {
            let norm = self.work.view((k, k), (n - k, 1)).norm();
            if norm <= 1e-12 * scale {
                // Dependent row: no reflection. The basis stays orthogonal to A's rows.
                self.beta[k] = 0.0;
                self.work[(k, k)] = 0.0;
                self.rank_deficient = true;
                continue;
            }
            let x0 = self.work[(k, k)];
            let alpha = if x0 >= 0.0 { -norm } else { norm };
            for i in k..n {
                self.v[(i, k)] = self.work[(i, k)];
            }
            self.v[(k, k)] -= alpha;
            let vv: f64 = (k..n).map(|i| self.v[(i, k)] * self.v[(i, k)]).sum();
            self.beta[k] = 2.0 / vv;
            for j in k + 1..m {
                let dot: f64 = (k..n).map(|i| self.v[(i, k)] * self.work[(i, j)]).sum();
                let f = self.beta[k] * dot;
                for i in k..n {
                    self.work[(i, j)] -= f * self.v[(i, k)];
                }
            }
            self.work[(k, k)] = alpha;
            for i in k + 1..n {
                self.work[(i, k)] = 0.0;
            }
        }
        // basis = H_0 ... H_{m-1} [0; I]
        self.basis.fill(0.0);
        for j in 0..n - m {
            self.basis[(m + j, j)] = 1.0;
        }
        for k in (0..m).rev() {
            if self.beta[k] == 0.0 {
                continue;
            }
            for j in 0..n - m {
                let dot: f64 = (k..n).map(|i| self.v[(i, k)] * self.basis[(i, j)]).sum();
                let f = self.beta[k] * dot;
                for i in k..n {
                    self.basis[(i, j)] -= f * self.v[(i, k)];
                }
            }
        }
    }

    /// Orthonormal basis (n x (n - m)) of the null space of the last factorised matrix.
    pub fn basis(&self) -> &DMatrix<f64> {
        &self.basis
    }

    /// True when the last matrix had (numerically) dependent rows.
    pub fn rank_deficient(&self) -> bool {
        self.rank_deficient
    }

    /// Minimum-norm `y` with `A y = b` (dependent rows dropped), written into `out`.
    pub fn particular(&mut self, b: &DVector<f64>, out: &mut DVector<f64>) {
        let (m, n) = (self.m, self.n);
        // A = R^T Q1^T: solve R^T w = b (forward substitution), then y = Q [w; 0].
        for i in 0..m {
            let r = self.work[(i, i)];
            if r == 0.0 {
                self.w[i] = 0.0;
                continue;
            }
            let mut s = b[i];
            for j in 0..i {
                s -= self.work[(j, i)] * self.w[j];
            }
            self.w[i] = s / r;
        }
        out.fill(0.0);
        for i in 0..m {
            out[i] = self.w[i];
        }
        for k in (0..m).rev() {
            if self.beta[k] == 0.0 {
                continue;
            }
            let dot: f64 = (k..n).map(|i| self.v[(i, k)] * out[i]).sum();
            let f = self.beta[k] * dot;
            for i in k..n {
                out[i] -= f * self.v[(i, k)];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_orthonormal_null_and_particular_solves() {
        let a = DMatrix::from_fn(4, 7, |i, j| {
            ((i * 7 + j) as f64 * 0.37).sin() + (i == j) as u8 as f64
        });
        let mut ns = NullSpace::new(4, 7);
        ns.factor(&a);
        let n = ns.basis().clone();
        assert!((a.clone() * &n).amax() < 1e-13);
        assert!((n.transpose() * &n - DMatrix::identity(3, 3)).amax() < 1e-13);
        let b = DVector::from_vec(vec![0.1, -0.2, 0.3, 0.05]);
        let mut y = DVector::zeros(7);
        ns.particular(&b, &mut y);
        assert!((a.clone() * &y - &b).amax() < 1e-13);
        // minimum norm: orthogonal to the null space
        assert!((n.transpose() * &y).amax() < 1e-13);
    }

    #[test]
    fn dependent_rows_keep_basis_valid() {
        let mut a = DMatrix::from_fn(3, 5, |i, j| ((i + 2 * j) as f64).cos());
        let r0 = a.row(0).clone_owned();
        a.row_mut(2).copy_from(&(r0 * 2.0));
        let mut ns = NullSpace::new(3, 5);
        ns.factor(&a);
        assert!(ns.rank_deficient());
        assert!((a * ns.basis()).amax() < 1e-12);
    }
}
