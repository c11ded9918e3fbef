//! A robot body on the ground plane as a world needs it: the [`Body`] trait (a command
//! in per step; the true pose, the odometry, the velocity and a fall out), and what the
//! simulated bodies share: [`BodyConfig`] (acceleration limits, fall predicate) and the
//! foot slip ([`SlipConfig`], [`SlipModel`]) that makes the truth drift from the
//! odometry. The bodies: [`KinematicBody`](super::kinematic_body::KinematicBody) and
//! [`LeggedBody`](super::legged_body::LeggedBody) (the LIPM walk), or on the bus
//! [`LegOdometryBody`](super::legged_body::LegOdometryBody).

use super::error::{TaskError, check_range};
use super::gait::{VelocityLimits, WalkVelocity};
use ambit_geom::Pose2;
use ambit_geom::noise::normal;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Foot slip: how the true motion departs from what the walk engine believes it did.
/// Biases are drawn once per episode (a real NAO drifts systematically, e.g. curving
/// when told to walk straight); the random walks add per-step noise whose variance
/// grows with the distance walked. Units in the field names.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlipConfig {
    /// SD of the per-episode relative stride error (true/believed - 1), unitless.
    pub scale_bias_sd: f64,
    /// SD of the per-episode yaw drift per metre walked, rad/m.
    pub yaw_bias_sd_per_m: f64,
    /// SD of the per-episode relative turn error, unitless.
    pub turn_scale_bias_sd: f64,
    /// Position random walk, m per sqrt(m walked).
    pub position_rw: f64,
    /// Heading random walk, rad per sqrt(m walked + 0.1 m/rad x rad turned).
    pub yaw_rw: f64,
}

impl Default for SlipConfig {
    fn default() -> Self {
        Self {
            scale_bias_sd: 0.05,
            yaw_bias_sd_per_m: 0.05,
            turn_scale_bias_sd: 0.05,
            position_rw: 0.01,
            yaw_rw: 0.02,
        }
    }
}

/// How the body follows commands.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodyConfig {
    /// Time to go from standing to full speed on any axis, s (default one step, 0.42 s):
    /// the walk engine changes speed step by step. Acceleration limits are
    /// `limit / accel_time_s` per axis.
    pub accel_time_s: f64,
    /// The fall threshold on the low-passed normalised velocity demand, see
    /// [`KinematicBody::demand`](super::kinematic_body::KinematicBody::demand) (default 1.2).
    pub fall_demand: f64,
    /// Time constant of the demand's low-pass filter, s (default 0.1 s: the swing in
    /// progress is committed, the next step can be re-planned).
    pub fall_time_constant_s: f64,
    /// Foot slip.
    pub slip: SlipConfig,
}

impl Default for BodyConfig {
    fn default() -> Self {
        Self {
            accel_time_s: 0.42,
            fall_demand: 1.2,
            fall_time_constant_s: 0.1,
            slip: SlipConfig::default(),
        }
    }
}

impl BodyConfig {
    /// Acceleration limits `[x m/s^2, y m/s^2, theta rad/s^2]` for these velocity limits:
    /// full speed on any axis in `accel_time_s`.
    pub fn accel_limits(&self, limits: VelocityLimits) -> [f64; 3] {
        let t = self.accel_time_s;
        [limits.vx_max / t, limits.vy_max / t, limits.vtheta_max / t]
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), TaskError> {
        check_range("body.accel_time_s", self.accel_time_s, 0.02, 5.0, "s")?;
        check_range("body.fall_demand", self.fall_demand, 0.0, 10.0, "")?;
        check_range(
            "body.fall_time_constant_s",
            self.fall_time_constant_s,
            0.001,
            10.0,
            "s",
        )?;
        let s = &self.slip;
        check_range("body.slip.scale_bias_sd", s.scale_bias_sd, 0.0, 0.5, "")?;
        check_range(
            "body.slip.yaw_bias_sd_per_m",
            s.yaw_bias_sd_per_m,
            0.0,
            1.0,
            "rad/m",
        )?;
        check_range(
            "body.slip.turn_scale_bias_sd",
            s.turn_scale_bias_sd,
            0.0,
            0.5,
            "",
        )?;
        check_range(
            "body.slip.position_rw",
            s.position_rw,
            0.0,
            0.5,
            "m/sqrt(m)",
        )?;
        check_range("body.slip.yaw_rw", s.yaw_rw, 0.0, 1.0, "rad/sqrt(m)")
    }
}

