//! `MujocoBody`: the NAO MJCF stepped by MuJoCo 3.17.0.
//!
//! Joint targets in (NAO's 26 slots: position rad, stiffness 0..1) and an optional push
//! at the torso; one call of [`MujocoBody::step`] runs the batch of physics steps of one
//! control period. Each physics step sets every position servo's set-point to
//! `q + stiffness * (target - q)`, which scales the servo's gain by the stiffness (0 is
//! limp) and keeps the URDF torque limit; RHipYawPitch's slot is ignored, its joint
//! follows LHipYawPitch through the model's equality constraint (one motor on NAO).
//! A fall is judged by physics ([`FallConfig`]). MuJoCo runs single-threaded here, so
//! the same inputs give bit-identical states.
//!
//! [`MujocoBody`] is also an [`ambit_balance::RobotBody`]: the balancer's joint
//! velocities are integrated into position targets within the limits.

use ambit_balance::body::{BodyStepReport, RobotBody};
use ambit_balance::nao_joints::{NAO_JOINT_COUNT, NAO_JOINTS, nao_joint_index};
use ambit_balance::{BalanceError, RobotModel};
use mujoco_rs::prelude::*;

use crate::error::MujocoError;
use crate::mjcf::{FLOOR_GEOM, NAO_H25_V50_MJCF, NAO_MJCF_PATH, NaoMjcf, STAND_KEY};
use crate::observe::{BodyObservation, Sensors};

/// The MuJoCo version the bindings (mujoco-rs =7.0.0) were generated for.
pub const MUJOCO_VERSION: &str = "3.17.0";

/// When the body has fallen, judged on the physics state at the end of each control
/// period (a fall's conditions outlast a period).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallConfig {
    /// Torso origin below this height above the floor, m (NAO stands at about 0.32).
    pub min_torso_height_m: f64,
    /// Torso z axis tilted from the vertical past this angle, rad.
    pub max_tilt_rad: f64,
}

impl Default for FallConfig {
    fn default() -> Self {
        Self {
            min_torso_height_m: 0.2,
            max_tilt_rad: 0.7,
        }
    }
}

/// Why the body fell.
#[derive(Debug, Clone, PartialEq)]
pub enum FallCause {
    /// The torso went below [`FallConfig::min_torso_height_m`] (its height, m).
    TorsoLow(f64),
    /// The torso tilted past [`FallConfig::max_tilt_rad`] (its tilt, rad).
    Tilted(f64),
    /// A body other than a foot touched the floor (its name).
    Touched(String),
}

/// A force on the torso's CoM for a while, on the body's own clock (a test's push).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Push {
    /// Start, s after the last reset.
    pub start_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Force in the world frame, N.
    pub force_n: [f64; 3],
}

impl Push {
    /// Its impulse, N s.
    pub fn impulse_n_s(&self) -> f64 {
        let [x, y, z] = self.force_n;
        self.duration_s * (x * x + y * y + z * z).sqrt()
    }

    fn check(&self) -> Result<(), MujocoError> {
        if self.start_s >= 0.0
            && self.duration_s > 0.0
            && self.force_n.iter().all(|f| f.is_finite())
        {
            Ok(())
        } else {
            Err(MujocoError::Config(format!(
                "push {self:?}: start_s >= 0, duration_s > 0 and a finite force_n (N) are needed"
            )))
        }
    }
}

/// Counts of refused and clamped inputs since the body was made.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct InputCounts {
    /// Joint-target commands refused whole (a non-finite position or stiffness).
    pub refused_commands: u64,
    /// Target positions outside the joint limits, clamped to them.
    pub clamped_positions: u64,
    /// Stiffness values outside [0, 1], clamped.
    pub clamped_stiffness: u64,
}

/// The MuJoCo NAO.
pub struct MujocoBody {
    pub(crate) data: MjData<Box<MjModel>>,
    pub(crate) mjcf: NaoMjcf,
    /// qpos / qvel address of each MJCF joint.
    pub(crate) joint_qpos: Vec<usize>,
    pub(crate) joint_dof: Vec<usize>,
    /// MJCF joint of each actuator, and the actuator of each MJCF joint (`None`: mimic).
    act_joint: Vec<usize>,
    joint_act: Vec<Option<usize>>,
    /// MJCF joint of each NAO slot (`None` for the mimic slot).
    slot_joint: [Option<usize>; NAO_JOINT_COUNT],
    target: Vec<f64>,
    stiffness: Vec<f64>,
    pub(crate) sensors: Sensors,
    pub(crate) torso: usize,
    foot_bodies: [usize; 2],
    floor: usize,
    stand_key: usize,
    fall: FallConfig,
    fallen: Option<FallCause>,
    counts: InputCounts,
    push: Option<Push>,
    pushing: bool,
    start_com: [f64; 3],
    max_drift_m: f64,
    // RobotBody view: one value per RobotModel dof.
    dof_joint: Vec<usize>,
    dof_q: Vec<f64>,
    dof_target: Vec<f64>,
}

