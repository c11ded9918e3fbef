//! `sim.mujoco` (feature `mujoco`): an [`ambit_mujoco::body::MujocoBody`] on the bus, in
//! place of `balance.sim_body`. `JointTargets` in (positions and stiffness; the episode
//! start of `TaskEpisode` resets it to its stand keyframe); `JointState`, `ImuState`,
//! `FootContacts` and `BodyTruth` out. Each tick runs the physics steps of one period, on
//! the sim clock or the real one. An optional push (config) acts on the torso.

use ambit_mujoco::body::{FallCause, FallConfig, MujocoBody, Push};
use ambit_mujoco::observe::BodyObservation;
use ambit_mujoco::{MujocoError, NaoMjcf};
use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{BodyTruth, FootContacts, ImuState, JointState, JointTargets, TaskEpisode};
use serde::Deserialize;

/// Fall thresholds (see [`FallConfig`]).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FallSettings {
    /// Torso below this height, m.
    pub min_torso_height_m: f64,
    /// Torso tilt past this angle, rad.
    pub max_tilt_rad: f64,
}

impl Default for FallSettings {
    fn default() -> Self {
        let f = FallConfig::default();
        Self {
            min_torso_height_m: f.min_torso_height_m,
            max_tilt_rad: f.max_tilt_rad,
        }
    }
}

/// A force on the torso's CoM for a while (a test's push; see [`Push`]).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushSettings {
    /// Start, s of simulated time after the last reset.
    pub start_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Force in the world frame, N.
    pub force_n: [f64; 3],
}

/// Config of `sim.mujoco`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MujocoActorConfig {
    /// MJCF file (relative to the manifest); the embedded robots/nao_h25_v50.mjcf.xml if
    /// unset. It must have the generator's layout (joint, sensor and site names).
    #[serde(default)]
    pub model: Option<String>,
    /// Fall thresholds.
    #[serde(default)]
    pub fall: FallSettings,
    /// A push at the torso.
    #[serde(default)]
    pub push: Option<PushSettings>,
}

/// The MuJoCo NAO on the bus.
pub struct MujocoActor {
    targets_in: Sub<JointTargets>,
    episode_in: Sub<TaskEpisode>,
    state_out: Pub<JointState>,
    imu_out: Pub<ImuState>,
    feet_out: Pub<FootContacts>,
    truth_out: Pub<BodyTruth>,
    body: MujocoBody,
    falls: u64,
    first_fall: Option<(f64, FallCause)>,
    resets: u64,
}

fn cfg(e: MujocoError) -> ActorError {
    ActorError::Config(e.to_string())
}

fn tick(e: MujocoError) -> ActorError {
    ActorError::Other(format!("sim.mujoco: {e}"))
}

impl Actor for MujocoActor {
    const KIND: &'static str = "sim.mujoco";
    type Config = MujocoActorConfig;

    fn new(c: MujocoActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let fall = FallConfig {
            min_torso_height_m: c.fall.min_torso_height_m,
            max_tilt_rad: c.fall.max_tilt_rad,
        };
        if !(fall.min_torso_height_m.is_finite()
            && fall.max_tilt_rad > 0.0
            && fall.max_tilt_rad < std::f64::consts::PI)
        {
            return Err(ActorError::Config(format!(
                "fall = {:?}: min_torso_height_m must be finite and max_tilt_rad in (0, pi)",
                c.fall
            )));
        }
        let body = match &c.model {
            None => MujocoBody::nao(fall).map_err(cfg)?,
            Some(path) => {
                let file = ports.resolve(path);
                let xml = std::fs::read_to_string(&file).map_err(|e| {
                    ActorError::Config(format!("model = {:?}: {e}", file.display()))
                })?;
                MujocoBody::from_xml(
                    &xml,
                    &file.display().to_string(),
                    NaoMjcf::nao_h25().map_err(cfg)?,
                    fall,
                )
                .map_err(cfg)?
            }
        };
        let mut body = body;
        let push = c.push.map(|p| Push {
            start_s: p.start_s,
            duration_s: p.duration_s,
            force_n: p.force_n,
        });
        body.schedule_push(push).map_err(cfg)?;
        Ok(Self {
            targets_in: ports.subscribe("targets")?,
            episode_in: ports.subscribe("episode")?,
            state_out: ports.publish("state")?,
            imu_out: ports.publish("imu")?,
            feet_out: ports.publish("feet")?,
            truth_out: ports.publish("truth")?,
            body,
            falls: 0,
            first_fall: None,
            resets: 0,
        })
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        if let Some(e) = self.episode_in.latest()?
            && e.phase == TaskEpisode::START
        {
            self.body.reset().map_err(tick)?;
            self.resets += 1;
        }
        if let Some(t) = self.targets_in.latest()? {
            let (position, stiffness) = (t.position, t.stiffness);
            self.body.set_targets(&position, &stiffness);
        }
        let was_fallen = self.body.fallen().is_some();
        let fell = self.body.step(ctx.period_s()).map_err(tick)?;
        if let (false, Some(cause)) = (was_fallen, fell) {
            self.falls += 1;
            tracing::warn!(t = self.body.time(), ?cause, "the MuJoCo NAO fell");
            self.first_fall.get_or_insert((self.body.time(), cause));
        }
        let o = self.body.observe();
        self.publish(&o)
    }

