//! `StepCheck`: an independent check of the last step in the full space (sole Jacobians,
//! joint bounds, CoM) plus the KKT residuals of the reduced problem.

use nalgebra::DMatrix;

use super::BalanceQp;
use crate::kinematics::BASE_DOF;
use crate::kkt::KktResiduals;

/// Residuals of the last step, recomputed from the model rather than taken from the solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCheck {
    /// KKT residuals of the reduced QP that was built.
    pub kkt: KktResiduals,
    /// `max |J_sole nu - v_sole_target|` over the soles (m/s, rad/s), where the target is
    /// the stance drift correction or the swing twist actually applied (scaled when the step was shrunk, 0 when
    /// feet were relaxed).
    pub feet_residual: f64,
    /// Largest violation of a joint velocity bound, rad/s (0 when all hold).
    pub bound_violation: f64,
    /// Largest |velocity| commanded to an excluded joint, rad/s.
    pub excluded_velocity: f64,
}

impl BalanceQp {
    /// Checks the last step (allocates; meant for tests and diagnostics).
    pub fn check_last_step(&self) -> StepCheck {
        let nf = BASE_DOF + self.model.dof_count();
        let mut j = DMatrix::zeros(6, nf);
        let v = &self.step.velocity;
        let mut feet_residual: f64 = 0.0;
        for (ci, &link) in self.layout.contact_links.iter().enumerate() {
            self.kin.frame_jacobian(&self.model, link, &mut j);
            let target = self.foot_velocity_target(ci) * self.feet_scale;
            let jv = &j * v;
            for r in 0..6 {
                feet_residual = feet_residual.max((jv[r] - target[r]).abs());
            }
        }
        let mut bound_violation: f64 = 0.0;
        for (k, &d) in self.layout.controlled.iter().enumerate() {
            let qd = v[BASE_DOF + d];
            bound_violation = bound_violation.max(qd - self.up[k]).max(self.lo[k] - qd);
        }
        let excluded_velocity = (0..self.model.dof_count())
            .filter(|d| !self.layout.controlled.contains(d))
            .map(|d| v[BASE_DOF + d].abs())
            .fold(0.0, f64::max);
        StepCheck {
            kkt: self.last_kkt(),
            feet_residual,
            bound_violation,
            excluded_velocity,
        }
    }
}
