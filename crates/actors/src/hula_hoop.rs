//! `balance.hula_hoop`: binds [`HulaTargets`] (the hula-hoop torso path as a
//! `BalanceTarget` stream) to the bus. On the first `JointState` it starts the motion
//! from the torso's pose in the robot frame, then publishes every tick the target to
//! reach by the end of that tick; it asks the run to stop when the path is done.

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{BalanceTarget as TargetMsg, Frame, JointState};
use nalgebra::Isometry3;
use serde::Deserialize;

use crate::plan_target::to_wire;
use ambit_balance::joint_map::JointMap;
use ambit_balance::kinematics::Kinematics;
use ambit_balance::{HulaHoop, HulaTargets, RobotModel};

/// Config of `balance.hula_hoop`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HulaActorConfig {
    /// Offsets, move time and speed limits of the motion.
    pub hula: HulaHoop,
    /// Request the end of the run once the path is done (plus `settle_s`).
    pub stop_when_done: bool,
    /// Time held at the start pose after the path, s.
    pub settle_s: f64,
}

impl Default for HulaActorConfig {
    fn default() -> Self {
        Self {
            hula: HulaHoop::default(),
            stop_when_done: true,
            settle_s: 0.0,
        }
    }
}

/// The hula-hoop target source.
pub struct HulaHoopActor {
    state_in: Sub<JointState>,
    target_out: Pub<TargetMsg>,
    config: HulaActorConfig,
    model: RobotModel,
    map: JointMap,
    kin: Kinematics,
    q: Vec<f64>,
    targets: Option<HulaTargets>,
    t0_ns: u64,
}

impl Actor for HulaHoopActor {
    const KIND: &'static str = "balance.hula_hoop";
    type Config = HulaActorConfig;

    fn new(c: HulaActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let cfg = |e: ambit_balance::BalanceError| ActorError::Config(e.to_string());
        if !(c.settle_s >= 0.0 && c.settle_s.is_finite()) {
            return Err(ActorError::Config(format!(
                "settle_s = {} must be >= 0 s",
                c.settle_s
            )));
        }
        // Validate the motion now (a start pose does not change feasibility).
        c.hula.spline(&Isometry3::identity()).map_err(cfg)?;
        let model = RobotModel::nao_h25().map_err(cfg)?;
        let map = JointMap::new(&model).map_err(cfg)?;
        let mut target_out = ports.publish("target")?;
        target_out.set_frame(Frame::Odom);
        Ok(Self {
            state_in: ports.subscribe("state")?,
            target_out,
            config: c,
            kin: Kinematics::new(&model),
            map,
            q: vec![0.0; model.dof_count()],
            model,
            targets: None,
            t0_ns: 0,
        })
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let state = self.state_in.latest()?.copied();
        if self.targets.is_none() {
            let Some(state) = state else {
                return Ok(()); // waiting for the robot
            };
            self.map.slots_to_dofs(&state.position, &mut self.q);
            let start = HulaTargets::start(&self.config.hula, &self.model, &mut self.kin, &self.q)
                .map_err(|e| ActorError::Input(e.to_string()))?;
            self.targets = Some(start);
            self.t0_ns = ctx.now_ns();
        }
        let targets = self.targets.as_ref().expect("started above");
        let t = ctx.now_ns().saturating_sub(self.t0_ns) as f64 * 1e-9;
        self.target_out
            .publish(&to_wire(&targets.target_at(t + ctx.period_s())))?;
        if self.config.stop_when_done
            && t + ctx.period_s() >= targets.duration() + self.config.settle_s
        {
            ctx.request_stop();
        }
        Ok(())
    }
}
