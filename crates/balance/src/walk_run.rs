//! The walking closed loop without the bus ([`WalkEngine`] -> [`Balancer`] ->
//! [`IdealServoBody`]) as a [`BalanceRecording`] ([`BalanceRecording::walk`]), so `ambit-lab
//! bench qp` can replay a walk beside the hula-hoop and tests can count its allocations.
//!
//! The engine's state becomes a [`PlanTarget`] ([`walk_target`]) exactly as `walk.lipm`
//! publishes it (feet at their sole-box centres, odom frame), which the [`Balancer`]
//! reads as `balance.qp` hands it over.
//!
//! [`Balancer`]: super::balancer::Balancer
//! [`IdealServoBody`]: super::body::IdealServoBody

use nalgebra::{Quaternion, Vector3};

use super::config::BalanceConfig;
use super::error::BalanceError;
use super::plan_target::{PlanFoot, PlanTarget};
use super::recording::BalanceRecording;
use ambit_walk::{Foot, FootPose, VelocityCommand, WalkConfig, WalkEngine, WalkState};

/// What to walk.
#[derive(Debug, Clone)]
pub struct WalkRunConfig {
    /// The walk command (m/s, rad/s; frequency 0..1).
    pub command: VelocityCommand,
    /// Walking time, s (at the walk's 20 ms period).
    pub seconds: f64,
    /// Balancer settings (`dt_s` is the walk's period).
    pub balance: BalanceConfig,
}

impl Default for WalkRunConfig {
    /// 4 s of forward walking at 0.08 m/s with [`BalanceConfig::walking`].
    fn default() -> Self {
        Self {
            command: VelocityCommand {
                vx: 0.08,
                vy: 0.0,
                vtheta: 0.0,
                frequency: 1.0,
            },
            seconds: 4.0,
            balance: BalanceConfig::walking(),
        }
    }
}

/// A walk quaternion `[x, y, z, w]`.
fn quaternion(q: [f64; 4]) -> Quaternion<f64> {
    Quaternion::new(q[3], q[0], q[1], q[2])
}

fn plan_foot(f: &FootPose, which: Foot, contact: bool) -> PlanFoot {
    PlanFoot {
        position: Vector3::from(f.sole_centre_position(which)),
        orientation: quaternion(f.orientation_quat()),
        contact,
    }
}

/// The target `walk.lipm` publishes for engine state `s`: torso, CoM, both feet at their
/// sole-box centres, the feet of the support phase in contact.
pub fn walk_target(s: &WalkState) -> PlanTarget {
    PlanTarget {
        torso_position: Vector3::from(s.torso.position),
        torso_orientation: quaternion(s.torso.orientation_quat()),
        com: Vector3::from(s.com),
        left_foot: plan_foot(&s.left, Foot::Left, s.in_contact(Foot::Left)),
        right_foot: plan_foot(&s.right, Foot::Right, s.in_contact(Foot::Right)),
    }
}

impl BalanceRecording {
    /// Walks the closed loop once (at the walk's 20 ms period) and records every input.
    pub fn walk(cfg: &WalkRunConfig) -> Result<Self, BalanceError> {
        let walk_err = |e: ambit_walk::WalkError| BalanceError::Config(e.to_string());
        let mut engine = WalkEngine::new(&WalkConfig::default()).map_err(walk_err)?;
        let dt = engine.dt();
        let mut config = cfg.balance.clone();
        config.dt_s = dt;
        let n = (cfg.seconds / dt).round() as usize;
        BalanceRecording::closed_loop(config, n, |_| {
            Ok(walk_target(engine.tick(&cfg.command).map_err(walk_err)?))
        })
    }
}
