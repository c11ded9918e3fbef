//! The reduced QP's two solution paths (the unconstrained minimiser, clarabel) and the
//! last solution, whichever path found it.
//!
//! A strictly convex QP whose unconstrained minimiser `x = -P^-1 q` satisfies every
//! inequality row has that minimiser as its optimum, with all multipliers 0 (the KKT
//! conditions hold exactly). The balancer's bounds bind on a minority of steps (joint
//! limits near their ends, the CoM near a sole's edge), so trying the minimiser first
//! (one 17x17 Cholesky solve) and calling clarabel only when a row would be violated
//! gives the same answer at a fraction of the cost: the classic first step of dual
//! active-set methods (Goldfarb-Idnani), with clarabel as the solver of the rest.

use clarabel::solver::{IPSolver, SolverStatus};
use nalgebra::{Cholesky, DMatrix, DVectorViewMut, Dyn};

use crate::error::BalanceError;

use super::BalanceQp;

impl BalanceQp {
    /// Takes this attempt's `P`, `q`: factors `P` for the unconstrained path; clarabel
    /// gets them only if it is called ([`BalanceQp::run_solver`]).
    pub(in crate::qp) fn load_objective(&mut self) {
        if self.config.unconstrained_first {
            self.chol.factor(&self.layout.p_pattern, &self.p_nz);
        }
        self.objective_pending = true;
    }

    /// The unconstrained path (see [`self`]): true, with the solution in
    /// `sol`, when `x = -P^-1 q` satisfies every row of `A x <= b`.
    pub(in crate::qp) fn try_unconstrained(&mut self) -> bool {
        // Cleared first: a clarabel call refused before solving must not inherit it.
        self.sol.unconstrained = false;
        if !self.config.unconstrained_first || !self.chol.is_factored() {
            return false;
        }
        self.chol.solve_negated(&self.q_z, &mut self.sol.x);
        if !self.sol.x.iter().all(|v| v.is_finite()) {
            return false;
        }
        let nz = self.layout.nz();
        for r in 0..self.b.len() {
            let mut ax = 0.0;
            for c in 0..nz {
                ax += self.a_rows[(r, c)] * self.sol.x[c];
            }
            let slack = self.b[r] - ax;
            // A NaN row goes to clarabel too (whose failure handling applies).
            if slack.is_nan() || slack < 0.0 {
                return false;
            }
            self.sol.s[r] = slack;
        }
        self.sol.z.fill(0.0);
        self.sol.iterations = 0;
        self.sol.unconstrained = true;
        true
    }

    /// Hands clarabel this attempt's `P`, `q` if it does not have them yet, updates `A`, `b`
    /// and solves. `Ok(true)` when clarabel reports a (near) optimum; `Err` when it
    /// refuses the objective (its structure is fixed, so that is a bug, not bad input).
    pub(in crate::qp) fn run_solver(&mut self) -> Result<bool, BalanceError> {
        if self.objective_pending {
            if self.solver.update_P(&self.p_nz).is_err() || self.solver.update_q(&self.q_z).is_err()
            {
                return Err(BalanceError::Solver(
                    "update_P/update_q refused the data".into(),
                ));
            }
            self.objective_pending = false;
        }
        if self.solver.update_A(&self.a_nz).is_err() || self.solver.update_b(&self.b).is_err() {
            // Not solved: report no iterations rather than the last solve's.
            self.sol.iterations = 0;
            return Ok(false);
        }
        self.solver.solve();
        let sol = &self.solver.solution;
        self.sol.x.copy_from_slice(&sol.x);
        self.sol.s.copy_from_slice(&sol.s);
        self.sol.z.copy_from_slice(&sol.z);
        self.sol.iterations = sol.iterations;
        self.sol.unconstrained = false;
        if !matches!(sol.status, SolverStatus::Solved) {
            tracing::debug!(status = ?sol.status, iterations = sol.iterations, "balance QP not solved");
        }
        Ok(matches!(
            sol.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) && sol.x.iter().all(|v| v.is_finite()))
    }
}

/// The last solution of the reduced QP in clarabel's form: `A x + s = b`, `s >= 0`,
/// multipliers `z >= 0`.
#[derive(Debug, Clone)]
pub(super) struct QpSolution {
    /// Unknowns `z` of the reduced problem (null-space coordinates and free joints).
    pub x: Vec<f64>,
    /// Slacks of the inequality rows.
    pub s: Vec<f64>,
    /// Multipliers of the inequality rows.
    pub z: Vec<f64>,
    /// clarabel interior-point iterations (0 on the unconstrained path).
    pub iterations: u32,
    /// Found as the unconstrained minimiser (clarabel not called).
    pub unconstrained: bool,
}

impl QpSolution {
    /// An all-zero solution for `n` unknowns and `m` rows.
    pub fn zeros(n: usize, m: usize) -> Self {
        Self {
            x: vec![0.0; n],
            s: vec![0.0; m],
            z: vec![0.0; m],
            iterations: 0,
            unconstrained: false,
        }
    }
}

