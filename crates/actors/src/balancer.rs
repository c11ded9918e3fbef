//! `balance.qp`: binds [`Balancer`] to the bus. `BalanceTarget` (odom frame: torso, CoM,
//! feet with contact flags, each to reach by the end of this period) and `JointState` in,
//! `JointTargets` out, and each cycle's `BalanceTelemetry` (status, solve time, CoM margin,
//! tracking errors) on the `telemetry` port; the balancer's [`BalanceSummary`] in the run
//! report's `results.balance`.
//! In safe mode the balancer holds a double-support stance and ignores new targets.
//!
//! With `qp.closed_loop` (a physical body) it also subscribes `imu` (`ImuState`: the
//! base attitude), `feet` (`FootContacts`: each foot's CoP for the ZMP feedback) and
//! `truth` (`BodyTruth`: the simulator's torso pose, scored in
//! `results.balance.closed_loop`), each optional; without it these ports are not opened.
//!
//! An `episode` START (`TaskEpisode`, optional: wire it for a body that an episode start
//! puts back at its keyframe, `sim.mujoco`) restarts the balancer: that tick it commands
//! nothing (the body holds its keyframe), and the next measured posture starts a fresh
//! balancer as the first one did (contacts, world, servo set-points), so its world is
//! again the stance's frame, where `walk.lipm` with `restart_at_origin` stands. The
//! summary in `results.balance` is then the last episode's, with `episode_restarts`.
//!
//! [`BalanceSummary`]: ambit_balance::BalanceSummary

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{
    BalanceTarget as TargetMsg, BalanceTelemetry, BodyTruth, FootContacts, ImuState, JointState,
    JointTargets, NAO_JOINT_COUNT, TaskEpisode,
};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::Deserialize;

use crate::plan_target::from_wire;
use ambit_balance::joint_map::JointMap;
use ambit_balance::{
    BalanceCommand, BalanceConfig, BalanceError, Balancer, BodySensors, FootPressure, RobotModel,
};

/// Config of `balance.qp`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct BalanceActorConfig {
    /// QP weights, limits, contacts (`dt_s` is taken from the actor's period).
    pub qp: BalanceConfig,
    /// URDF file of the robot (relative to the manifest's directory); empty = the
    /// embedded NAO H25 V5.0.
    pub urdf: String,
    /// Motor stiffness written into `JointTargets` (0..1); 0 means 1.
    pub stiffness: f64,
    /// Ticks of torso path (reached vs asked for) to keep for the LfD metrics in
    /// `results.balance.lfd` (0: none; the hula-hoop manifest keeps its whole path).
    pub lfd_samples: usize,
}

/// The balancer actor. The balancer starts on the first `JointState` (that posture is
/// the posture reference and the soles' poses the fixed contacts).
pub struct BalanceActor {
    target_in: Sub<TargetMsg>,
    state_in: Sub<JointState>,
    joints_out: Pub<JointTargets>,
    telemetry_out: Pub<BalanceTelemetry>,
    balancer: Balancer,
    map: JointMap,
    stiffness: f64,
    /// Measured joint positions, one per model dof.
    q: Vec<f64>,
    /// The body's other sensors and truth (with `qp.closed_loop` only).
    sensed: Option<SensorPorts>,
    /// Episode starts (optional): each restarts the balancer.
    episode_in: Sub<TaskEpisode>,
    /// What a restart builds the balancer from: model, config, LfD samples.
    fresh: (RobotModel, BalanceConfig, usize),
    restarts: u64,
}

/// The closed loop's inputs.
struct SensorPorts {
    imu: Sub<ImuState>,
    feet: Sub<FootContacts>,
    truth: Sub<BodyTruth>,
}

impl SensorPorts {
    /// The latest IMU attitude and foot loads.
    fn read(&mut self) -> Result<BodySensors, ActorError> {
        let mut s = BodySensors::NONE;
        if let Some(m) = self.imu.latest()? {
            s.attitude = Some(m.angle);
        }
        if let Some(m) = self.feet.latest()? {
            for f in 0..2 {
                if m.loaded[f] != 0 {
                    s.feet[f] = Some(FootPressure {
                        cop: [m.cop[2 * f], m.cop[2 * f + 1]],
                        force_n: m.normal_force[f],
                    });
                }
            }
        }
        Ok(s)
    }

    /// The true torso pose, if the body publishes one.
    fn truth(&mut self) -> Result<Option<Isometry3<f64>>, ActorError> {
        Ok(self.truth.latest()?.map(|t| {
            let (p, o) = (t.base_position, t.base_orientation);
            Isometry3::from_parts(
                Translation3::new(p.x, p.y, p.z),
                UnitQuaternion::from_quaternion(Quaternion::new(o.w, o.x, o.y, o.z)),
            )
        }))
    }
}

/// A balancer error as the actor's: config errors as such, the rest as failures.
fn actor_error(e: BalanceError) -> ActorError {
    match e {
        BalanceError::Config(_) | BalanceError::Solver(_) => ActorError::Config(e.to_string()),
        e => ActorError::other(e.to_string()),
    }
}

