//! ZMP preview control on the cart-table model (Kajita et al. 2003).
//!
//! Per horizontal axis the CoM state is `[x, x', x'']` with jerk input `u`:
//! `x_{k+1} = A x_k + B u_k`, ZMP `p_k = C x_k` with `C = [1, 0, -z_c/g]` (cart-table:
//! `p = x - (z_c/g) x''`). The controller minimises
//! `Σ Qe e_k² + Δx_kᵀ Qx Δx_k + R Δu_k²` (e = p - p_ref) on the augmented incremental
//! system `x̃ = [e; Δx]`, `Ã = [[1, CA], [0, A]]`, `B̃ = [CB; B]`. Its DARE is solved by
//! fixed-point iteration to convergence, and the control law is
//! `u_k = -G_i Σ e_i - G_x x_k - Σ_{j=1..N} G_d(j) p_ref(k+j) - G_tail p_ref(k+N)`.
//!
//! `G_tail = Σ_{j>N} G_d(j) = -(G_x[0] + Σ_{j<=N} G_d(j))` treats the reference as
//! held at its last sample beyond the window. Kajita's law drops it (assumes N long
//! enough), but at N = 40 it is ~0.8% of `G_x[0]`, which makes the law depend on where
//! the origin is: a robot at rest 2 m from it would get a ~5 cm ZMP kick on its first
//! tick. With the tail the law is exactly translation invariant.

use nalgebra::{Matrix3, Matrix4, RowVector3, Vector3, Vector4};

use super::WalkError;

/// Settings of the preview controller.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PreviewConfig {
    /// Control period (s); 0.02 on NAO.
    pub dt: f64,
    /// CoM height above the sole plane (m).
    pub com_height: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// Preview length in samples (N = 40 at 20 ms is NAO's 0.8 s).
    pub horizon: usize,
    /// Weight on the ZMP tracking error (1/m²).
    pub q_error: f64,
    /// Weight on the state increments (diagonal).
    pub q_state: f64,
    /// Weight on the jerk increment.
    pub r_input: f64,
    /// DARE convergence: stop when max |P_{k+1} - P_k| <= tol · max |P_k|.
    pub dare_tolerance: f64,
    /// DARE iteration cap.
    pub dare_max_iterations: usize,
}

impl Default for PreviewConfig {
    fn default() -> Self {
        Self {
            dt: 0.02,
            com_height: 0.26,
            gravity: 9.81,
            horizon: 40,
            q_error: 1.0,
            q_state: 0.0,
            r_input: 1e-6,
            dare_tolerance: 1e-13,
            dare_max_iterations: 200_000,
        }
    }
}

/// Preview controller gains for one axis (both horizontal axes share them).
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewController {
    config: PreviewConfig,
    a: Matrix3<f64>,
    b: Vector3<f64>,
    c: RowVector3<f64>,
    p: Matrix4<f64>,
    gi: f64,
    gx: RowVector3<f64>,
    gd: Vec<f64>,
    gtail: f64,
    dare_iterations: usize,
}

/// State of one axis: cart-table state and the integral of the ZMP error.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxisState {
    /// `[x (m), x' (m/s), x'' (m/s²)]`.
    pub x: Vector3<f64>,
    /// Σ e_i (m), the ZMP error accumulated so far.
    pub error_sum: f64,
}

impl AxisState {
    /// At rest at position `x0` (m).
    pub fn at(x0: f64) -> Self {
        Self {
            x: Vector3::new(x0, 0.0, 0.0),
            error_sum: 0.0,
        }
    }
}

