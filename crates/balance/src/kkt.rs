//! KKT residuals of a solved QP in clarabel's form, computed from the problem data the
//! caller built, so tests do not have to trust the solver's own report.
//!
//! Problem: `min 1/2 x'Px + q'x  s.t.  A x + s = b,  s >= 0` (nonnegative cone; the
//! first `zero_rows` rows are a zero cone, `s = 0`). Optimality: primal feasibility
//! `Ax + s = b`, `s in K`; dual feasibility `z in K*`; stationarity `Px + q + A'z = 0`;
//! complementarity `s'z = 0`.

use clarabel::algebra::CscMatrix;

/// Scaled KKT residuals (each dimensionless; 0 at an exact optimum).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KktResiduals {
    /// `|Ax + s - b|_inf / (1 + max(|Ax|_inf, |b|_inf))`.
    pub primal: f64,
    /// `|Px + q + A'z|_inf / (1 + max(|Px|_inf, |q|_inf, |A'z|_inf))`.
    pub stationarity: f64,
    /// `|s'z| / (1 + max(|x'Px|, |q'x|))` (the duality gap of a QP).
    pub complementarity: f64,
    /// Worst cone violation: `max(0, -min s, -min z)` over nonnegative rows, and
    /// `max |s|` over zero rows.
    pub cone: f64,
}

impl KktResiduals {
    /// Largest of the four residuals.
    pub fn worst(&self) -> f64 {
        self.primal
            .max(self.stationarity)
            .max(self.complementarity)
            .max(self.cone)
    }
}

fn inf_norm(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |m, x| m.max(x.abs()))
}

/// `y = M x` for a CSC matrix; `upper_symmetric` mirrors the strict upper triangle.
fn csc_mul(m: &CscMatrix<f64>, x: &[f64], y: &mut [f64], upper_symmetric: bool) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for j in 0..m.n {
        for k in m.colptr[j]..m.colptr[j + 1] {
            let i = m.rowval[k];
            y[i] += m.nzval[k] * x[j];
            if upper_symmetric && i != j {
                y[j] += m.nzval[k] * x[i];
            }
        }
    }
}

/// KKT residuals of `(x, s, z)` for the problem `(P upper-triangular, q, A, b)`.
#[allow(clippy::too_many_arguments)]
pub fn kkt_residuals(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    zero_rows: usize,
    x: &[f64],
    s: &[f64],
    z: &[f64],
) -> KktResiduals {
    let (n, m) = (q.len(), b.len());
    let mut px = vec![0.0; n];
    csc_mul(p, x, &mut px, true);
    let mut ax = vec![0.0; m];
    csc_mul(a, x, &mut ax, false);
    let mut atz = vec![0.0; n];
    for (j, atz_j) in atz.iter_mut().enumerate().take(a.n) {
        for k in a.colptr[j]..a.colptr[j + 1] {
            *atz_j += a.nzval[k] * z[a.rowval[k]];
        }
    }
    let primal = inf_norm((0..m).map(|i| ax[i] + s[i] - b[i]))
        / (1.0 + inf_norm(ax.iter().copied()).max(inf_norm(b.iter().copied())));
    let stationarity = inf_norm((0..n).map(|i| px[i] + q[i] + atz[i]))
        / (1.0
            + inf_norm(px.iter().copied())
                .max(inf_norm(q.iter().copied()))
                .max(inf_norm(atz.iter().copied())));
    let xpx: f64 = (0..n).map(|i| x[i] * px[i]).sum();
    let qx: f64 = (0..n).map(|i| x[i] * q[i]).sum();
    let sz: f64 = (zero_rows..m).map(|i| s[i] * z[i]).sum();
    let complementarity = sz.abs() / (1.0 + xpx.abs().max(qx.abs()));
    let mut cone: f64 = 0.0;
    for i in 0..m {
        if i < zero_rows {
            cone = cone.max(s[i].abs());
        } else {
            cone = cone.max(-s[i]).max(-z[i]);
        }
    }
    KktResiduals {
        primal,
        stationarity,
        complementarity,
        cone,
    }
}