/// A robot body on the ground plane, stepped by a world once per control period
/// (20 ms): a command in; the true map pose, the dead-reckoned odometry, the body
/// velocity and whether it has fallen out. The world owns the body's noise stream
/// (the episode seed's body stream) and lends it to every call, so a seed slips alike
/// whatever else draws.
///
/// A physics body plugs in here: `step` advances its model by `dt_s` in as many
/// substeps as it likes, `truth` reads the pelvis' ground pose from the model,
/// `odometry` what its legs believe (or the truth integrated with a slip model),
/// `velocity` the pelvis velocity in the robot frame, and `step` returns a fall when a
/// contact or the pelvis height says so; `reset` puts the model at the start pose,
/// standing. The world adds the human, the sensors and time; the
/// [`Referee`](super::referee::Referee) judges what the body did.
pub trait Body {
    /// What the body takes each step: a walk velocity, or on the bus the walk's leg
    /// odometry (the walk engine runs in another actor); a physics body may take joint
    /// targets.
    type Command;
    /// Why a step failed (a command the body refuses, a model that diverged);
    /// [`Infallible`](std::convert::Infallible) for a body that never fails.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Stands the body still at `start` (true map pose; the odometry restarts there),
    /// drawing the episode's randomness (e.g. slip biases) from `rng`.
    fn reset(&mut self, start: Pose2, rng: &mut ChaCha8Rng);

    /// Advances the body by `dt_s` seconds under `cmd`; `Ok(true)` if it fell on this
    /// step (a fallen body stays fallen until `reset`).
    fn step(
        &mut self,
        cmd: Self::Command,
        dt_s: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<bool, Self::Error>;

    /// Makes the body fall now: the hook for an external fall detector.
    fn fall(&mut self);

    /// True pose in the map frame.
    fn truth(&self) -> Pose2;
    /// Dead-reckoned pose, from the start pose of the last `reset`.
    fn odometry(&self) -> Pose2;
    /// Body velocity in the robot frame (m/s, rad/s).
    fn velocity(&self) -> WalkVelocity;
    /// Distance walked since the last `reset`, as the odometry believes it, m.
    fn walked_m(&self) -> f64;
    /// Whether the body has fallen.
    fn fallen(&self) -> bool;
}

/// The slip of one episode: the biases of [`SlipConfig`] drawn once, then per-increment
/// noise. Shared by the [`KinematicBody`](super::kinematic_body::KinematicBody) and the
/// legged bodies (which slip the walk engine's leg-odometry increments), so all drift
/// alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipModel {
    config: SlipConfig,
    scale_bias: f64,
    yaw_bias_per_m: f64,
    turn_scale_bias: f64,
}

impl SlipModel {
    /// No bias until the first draw (a body not yet reset).
    pub(crate) fn unbiased(config: SlipConfig) -> Self {
        Self {
            config,
            scale_bias: 0.0,
            yaw_bias_per_m: 0.0,
            turn_scale_bias: 0.0,
        }
    }

    /// Draws the episode's biases from `rng` (three normal draws, in field order).
    pub fn new(config: SlipConfig, rng: &mut ChaCha8Rng) -> Self {
        Self {
            config,
            scale_bias: normal(rng, config.scale_bias_sd),
            yaw_bias_per_m: normal(rng, config.yaw_bias_sd_per_m),
            turn_scale_bias: normal(rng, config.turn_scale_bias_sd),
        }
    }

    /// The true pose increment for a believed body-frame displacement `dx`, `dy` (m)
    /// and turn `dth` (rad): biases plus random walks whose variance grows with the
    /// distance walked and the angle turned. Always three normal draws.
    pub fn apply(&self, dx: f64, dy: f64, dth: f64, rng: &mut ChaCha8Rng) -> Pose2 {
        let s = &self.config;
        let ds = dx.hypot(dy);
        let scale = 1.0 + self.scale_bias;
        let rw = s.position_rw * ds.sqrt();
        let tx = dx * scale + normal(rng, rw);
        let ty = dy * scale + normal(rng, rw);
        let tth = dth * (1.0 + self.turn_scale_bias)
            + self.yaw_bias_per_m * ds
            + normal(rng, s.yaw_rw * (ds + 0.1 * dth.abs()).sqrt());
        arc_delta(tx, ty, tth)
    }
}

/// A body-frame displacement as a pose increment, translating along the midpoint
/// heading of the turn.
pub fn arc_delta(dx: f64, dy: f64, dth: f64) -> Pose2 {
    let (s, c) = (0.5 * dth).sin_cos();
    Pose2 {
        x: c * dx - s * dy,
        y: s * dx + c * dy,
        theta: dth,
    }
}