impl MujocoBody {
    /// The project's NAO ([`NAO_H25_V50_MJCF`]), standing in its `stand` keyframe.
    pub fn nao(fall: FallConfig) -> Result<Self, MujocoError> {
        Self::from_xml(NAO_H25_V50_MJCF, NAO_MJCF_PATH, NaoMjcf::nao_h25()?, fall)
    }

    /// A NAO MJCF (`path` names it in errors) whose layout `mjcf` describes.
    pub fn from_xml(
        xml: &str,
        path: &str,
        mjcf: NaoMjcf,
        fall: FallConfig,
    ) -> Result<Self, MujocoError> {
        check_version()?;
        let model = MjModel::from_xml_string(xml).map_err(|e| MujocoError::Compile {
            path: path.to_string(),
            message: match e {
                mujoco_rs::error::MjModelError::LoadFailed(m) => m,
                other => other.to_string(),
            },
        })?;
        let id = |kind: MjtObjBase, name: &str, what: &'static str| {
            model
                .name_to_id(kind, name)
                .ok_or_else(|| MujocoError::Missing {
                    kind: what,
                    name: name.to_string(),
                })
        };
        let mut joint_qpos = Vec::with_capacity(mjcf.joints.len());
        let mut joint_dof = Vec::with_capacity(mjcf.joints.len());
        for j in &mjcf.joints {
            let jid = id(MjtObjBase::mjOBJ_JOINT, &j.name, "joint")?;
            joint_qpos.push(model.jnt_qposadr()[jid] as usize);
            joint_dof.push(model.jnt_dofadr()[jid] as usize);
        }
        let mut act_joint = Vec::new();
        for (k, j) in mjcf
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.mimic.is_none())
        {
            let a = id(MjtObjBase::mjOBJ_ACTUATOR, &j.name, "actuator")?;
            if a != act_joint.len() {
                return Err(MujocoError::Config(format!(
                    "{path}: actuator `{}` is number {a}, expected {} (actuators in joint order)",
                    j.name,
                    act_joint.len()
                )));
            }
            act_joint.push(k);
        }
        let mut slot_joint = [None; NAO_JOINT_COUNT];
        for (s, slot) in NAO_JOINTS.iter().enumerate() {
            if slot.mimic.is_none() {
                let k = mjcf
                    .joint_index(slot.name)
                    .ok_or_else(|| MujocoError::Missing {
                        kind: "joint",
                        name: slot.name.to_string(),
                    })?;
                slot_joint[s] = Some(k);
            }
        }
        let sensors = Sensors::locate(&model)?;
        let torso = id(MjtObjBase::mjOBJ_BODY, "torso", "body")?;
        let foot_bodies = [
            id(MjtObjBase::mjOBJ_BODY, "l_ankle", "body")?,
            id(MjtObjBase::mjOBJ_BODY, "r_ankle", "body")?,
        ];
        let floor = id(MjtObjBase::mjOBJ_GEOM, FLOOR_GEOM, "geom")?;
        let stand_key = id(MjtObjBase::mjOBJ_KEY, STAND_KEY, "key")?;
        let kin = RobotModel::nao_h25()?;
        let dof_joint = kin
            .dofs()
            .iter()
            .map(|d| {
                mjcf.joint_index(&d.name)
                    .ok_or_else(|| MujocoError::Missing {
                        kind: "joint",
                        name: d.name.clone(),
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut joint_act = vec![None; mjcf.joints.len()];
        for (a, &k) in act_joint.iter().enumerate() {
            joint_act[k] = Some(a);
        }
        let nact = act_joint.len();
        let ndof = dof_joint.len();
        let data = MjData::new(Box::new(model));
        let mut body = Self {
            data,
            mjcf,
            joint_qpos,
            joint_dof,
            act_joint,
            joint_act,
            slot_joint,
            target: vec![0.0; nact],
            stiffness: vec![1.0; nact],
            sensors,
            torso,
            foot_bodies,
            floor,
            stand_key,
            fall,
            fallen: None,
            counts: InputCounts::default(),
            push: None,
            pushing: false,
            start_com: [0.0; 3],
            max_drift_m: 0.0,
            dof_joint,
            dof_q: vec![0.0; ndof],
            dof_target: vec![0.0; ndof],
        };
        body.reset()?;
        Ok(body)
    }

    /// Back to the `stand` keyframe: standing still, targets at the stand posture,
    /// stiffness 1, no push, not fallen. Input counts are kept.
    pub fn reset(&mut self) -> Result<(), MujocoError> {
        self.data
            .reset_keyframe(self.stand_key)
            .map_err(|e| MujocoError::Config(format!("keyframe `{STAND_KEY}`: {e}")))?;
        self.data.forward();
        for (a, &k) in self.act_joint.iter().enumerate() {
            self.target[a] = self.data.qpos()[self.joint_qpos[k]];
            self.stiffness[a] = 1.0;
        }
        self.clear_push();
        self.pushing = false;
        self.fallen = None;
        self.start_com = self.data.subtree_com()[self.torso];
        self.max_drift_m = 0.0;
        self.sync_dofs();
        self.dof_target.copy_from_slice(&self.dof_q);
        Ok(())
    }

    /// Sets the joint targets: positions (rad, NAO's slots) and stiffness (0..1).
    /// A non-finite value refuses the whole command (the previous targets stay);
    /// positions outside the limits and stiffness outside [0, 1] are clamped; all counted.
    /// Returns whether the command was taken.
    pub fn set_targets(
        &mut self,
        position: &[f64; NAO_JOINT_COUNT],
        stiffness: &[f64; NAO_JOINT_COUNT],
    ) -> bool {
        if position.iter().chain(stiffness).any(|v| !v.is_finite()) {
            self.counts.refused_commands += 1;
            return false;
        }
        for (s, joint) in self.slot_joint.iter().enumerate() {
            let Some(k) = *joint else { continue };
            let a = self.actuator_of(k);
            let j = &self.mjcf.joints[k];
            let p = position[s];
            if p < j.lower || p > j.upper {
                self.counts.clamped_positions += 1;
            }
            self.target[a] = p.clamp(j.lower, j.upper);
            let st = stiffness[s];
            if !(0.0..=1.0).contains(&st) {
                self.counts.clamped_stiffness += 1;
            }
            self.stiffness[a] = st.clamp(0.0, 1.0);
        }
        for (d, &k) in self.dof_joint.iter().enumerate() {
            self.dof_target[d] = self.target[self.actuator_of(k)];
        }
        true
    }

    fn actuator_of(&self, joint: usize) -> usize {
        self.joint_act[joint].expect("slots and dofs name non-mimic joints, which have actuators")
    }

    /// A force (N, world frame) applied at the torso's CoM until [`Self::clear_push`].
    pub fn set_push(&mut self, force: [f64; 3]) -> Result<(), MujocoError> {
        if force.iter().any(|v| !v.is_finite()) {
            return Err(MujocoError::Config(format!(
                "push force {force:?} N is not finite"
            )));
        }
        self.data.xfrc_applied_mut()[self.torso] = [force[0], force[1], force[2], 0.0, 0.0, 0.0];
        Ok(())
    }

    /// Removes the push.
    pub fn clear_push(&mut self) {
        self.data.xfrc_applied_mut()[self.torso] = [0.0; 6];
    }

    /// Schedules a push on the body's clock (applied and removed by [`Self::step`]'s
    /// physics steps); it repeats after every reset. `None` removes it.
    pub fn schedule_push(&mut self, push: Option<Push>) -> Result<(), MujocoError> {
        if let Some(p) = &push {
            p.check()?;
        }
        self.push = push;
        Ok(())
    }

    /// The scheduled push.
    pub fn scheduled_push(&self) -> Option<Push> {
        self.push
    }

    /// Horizontal distance of the CoM from where it was at the last reset: now and the
    /// largest since, m.
    pub fn com_drift_m(&self) -> (f64, f64) {
        (self.horizontal_drift(), self.max_drift_m)
    }

    fn horizontal_drift(&self) -> f64 {
        let c = self.data.subtree_com()[self.torso];
        ((c[0] - self.start_com[0]).powi(2) + (c[1] - self.start_com[1]).powi(2)).sqrt()
    }

    /// Physics time step, s.
    pub fn timestep(&self) -> f64 {
        self.data.model().opt().timestep
    }

    /// Simulated time since the last reset, s.
    pub fn time(&self) -> f64 {
        self.data.time()
    }

    /// Runs the physics steps of `dt_s` seconds (a whole number of time steps).
    /// Returns the fall cause if the body has fallen by their end (it stays fallen, and keeps
    /// being simulated, until [`Self::reset`]).
    pub fn step(&mut self, dt_s: f64) -> Result<Option<FallCause>, MujocoError> {
        let n = self.steps_for(dt_s)?;
        // At stiffness 1 the set-points are the targets for the whole period: set once.
        let stiff = self.stiffness.iter().all(|&s| s == 1.0);
        if stiff {
            for (a, &t) in self.target.iter().enumerate() {
                self.data.ctrl_mut()[a] = t;
            }
        }
        {
            // MuJoCo's stepping alone, for a bench that times it apart from the rest of
            // the tick (free when no subscriber takes trace spans).
            let _physics = tracing::trace_span!("physics").entered();
            for _ in 0..n {
                self.physics_step(!stiff)?;
            }
        }
        if self.fallen.is_none() {
            self.fallen = self.judge_fall();
        }
        self.sync_dofs();
        self.max_drift_m = self.max_drift_m.max(self.horizontal_drift());
        Ok(self.fallen.clone())
    }

    /// Number of physics steps in `dt_s`.
    pub fn steps_for(&self, dt_s: f64) -> Result<usize, MujocoError> {
        let h = self.timestep();
        let n = (dt_s / h).round();
        if !dt_s.is_finite() || n < 1.0 || (n * h - dt_s).abs() > 1e-9 {
            return Err(MujocoError::Config(format!(
                "a control period of {dt_s} s is not a whole number of MuJoCo time steps ({h} s)"
            )));
        }
        Ok(n as usize)
    }

    fn physics_step(&mut self, scale_gains: bool) -> Result<(), MujocoError> {
        if let Some(p) = self.push {
            let t = self.data.time();
            let on = t >= p.start_s - 1e-9 && t < p.start_s + p.duration_s - 1e-9;
            if on && !self.pushing {
                self.data.xfrc_applied_mut()[self.torso] =
                    [p.force_n[0], p.force_n[1], p.force_n[2], 0.0, 0.0, 0.0];
            } else if !on && self.pushing {
                self.clear_push();
            }
            self.pushing = on;
        }
        if scale_gains {
            for (a, &k) in self.act_joint.iter().enumerate() {
                let q = self.data.qpos()[self.joint_qpos[k]];
                let s = self.stiffness[a];
                // Stiffness 1 is the servo as modelled: its set-point is the target itself.
                self.data.ctrl_mut()[a] = if s == 1.0 {
                    self.target[a]
                } else {
                    q + s * (self.target[a] - q)
                };
            }
        }
        self.data.step();
        if self
            .data
            .qpos()
            .iter()
            .chain(self.data.qvel())
            .any(|v| !v.is_finite())
        {
            return Err(MujocoError::Diverged {
                time_s: self.data.time(),
            });
        }
        Ok(())
    }

    fn judge_fall(&self) -> Option<FallCause> {
        let z = self.data.xpos()[self.torso][2];
        if z < self.fall.min_torso_height_m {
            return Some(FallCause::TorsoLow(z));
        }
        // Torso z axis' world z component: xmat row-major, element (2, 2).
        let tilt = self.data.xmat()[self.torso][8].clamp(-1.0, 1.0).acos();
        if tilt > self.fall.max_tilt_rad {
            return Some(FallCause::Tilted(tilt));
        }
        let model = self.data.model();
        for c in self.data.contact() {
            let (g1, g2) = (c.geom[0] as usize, c.geom[1] as usize);
            let other = if g1 == self.floor {
                g2
            } else if g2 == self.floor {
                g1
            } else {
                continue;
            };
            let b = model.geom_bodyid()[other] as usize;
            if !self.foot_bodies.contains(&b) {
                let name = model
                    .id_to_name(MjtObjBase::mjOBJ_BODY, b)
                    .unwrap_or("?")
                    .to_string();
                return Some(FallCause::Touched(name));
            }
        }
        None
    }

    fn sync_dofs(&mut self) {
        for (d, &k) in self.dof_joint.iter().enumerate() {
            self.dof_q[d] = self.data.qpos()[self.joint_qpos[k]];
        }
    }

    /// World positions of the left and right foot bodies' origins (the ankle frames), m
    /// (simulator truth).
    pub fn foot_positions(&self) -> [[f64; 3]; 2] {
        self.foot_bodies.map(|b| self.data.xpos()[b])
    }

    /// Whether the body has fallen since the last reset, and why.
    pub fn fallen(&self) -> Option<&FallCause> {
        self.fallen.as_ref()
    }

    /// Refused and clamped inputs so far.
    pub fn input_counts(&self) -> InputCounts {
        self.counts
    }

    /// The full generalised position (7 free-joint coordinates, then the joints), for
    /// determinism checks.
    pub fn qpos(&self) -> &[f64] {
        self.data.qpos()
    }

    /// What the sensors and the ground truth say now.
    pub fn observe(&self) -> BodyObservation {
        crate::observe::observe(self)
    }

    /// The MJCF layout this body runs.
    pub fn mjcf(&self) -> &NaoMjcf {
        &self.mjcf
    }

    /// The MuJoCo model (read-only).
    pub fn model(&self) -> &MjModel {
        self.data.model()
    }

    pub(crate) fn floor_geom(&self) -> usize {
        self.floor
    }

    pub(crate) fn slot_joint(&self, slot: usize) -> usize {
        match self.slot_joint[slot] {
            Some(k) => k,
            None => {
                let master = NAO_JOINTS[slot]
                    .mimic
                    .expect("a slot without joint is a mimic slot");
                self.slot_joint[master].expect("mimic masters have joints")
            }
        }
    }
}

/// Errors unless the linked MuJoCo is [`MUJOCO_VERSION`].
pub fn check_version() -> Result<(), MujocoError> {
    let found = mujoco_rs::mujoco_version();
    if found != MUJOCO_VERSION {
        return Err(MujocoError::Version {
            found: found.to_string(),
            expected: MUJOCO_VERSION,
        });
    }
    Ok(())
}

impl RobotBody for MujocoBody {
    fn joint_positions(&self) -> &[f64] {
        &self.dof_q
    }

    fn command(&mut self, qdot: &[f64], dt: f64) -> Result<BodyStepReport, BalanceError> {
        if qdot.len() != self.dof_q.len() {
            return Err(BalanceError::Dimension {
                what: "joint velocity command",
                expected: self.dof_q.len(),
                got: qdot.len(),
            });
        }
        if qdot.iter().any(|v| !v.is_finite()) || !dt.is_finite() || dt < 0.0 {
            self.counts.refused_commands += 1;
            return Err(BalanceError::NonFinite("joint velocity command"));
        }
        let mut report = BodyStepReport::default();
        let mut position = [0.0; NAO_JOINT_COUNT];
        let stiffness = [1.0; NAO_JOINT_COUNT];
        for (d, &k) in self.dof_joint.iter().enumerate() {
            let j = &self.mjcf.joints[k];
            report.max_speed_ratio = report.max_speed_ratio.max(qdot[d].abs() / j.velocity);
            let v = qdot[d].clamp(-j.velocity, j.velocity);
            let next = self.dof_target[d] + v * dt;
            if next < j.lower - 1e-9 || next > j.upper + 1e-9 {
                report.limit_violations += 1;
            }
            let slot = nao_joint_index(&j.name).expect("model dofs are NAO slots");
            position[slot] = next.clamp(j.lower, j.upper);
        }
        self.set_targets(&position, &stiffness);
        self.step(dt)
            .map_err(|e| BalanceError::Config(format!("MuJoCo body: {e}")))?;
        Ok(report)
    }
}

/// MuJoCo's own stepping, nothing around it: the NAO model in its `stand` keyframe, the
/// keyframe's controls held, `steps` calls of `mj_step`. The baseline of `ambit-lab bench
/// pipeline` on a `sim.mujoco` graph. Returns the final torso height, m (so the loop is
/// not optimised away).
pub fn raw_stand_steps(steps: usize) -> Result<f64, MujocoError> {
    check_version()?;
    let model = MjModel::from_xml_string(NAO_H25_V50_MJCF).map_err(|e| MujocoError::Compile {
        path: NAO_MJCF_PATH.to_string(),
        message: e.to_string(),
    })?;
    let key = model
        .name_to_id(MjtObjBase::mjOBJ_KEY, STAND_KEY)
        .ok_or_else(|| MujocoError::Missing {
            kind: "key",
            name: STAND_KEY.to_string(),
        })?;
    let torso = model
        .name_to_id(MjtObjBase::mjOBJ_BODY, "torso")
        .ok_or_else(|| MujocoError::Missing {
            kind: "body",
            name: "torso".to_string(),
        })?;
    let mut data = MjData::new(&model);
    data.reset_keyframe(key)
        .map_err(|e| MujocoError::Config(format!("keyframe `{STAND_KEY}`: {e}")))?;
    for _ in 0..steps {
        data.step();
    }
    Ok(data.xpos()[torso][2])
}
