//! `IdealServoBody`: an ideal position-servo body, which integrates the commanded joint
//! velocities into joint positions within the model's limits (no dynamics, no lag).
//! [`RobotBody`] is the interface a real robot bridge implements too.

use super::error::BalanceError;
use super::model::RobotModel;

/// What a body reports after executing one command.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyStepReport {
    /// Joints whose commanded position left the limits (and were clamped).
    pub limit_violations: u32,
    /// Largest `|qdot| / velocity limit` over the joints.
    pub max_speed_ratio: f64,
}

/// A body that takes joint-velocity commands and reports joint positions.
pub trait RobotBody {
    /// Current joint positions, rad, one per model dof.
    fn joint_positions(&self) -> &[f64];
    /// Executes `qdot` (rad/s, one per dof) for `dt` s.
    fn command(&mut self, qdot: &[f64], dt: f64) -> Result<BodyStepReport, BalanceError>;
}

/// An ideal position-servo body: each joint follows the commanded velocity exactly
/// (clamped to its velocity limit) and stops at its position limits.
#[derive(Debug, Clone)]
pub struct IdealServoBody {
    q: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    vmax: Vec<f64>,
}

impl IdealServoBody {
    /// A body of `model` at positions `q0` (rad).
    pub fn new(model: &RobotModel, q0: &[f64]) -> Result<Self, BalanceError> {
        if q0.len() != model.dof_count() {
            return Err(BalanceError::Dimension {
                what: "initial joint positions",
                expected: model.dof_count(),
                got: q0.len(),
            });
        }
        Ok(Self {
            q: q0.to_vec(),
            lower: model.dofs().iter().map(|d| d.lower).collect(),
            upper: model.dofs().iter().map(|d| d.upper).collect(),
            vmax: model.dofs().iter().map(|d| d.velocity).collect(),
        })
    }
}

impl RobotBody for IdealServoBody {
    fn joint_positions(&self) -> &[f64] {
        &self.q
    }

    fn command(&mut self, qdot: &[f64], dt: f64) -> Result<BodyStepReport, BalanceError> {
        if qdot.len() != self.q.len() {
            return Err(BalanceError::Dimension {
                what: "joint velocity command",
                expected: self.q.len(),
                got: qdot.len(),
            });
        }
        if qdot.iter().any(|v| !v.is_finite()) || !dt.is_finite() || dt < 0.0 {
            return Err(BalanceError::NonFinite("joint velocity command"));
        }
        let mut report = BodyStepReport::default();
        for (i, &qd) in qdot.iter().enumerate() {
            report.max_speed_ratio = report.max_speed_ratio.max(qd.abs() / self.vmax[i]);
            let v = qd.clamp(-self.vmax[i], self.vmax[i]);
            let next = self.q[i] + v * dt;
            if next < self.lower[i] - 1e-9 || next > self.upper[i] + 1e-9 {
                report.limit_violations += 1;
            }
            self.q[i] = next.clamp(self.lower[i], self.upper[i]);
        }
        Ok(report)
    }
}