/// Dense Cholesky factor `P = L L'` of the small reduced Hessian, on nalgebra's
/// [`Cholesky`], with its storage kept between steps (nothing here allocates after
/// `new` while `P` stays positive definite).
#[derive(Debug, Clone)]
pub(super) struct DenseCholesky {
    n: usize,
    /// Storage of the next matrix to factor (empty while `factor` holds it).
    work: DMatrix<f64>,
    factor: Option<Cholesky<f64, Dyn>>,
}

impl DenseCholesky {
    /// Workspace for `n x n` matrices.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            work: DMatrix::zeros(n, n),
            factor: None,
        }
    }

    /// Factors the symmetric matrix given by its upper-triangular entries `(i, j)`,
    /// `i <= j` (clarabel's `P` pattern) and their values. False (and no factor) when
    /// the matrix is not numerically positive definite.
    pub fn factor(&mut self, pattern: &[(usize, usize)], values: &[f64]) -> bool {
        let n = self.n;
        let mut m = match self.factor.take() {
            Some(c) => c.unpack_dirty(),
            None if self.work.nrows() == n => std::mem::take(&mut self.work),
            // Only after a refused factor (P not positive definite).
            None => DMatrix::zeros(n, n),
        };
        m.fill(0.0);
        let mut scale: f64 = 0.0;
        for (&(i, j), &v) in pattern.iter().zip(values) {
            // nalgebra reads the lower triangle: entry (i, j) goes to (j, i).
            m[(j, i)] = v;
            if i == j {
                scale = scale.max(v.abs());
            }
        }
        let Some(c) = Cholesky::new(m) else {
            return false;
        };
        // A pivot this small relative to the largest diagonal entry means P is singular
        // to working precision: the minimiser would be noise, so leave it to clarabel.
        let tiny = scale * n as f64 * f64::EPSILON;
        if !(0..n).all(|k| c.l_dirty()[(k, k)].powi(2) > tiny) {
            self.work = c.unpack_dirty();
            return false;
        }
        self.factor = Some(c);
        true
    }

    /// Whether the last `factor` succeeded.
    pub fn is_factored(&self) -> bool {
        self.factor.is_some()
    }

    /// `x = -P^-1 q` with the last factor (`x` untouched without one).
    pub fn solve_negated(&self, q: &[f64], x: &mut [f64]) {
        let Some(c) = &self.factor else { return };
        for (xi, qi) in x.iter_mut().zip(q) {
            *xi = -qi;
        }
        let n = self.n;
        c.solve_mut(&mut DVectorViewMut::from_slice(x, n));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn upper_pattern(n: usize) -> Vec<(usize, usize)> {
        (0..n).flat_map(|j| (0..=j).map(move |i| (i, j))).collect()
    }

    #[test]
    fn solves_a_hand_computed_system() {
        // P = [[4, 2], [2, 3]], q = [2, 1]: x = -P^-1 q = -[0.5, 0] .
        let pat = upper_pattern(2);
        let mut c = DenseCholesky::new(2);
        assert!(c.factor(&pat, &[4.0, 2.0, 3.0]));
        let mut x = [0.0; 2];
        c.solve_negated(&[2.0, 1.0], &mut x);
        assert!((x[0] + 0.5).abs() < 1e-15 && x[1].abs() < 1e-15, "{x:?}");
    }

    #[test]
    fn matches_nalgebra_on_a_random_spd_matrix() {
        let n = 17;
        let m =
            nalgebra::DMatrix::<f64>::from_fn(n, n, |i, j| ((i * 7 + j * 13) % 11) as f64 - 5.0);
        let p = &m * m.transpose() + nalgebra::DMatrix::identity(n, n) * 1e-3;
        let q = nalgebra::DVector::<f64>::from_fn(n, |i, _| (i as f64).sin());
        let pat = upper_pattern(n);
        let vals: Vec<f64> = pat.iter().map(|&(i, j)| p[(i, j)]).collect();
        let mut c = DenseCholesky::new(n);
        assert!(c.factor(&pat, &vals));
        let mut x = vec![0.0; n];
        c.solve_negated(q.as_slice(), &mut x);
        let want = -p.clone().cholesky().unwrap().solve(&q);
        for i in 0..n {
            assert!((x[i] - want[i]).abs() < 1e-9 * (1.0 + want[i].abs()), "{i}");
        }
    }

    #[test]
    fn refuses_an_indefinite_or_singular_matrix() {
        let pat = upper_pattern(2);
        let mut c = DenseCholesky::new(2);
        assert!(!c.factor(&pat, &[1.0, 2.0, 1.0])); // eigenvalues 3, -1
        assert!(!c.is_factored());
        assert!(!c.factor(&pat, &[1.0, 1.0, 1.0])); // singular
        assert!(!c.factor(&pat, &[f64::NAN, 0.0, 1.0]));
    }
}