impl PreviewController {
    /// Build the model, solve the DARE and compute the preview gains.
    pub fn new(config: PreviewConfig) -> Result<Self, WalkError> {
        let positive = [
            ("dt", config.dt),
            ("com_height", config.com_height),
            ("gravity", config.gravity),
            ("r_input", config.r_input),
            ("q_error", config.q_error),
            ("dare_tolerance", config.dare_tolerance),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(WalkError::BadPreview {
                    field: name,
                    value: v,
                    hint: "must be a finite positive number",
                });
            }
        }
        if !(config.q_state.is_finite() && config.q_state >= 0.0) {
            return Err(WalkError::BadPreview {
                field: "q_state",
                value: config.q_state,
                hint: "must be finite and >= 0",
            });
        }
        if config.horizon == 0 {
            return Err(WalkError::BadPreview {
                field: "horizon",
                value: 0.0,
                hint: "the preview needs at least one sample (NAO: 40 at 20 ms)",
            });
        }
        let t = config.dt;
        let a = Matrix3::new(1.0, t, t * t / 2.0, 0.0, 1.0, t, 0.0, 0.0, 1.0);
        let b = Vector3::new(t * t * t / 6.0, t * t / 2.0, t);
        let c = RowVector3::new(1.0, 0.0, -config.com_height / config.gravity);

        let (at, bt) = augmented(&a, &b, &c);
        let q = Matrix4::from_diagonal(&Vector4::new(
            config.q_error,
            config.q_state,
            config.q_state,
            config.q_state,
        ));
        let r = config.r_input;

        // DARE by fixed-point (Riccati) iteration from P = Q.
        let mut p = q;
        let mut iterations = 0;
        loop {
            let next = riccati_step(&p, &at, &bt, &q, r);
            let diff = (next - p).abs().max();
            let scale = next.abs().max().max(1e-300);
            p = next;
            iterations += 1;
            if diff <= config.dare_tolerance * scale {
                break;
            }
            if iterations >= config.dare_max_iterations || !diff.is_finite() {
                return Err(WalkError::DareDiverged {
                    iterations,
                    residual: diff / scale,
                });
            }
        }

        let s = r + (bt.transpose() * p * bt)[(0, 0)];
        let i_t = Vector4::new(1.0, 0.0, 0.0, 0.0);
        let gi = (bt.transpose() * p * i_t)[(0, 0)] / s;
        // F̃ = [CA; A] is Ã without its first column.
        let f_t = at.fixed_view::<4, 3>(0, 1).into_owned();
        let gx = (bt.transpose() * p * f_t) / s;
        let ac = at - bt * (bt.transpose() * p * at) / s;
        let mut gd = Vec::with_capacity(config.horizon);
        gd.push(-gi);
        let mut xj = -ac.transpose() * p * i_t;
        for _ in 1..config.horizon {
            gd.push((bt.transpose() * xj)[(0, 0)] / s);
            xj = ac.transpose() * xj;
        }
        let gtail = -(gx[(0, 0)] + gd.iter().sum::<f64>());
        Ok(Self {
            config,
            a,
            b,
            c,
            p,
            gi,
            gx: RowVector3::new(gx[(0, 0)], gx[(0, 1)], gx[(0, 2)]),
            gd,
            gtail,
            dare_iterations: iterations,
        })
    }

    /// The settings.
    pub fn config(&self) -> &PreviewConfig {
        &self.config
    }
    /// Integral gain G_i.
    pub fn gain_integral(&self) -> f64 {
        self.gi
    }
    /// State gain G_x.
    pub fn gain_state(&self) -> [f64; 3] {
        [self.gx[0], self.gx[1], self.gx[2]]
    }
    /// Preview gains G_d(1..=N).
    pub fn gains_preview(&self) -> &[f64] {
        &self.gd
    }
    /// Tail gain on the last window sample: Σ_{j>N} G_d(j) (reference held beyond the
    /// window).
    pub fn gain_tail(&self) -> f64 {
        self.gtail
    }
    /// Riccati solution P̃ (row-major 4x4).
    pub fn riccati(&self) -> Matrix4<f64> {
        self.p
    }
    /// Iterations the DARE took to converge.
    pub fn dare_iterations(&self) -> usize {
        self.dare_iterations
    }

    /// Max-abs residual of the DARE at the stored solution, relative to max |P|.
    pub fn dare_residual(&self) -> f64 {
        let (at, bt) = augmented(&self.a, &self.b, &self.c);
        let q = Matrix4::from_diagonal(&Vector4::new(
            self.config.q_error,
            self.config.q_state,
            self.config.q_state,
            self.config.q_state,
        ));
        let next = riccati_step(&self.p, &at, &bt, &q, self.config.r_input);
        (next - self.p).abs().max() / self.p.abs().max()
    }

    /// Spectral radius bound of the closed loop Ã - B̃K̃: the largest |eigenvalue|.
    pub fn closed_loop_spectral_radius(&self) -> f64 {
        let (at, bt) = augmented(&self.a, &self.b, &self.c);
        let s = self.config.r_input + (bt.transpose() * self.p * bt)[(0, 0)];
        let ac = at - bt * (bt.transpose() * self.p * at) / s;
        ac.complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    }

    /// ZMP (m) of a state: `C x`.
    pub fn zmp(&self, s: &AxisState) -> f64 {
        (self.c * s.x)[0]
    }

    /// One control step: `reference[j]` is p_ref(k + j) for j = 0..=N (m), so
    /// `reference.len()` must be N + 1. Returns the jerk applied (m/s³).
    pub fn step(&self, s: &mut AxisState, reference: &[f64]) -> Result<f64, WalkError> {
        let n = self.gd.len();
        if reference.len() != n + 1 {
            return Err(WalkError::PreviewLength {
                got: reference.len(),
                want: n + 1,
            });
        }
        let e = self.zmp(s) - reference[0];
        s.error_sum += e;
        let mut u = -self.gi * s.error_sum - (self.gx * s.x)[0];
        for (g, r) in self.gd.iter().zip(&reference[1..]) {
            u -= g * r;
        }
        u -= self.gtail * reference[n];
        s.x = self.a * s.x + self.b * u;
        Ok(u)
    }
}

