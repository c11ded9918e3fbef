//! `balance.hula_hoop`: the hula-hoop torso path as a `BalanceTarget` stream. On the
//! first `JointState` it takes the torso's pose in the robot frame as the start, builds
//! the SE(3) spline through NAO's checkpoints, then publishes every tick the torso pose
//! to reach by the end of that tick; it asks the run to stop when the path is done.

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{BalanceTarget as TargetMsg, FootState, Frame, JointState, Quat, Vec3};
use nalgebra::Isometry3;
use serde::Deserialize;

use ambit_balance::joint_map::JointMap;
use ambit_balance::kinematics::Kinematics;
use ambit_balance::se3::Se3Spline;
use ambit_balance::stance::{base_from_sole, sole_in_robot_frame};
use ambit_balance::{HulaHoop, RobotModel};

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
    lsole: usize,
    rsole: usize,
    feet: [Isometry3<f64>; 2],
    spline: Option<Se3Spline>,
    t0_ns: u64,
}

/// The schema's foot: the sole-box centre of `rect` at sole pose `p`, in contact.
fn foot(p: &Isometry3<f64>, rect: &ambit_balance::SoleRect) -> FootState {
    let centre = nalgebra::Translation3::new(
        0.5 * (rect.x_min + rect.x_max),
        0.5 * (rect.y_min + rect.y_max),
        0.0,
    );
    let c = p * centre;
    let (t, r) = (c.translation.vector, c.rotation);
    FootState {
        position: Vec3 {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        orientation: Quat {
            x: r.i,
            y: r.j,
            z: r.k,
            w: r.w,
        },
        contact: 1,
        reserved: 0,
    }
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
            lsole: model.link_index("l_sole").map_err(cfg)?,
            rsole: model.link_index("r_sole").map_err(cfg)?,
            feet: [Isometry3::identity(); 2],
            model,
            spline: None,
            t0_ns: 0,
        })
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let state = self.state_in.latest()?.copied();
        if self.spline.is_none() {
            let Some(state) = state else {
                return Ok(()); // waiting for the robot
            };
            self.map.slots_to_dofs(&state.position, &mut self.q);
            let err = |e: ambit_balance::BalanceError| ActorError::Input(e.to_string());
            let sole =
                sole_in_robot_frame(&self.model, &mut self.kin, &self.q, self.lsole, self.rsole)
                    .map_err(err)?;
            let base = base_from_sole(&self.model, &mut self.kin, &self.q, self.lsole, &sole)
                .map_err(err)?;
            self.feet = [*self.kin.pose(self.lsole), *self.kin.pose(self.rsole)];
            self.spline = Some(self.config.hula.spline(&base).map_err(err)?);
            self.t0_ns = ctx.now_ns();
        }
        let spline = self.spline.as_ref().expect("built above");
        let t = ctx.now_ns().saturating_sub(self.t0_ns) as f64 * 1e-9;
        let (pose, _) = spline.sample(t + ctx.period_s());
        let (p, r) = (pose.translation.vector, pose.rotation);
        let feet = self.feet;
        self.target_out.publish_with(|m| {
            m.torso_position = Vec3 {
                x: p.x,
                y: p.y,
                z: p.z,
            };
            m.torso_orientation = Quat {
                x: r.i,
                y: r.j,
                z: r.k,
                w: r.w,
            };
            m.left_foot = foot(&feet[0], &ambit_balance::SoleRect::NAO_LEFT);
            m.right_foot = foot(&feet[1], &ambit_balance::SoleRect::NAO_RIGHT);
        })?;
        if self.config.stop_when_done
            && t + ctx.period_s() >= spline.duration() + self.config.settle_s
        {
            ctx.request_stop();
        }
        Ok(())
    }
}
