//! `WalkRecording`: the walking closed loop without the bus ([`WalkEngine`] ->
//! [`BalanceQp`] -> [`SimulatedBody`]), recording every balancer input, so `ambit bench
//! qp` can replay a walk beside the hula-hoop and tests can count its allocations.
//!
//! The engine's state becomes a schema `BalanceTarget` exactly as `walk.lipm` publishes it
//! (feet at their sole-box centres, odom frame), then the same [`Goal`] path as
//! `balance.qp` reads it.

use ambit_schemas::{BalanceTarget as TargetMsg, FootState, Quat, Vec3};
use nalgebra::Isometry3;

use super::body::{RobotBody, SimulatedBody};
use super::config::BalanceConfig;
use super::error::BalanceError;
use super::goal::{Goal, MsgFoot};
use super::hula_run::RecordedStep;
use super::kinematics::{BASE_DOF, Kinematics};
use super::model::RobotModel;
use super::qp::BalanceQp;
use super::stance::{base_from_sole, nao_stand, sole_in_robot_frame};
use super::target::{BalanceTarget, FootTarget, FrameTarget};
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

/// A recorded walk: what is needed to rebuild the balancer and replay its inputs.
#[derive(Debug, Clone)]
pub struct WalkRecording {
    /// The robot.
    pub model: RobotModel,
    /// Balancer configuration used.
    pub config: BalanceConfig,
    /// Initial base pose (robot frame of the initial stance).
    pub base0: Isometry3<f64>,
    /// Initial joint positions (NAO's stand), rad.
    pub q0: Vec<f64>,
    /// Balancer inputs, one per control step.
    pub steps: Vec<RecordedStep>,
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

impl WalkRecording {
    /// Walks the closed loop once and records every balancer input.
    pub fn record(cfg: &WalkRunConfig) -> Result<Self, BalanceError> {
        let walk_err = |e: ambit_walk::WalkError| BalanceError::Config(e.to_string());
        let mut engine = WalkEngine::new(&WalkConfig::default()).map_err(walk_err)?;
        let dt = engine.dt();
        let model = RobotModel::nao_h25()?;
        let q0 = nao_stand(&model)?;
        let mut kin = Kinematics::new(&model);
        let lsole = model.link_index("l_sole")?;
        let rsole = model.link_index("r_sole")?;
        let sole = sole_in_robot_frame(&model, &mut kin, &q0, lsole, rsole)?;
        let base0 = base_from_sole(&model, &mut kin, &q0, lsole, &sole)?;
        let mut config = cfg.balance.clone();
        config.dt_s = dt;
        let feet = config
            .contacts
            .iter()
            .map(|c| {
                MsgFoot::for_frame(&c.frame).ok_or_else(|| {
                    BalanceError::Config(format!("contact `{}` is not l_sole/r_sole", c.frame))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut qp = BalanceQp::new(model.clone(), config.clone(), &base0, &q0)?;
        let mut body = SimulatedBody::new(&model, &q0)?;
        let mut target = BalanceTarget::torso_only(FrameTarget::hold(base0));
        target.feet = vec![
            FootTarget {
                contact: true,
                sole: FrameTarget::hold(base0),
            };
            feet.len()
        ];
        let mut due: Option<Goal> = None;
        let n = (cfg.seconds / dt).round() as usize;
        let mut steps = Vec::with_capacity(n);
        let mut qdot = vec![0.0; model.dof_count()];
        for _ in 0..n {
            let s = engine.tick(&cfg.command).map_err(walk_err)?;
            let goal = Goal::from_msg(&walk_state_msg(s), &config.contacts, &feet)
                .ok_or(BalanceError::NonFinite("walk target"))?;
            let from = due.unwrap_or(goal);
            Goal::secant(&from, &goal, dt, config.com_weight > 0.0, &mut target);
            due = Some(goal);
            let q = body.joint_positions().to_vec();
            let base = qp.base_from_stance(&mut kin, &q)?;
            let step = qp.solve(&base, &q, &target)?;
            qdot.copy_from_slice(&step.velocity.as_slice()[BASE_DOF..]);
            steps.push(RecordedStep {
                base,
                q,
                target: target.clone(),
            });
            body.command(&qdot, dt)?;
        }
        Ok(Self {
            model,
            config,
            base0,
            q0,
            steps,
        })
    }

    /// A fresh balancer in the recording's initial state.
    pub fn new_balancer(&self) -> Result<BalanceQp, BalanceError> {
        BalanceQp::new(
            self.model.clone(),
            self.config.clone(),
            &self.base0,
            &self.q0,
        )
    }
}