fn augmented(
    a: &Matrix3<f64>,
    b: &Vector3<f64>,
    c: &RowVector3<f64>,
) -> (Matrix4<f64>, Vector4<f64>) {
    let ca = c * a;
    let cb = (c * b)[0];
    let mut at = Matrix4::zeros();
    at[(0, 0)] = 1.0;
    for j in 0..3 {
        at[(0, j + 1)] = ca[j];
        for i in 0..3 {
            at[(i + 1, j + 1)] = a[(i, j)];
        }
    }
    let bt = Vector4::new(cb, b[0], b[1], b[2]);
    (at, bt)
}

/// `P' = Q + ÃᵀPÃ - ÃᵀPB̃ (R + B̃ᵀPB̃)⁻¹ B̃ᵀPÃ`.
fn riccati_step(
    p: &Matrix4<f64>,
    at: &Matrix4<f64>,
    bt: &Vector4<f64>,
    q: &Matrix4<f64>,
    r: f64,
) -> Matrix4<f64> {
    let pb = p * bt;
    let s = r + (bt.transpose() * pb)[(0, 0)];
    let atpb = at.transpose() * pb;
    let next = q + at.transpose() * p * at - atpb * atpb.transpose() / s;
    // Keep P exactly symmetric against round-off.
    (next + next.transpose()) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dare_converges_and_closed_loop_is_stable() {
        let c = PreviewController::new(PreviewConfig::default()).unwrap();
        assert!(c.dare_residual() < 1e-12, "residual {}", c.dare_residual());
        assert!(c.closed_loop_spectral_radius() < 1.0);
        assert_eq!(c.gains_preview().len(), 40);
    }

    #[test]
    fn constant_reference_is_tracked_with_zero_steady_error() {
        let c = PreviewController::new(PreviewConfig::default()).unwrap();
        let mut s = AxisState::at(0.0);
        let r = vec![0.05; 41];
        for _ in 0..300 {
            c.step(&mut s, &r).unwrap();
        }
        assert!((c.zmp(&s) - 0.05).abs() < 1e-6);
        assert!((s.x[0] - 0.05).abs() < 1e-6);
    }
}
