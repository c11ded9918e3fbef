//! The walking closed loop without the bus ([`WalkEngine`] -> [`Balancer`] ->
//! [`IdealServoBody`]) as a [`BalanceRecording`] ([`BalanceRecording::walk`]), so `ambit-lab
//! bench qp` can replay a walk beside the hula-hoop and tests can count its allocations.
//!
//! The engine's state becomes a schema `BalanceTarget` exactly as `walk.lipm` publishes it
//! (feet at their sole-box centres, odom frame), which the [`Balancer`] reads as
//! `balance.qp` hands it over.
//!
//! [`Balancer`]: super::balancer::Balancer
//! [`IdealServoBody`]: super::body::IdealServoBody

use ambit_schemas::{BalanceTarget as TargetMsg, FootState, Quat, Vec3};

use super::config::BalanceConfig;
use super::error::BalanceError;
use super::recording::BalanceRecording;
use ambit_walk::{
    Foot, FootPose, SupportPhase, VelocityCommand, WalkConfig, WalkEngine, WalkState,
};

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

fn foot_msg(f: &FootPose, which: Foot, contact: bool) -> FootState {
    let p = f.sole_centre_position(which);
    let q = f.orientation_quat();
    FootState {
        position: Vec3 {
            x: p[0],
            y: p[1],
            z: p[2],
        },
        orientation: Quat {
            x: q[0],
            y: q[1],
            z: q[2],
            w: q[3],
        },
        contact: u32::from(contact),
        reserved: 0,
    }
}

/// The message `walk.lipm` publishes for engine state `s`.
pub fn walk_state_msg(s: &WalkState) -> TargetMsg {
    let (left_down, right_down) = match s.phase {
        SupportPhase::Double => (true, true),
        SupportPhase::Left => (true, false),
        SupportPhase::Right => (false, true),
    };
    let q = s.torso.orientation_quat();
    TargetMsg {
        torso_position: Vec3 {
            x: s.torso.position[0],
            y: s.torso.position[1],
            z: s.torso.position[2],
        },
        torso_orientation: Quat {
            x: q[0],
            y: q[1],
            z: q[2],
            w: q[3],
        },
        com: Vec3 {
            x: s.com[0],
            y: s.com[1],
            z: s.com[2],
        },
        left_foot: foot_msg(&s.left, Foot::Left, left_down),
        right_foot: foot_msg(&s.right, Foot::Right, right_down),
        ..Default::default()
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
            Ok(walk_state_msg(engine.tick(&cfg.command).map_err(walk_err)?))
        })
    }
}