impl Actor for BalanceActor {
    const KIND: &'static str = "balance.qp";
    type Config = BalanceActorConfig;

    fn new(c: BalanceActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let cfg = |e: BalanceError| ActorError::Config(e.to_string());
        let model = if c.urdf.is_empty() {
            RobotModel::nao_h25()
        } else {
            RobotModel::from_urdf_file(&ports.resolve(&c.urdf))
        }
        .map_err(cfg)?;
        if !(0.0..=1.0).contains(&c.stiffness) {
            return Err(ActorError::Config(format!(
                "stiffness = {} must be in [0, 1]",
                c.stiffness
            )));
        }
        let map = JointMap::new(&model).map_err(cfg)?;
        let q = vec![0.0; model.dof_count()];
        let sensed = match c.qp.closed_loop {
            Some(_) => Some(SensorPorts {
                imu: ports.subscribe("imu")?,
                feet: ports.subscribe("feet")?,
                truth: ports.subscribe("truth")?,
            }),
            None => None,
        };
        let fresh = (model.clone(), c.qp.clone(), c.lfd_samples);
        let balancer = Balancer::new(model, c.qp)
            .map_err(cfg)?
            .with_torso_paths(c.lfd_samples);
        Ok(Self {
            episode_in: ports.subscribe_if_wired("episode")?,
            fresh,
            restarts: 0,
            target_in: ports.subscribe("target")?,
            state_in: ports.subscribe("state")?,
            joints_out: ports.publish("joints")?,
            telemetry_out: ports.publish("telemetry")?,
            balancer,
            map,
            stiffness: if c.stiffness == 0.0 { 1.0 } else { c.stiffness },
            q,
            sensed,
        })
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let mut restart = false;
        self.episode_in.drain(|e| restart |= e.is_start())?;
        if restart {
            let (model, config, lfd) = self.fresh.clone();
            self.balancer = Balancer::new(model, config)
                .map_err(|e| ActorError::Config(e.to_string()))?
                .with_torso_paths(lfd);
            self.restarts += 1;
            // This tick's state is the body's before its reset: wait for the next.
            let _ = self.state_in.latest()?;
            let _ = self.target_in.latest()?;
            return Ok(());
        }
        let Some(state) = self.state_in.latest()? else {
            return Ok(()); // no robot yet
        };
        self.map.slots_to_dofs(&state.position, &mut self.q);
        // The target port is read only when the balancer will use what it reads: not in
        // safe mode, not on a posture it refuses (a new target then waits for the next tick).
        let reads = !ctx.safe_mode() && Balancer::accepts_posture(&self.q);
        let arrived = if reads {
            self.target_in.latest()?.map(from_wire)
        } else {
            None
        };
        let command = match &arrived {
            _ if ctx.safe_mode() => BalanceCommand::SafeStance,
            None => BalanceCommand::Follow(None),
            Some(Some(plan)) => BalanceCommand::Follow(Some(plan)),
            Some(None) => BalanceCommand::Unreadable,
        };
        let (sensors, truth) = match self.sensed.as_mut() {
            Some(p) => (p.read()?, p.truth()?),
            None => (BodySensors::NONE, None),
        };
        let Some(out) = self
            .balancer
            .step_sensed(&self.q, &sensors, command, ctx.period_s())
            .map_err(actor_error)?
        else {
            return Ok(()); // refused and counted; the previous command stands
        };
        let (map, stiffness) = (&self.map, self.stiffness);
        self.joints_out.publish_with(|m| {
            map.dofs_to_slots(out.positions, &mut m.position);
            map.dofs_to_slots(out.velocities, &mut m.velocity);
            m.stiffness = [stiffness; NAO_JOINT_COUNT];
        })?;
        let step = out.step;
        let stance = (out.stance.iter().enumerate())
            .fold(0u32, |bits, (i, &down)| bits | (u32::from(down) << i));
        self.telemetry_out.publish_with(|m| {
            m.solve_ns = out.solve_ns;
            m.com_margin_m = step.com_margin_m;
            m.com_margin_next_m = step.com_margin_next_m;
            m.torso_error_m = out.torso_error_m;
            m.torso_error_rad = out.torso_error_rad;
            m.com_error_m = step.com_error_m;
            m.swing_error_m = step.swing_error_m;
            m.max_joint_speed_ratio = out.max_joint_speed_ratio;
            m.status = step.status.code();
            m.iterations = step.iterations;
            m.solves = step.solves;
            m.stance = stance;
            m.limit_rows = step.limit_rows as u32;
            m.safe_mode = u32::from(out.safe_mode);
        })?;
        if let Some(t) = truth {
            self.balancer.score_truth(&t);
        }
        Ok(())
    }

    fn results(&self) -> Option<serde_json::Value> {
        let mut summary = serde_json::to_value(self.balancer.summary()).ok()?;
        if self.restarts > 0
            && let Some(m) = summary.as_object_mut()
        {
            m.insert("episode_restarts".into(), self.restarts.into());
        }
        Some(serde_json::json!({ "balance": summary }))
    }
}