    fn results(&self) -> Option<serde_json::Value> {
        let o = self.body.observe();
        let c = self.body.input_counts();
        let (drift, max_drift) = self.body.com_drift_m();
        Some(serde_json::json!({ "mujoco": {
            "falls": self.falls,
            "first_fall_s": self.first_fall.as_ref().map(|f| f.0),
            "first_fall_cause": self.first_fall.as_ref().map(|f| format!("{:?}", f.1)),
            "com_drift_m": drift,
            "max_com_drift_m": max_drift,
            "push": self.body.scheduled_push().map(|p| serde_json::json!({
                "start_s": p.start_s, "duration_s": p.duration_s, "force_n": p.force_n,
                "impulse_n_s": p.impulse_n_s(),
            })),
            "resets": self.resets,
            "base_position_m": o.truth.base_position,
            "com_m": o.truth.com,
            "sim_time_s": o.time_s,
            "refused_commands": c.refused_commands,
            "clamped_positions": c.clamped_positions,
            "clamped_stiffness": c.clamped_stiffness,
        }}))
    }
}

impl MujocoActor {
    fn publish(&mut self, o: &BodyObservation) -> Result<(), ActorError> {
        self.state_out.publish_with(|m| {
            m.position = o.position;
            m.velocity = o.velocity;
            m.effort = o.effort;
        })?;
        self.imu_out.publish_with(|m| {
            let [ax, ay, az] = o.imu.accelerometer;
            let [gx, gy, gz] = o.imu.gyrometer;
            m.accelerometer = ambit_schemas::Vec3 {
                x: ax,
                y: ay,
                z: az,
            };
            m.gyrometer = ambit_schemas::Vec3 {
                x: gx,
                y: gy,
                z: gz,
            };
            m.angle = o.imu.angle;
        })?;
        self.feet_out.publish_with(|m| {
            for (f, foot) in o.feet.iter().enumerate() {
                m.fsr[4 * f..4 * f + 4].copy_from_slice(&foot.fsr);
                m.normal_force[f] = foot.normal_force;
                let cop = foot.cop.unwrap_or([0.0; 2]);
                m.cop[2 * f..2 * f + 2].copy_from_slice(&cop);
                m.loaded[f] = u32::from(foot.cop.is_some());
            }
            m.total_normal_force = o.fsr_total_n;
        })?;
        let fallen = self.body.fallen().is_some();
        self.truth_out.publish_with(|m| {
            let t = &o.truth;
            let [x, y, z] = t.base_position;
            m.base_position = ambit_schemas::Vec3 { x, y, z };
            let [w, qx, qy, qz] = t.base_quaternion;
            m.base_orientation = ambit_schemas::Quat {
                x: qx,
                y: qy,
                z: qz,
                w,
            };
            let [cx, cy, cz] = t.com;
            m.com = ambit_schemas::Vec3 {
                x: cx,
                y: cy,
                z: cz,
            };
            m.zmp = t.zmp.unwrap_or([0.0; 2]);
            m.zmp_valid = u32::from(t.zmp.is_some());
            m.floor_normal_force = t.floor_normal_force;
            m.fallen = u32::from(fallen);
        })
    }
}
