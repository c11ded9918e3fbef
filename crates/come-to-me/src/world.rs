//! The come-to-me world: a [`Body`], the human, and the robot's [`Sensing`] (head
//! camera, external Kinect), stepped at a fixed dt, producing the learner's observation
//! in both conditions. One world for every body: [`ComeToMeWorld`] is the kinematic
//! body's, `ComeToMeWorld<LeggedBody>` the LIPM walk's, `ComeToMeWorld<LegOdometryBody>`
//! the bus's (the walk in another actor).

use super::body::{Body, BodyConfig};
use super::episode::EpisodeSpec;
use super::error::{TaskError, check_range};
use super::gait::{GaitLimits, VelocityLimits, WalkVelocity};
use super::head_camera::{HeadCameraConfig, Sighting};
use super::human::SimHuman;
use super::kinematic_body::KinematicBody;
use super::observation::{Condition, Observation};
use super::sensing::Sensing;
use ambit_geom::Pose2;
use ambit_perception::kinect_planar::PlanarKinectConfig;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::convert::Infallible;

/// Everything about the world that stays fixed across episodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldConfig {
    /// Step, s (20 ms: the control cycle).
    pub dt_s: f64,
    /// NAO gait limits (Table I).
    pub gait: GaitLimits,
    /// Body dynamics, slip and fall predicate.
    pub body: BodyConfig,
    /// The robot's head camera.
    pub head_camera: HeadCameraConfig,
    /// The external Kinect (the planar model).
    pub kinect: PlanarKinectConfig,
    /// How old the latest Kinect sighting of the human may be and still count as
    /// visible, s (0.25 s: latency plus a few lost frames).
    pub context_fresh_s: f64,
    /// Context fusion: per-frame gain of a Kinect fix on the robot pose (0.2 at 30 Hz:
    /// about 0.15 s time constant, noise SD down to a third).
    pub context_robot_gain: f64,
    /// Context fusion: per-frame gain on the human position (0.5: lag under 2 cm for a
    /// human walking 0.4 m/s).
    pub context_human_gain: f64,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            dt_s: 0.02,
            gait: GaitLimits::default(),
            body: BodyConfig::default(),
            head_camera: HeadCameraConfig::default(),
            kinect: PlanarKinectConfig::default(),
            context_fresh_s: 0.25,
            context_robot_gain: 0.2,
            context_human_gain: 0.5,
        }
    }
}

impl WorldConfig {
    /// Checks every part.
    pub fn validate(&self) -> Result<(), TaskError> {
        check_range("dt_s", self.dt_s, 0.001, 0.1, "s")?;
        self.gait.validate()?;
        self.body.validate()?;
        self.head_camera.validate()?;
        self.kinect.validate().map_err(TaskError::Kinect)?;
        check_range("context_fresh_s", self.context_fresh_s, 0.0, 5.0, "s")?;
        check_range("context_robot_gain", self.context_robot_gain, 0.01, 1.0, "")?;
        check_range("context_human_gain", self.context_human_gain, 0.01, 1.0, "")
    }
}

/// Random stream ids: one stream per noise source, so that, e.g., the head camera's
/// noise is the same whatever the Kinect does.
/// Every body and sensor of every world uses these, so a seed slips and sees alike.
pub(crate) const STREAM_BODY: u64 = 1;
pub(crate) const STREAM_HEAD: u64 = 2;
pub(crate) const STREAM_KINECT: u64 = 3;

/// The random stream `id` of `seed`.
pub(crate) fn stream(seed: u64, id: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(id);
    r
}

/// The simulated world of one episode, around a body `B` (by default the kinematic
/// one). Both conditions' sensors run on every step (the world is the same whichever
/// the learner reads), so a seed gives the same world in both conditions, up to what
/// the robot does. The [`Referee`](super::referee::Referee) judges it.
#[derive(Debug, Clone)]
pub struct ComeToMeWorld<B: Body = KinematicBody> {
    config: WorldConfig,
    limits: VelocityLimits,
    spec: EpisodeSpec,
    body: B,
    human_now: [f64; 2],
    rng_body: ChaCha8Rng,
    sensing: Sensing,
    time_s: f64,
    steps: u64,
    fell_at_s: Option<f64>,
}

impl ComeToMeWorld<KinematicBody> {
    /// The kinematic body's world at the start of `episode`.
    pub fn new(config: WorldConfig, episode: &EpisodeSpec) -> Result<Self, TaskError> {
        config.validate()?;
        let limits = config.gait.velocity_limits();
        let mut rng = stream(episode.seed, STREAM_BODY);
        let body = KinematicBody::new(limits, config.body, episode.robot_start, &mut rng);
        Self::with_body(config, episode, body)
    }

    /// The low-passed velocity demand the kinematic body's fall predicate watches.
    pub fn fall_demand(&self) -> f64 {
        self.body.filtered_demand()
    }
}

impl<B: Body<Error = Infallible>> ComeToMeWorld<B> {
    /// [`ComeToMeWorld::try_step`] for a body that cannot fail.
    pub fn step(&mut self, cmd: B::Command) {
        let Ok(()) = self.try_step(cmd);
    }
}

impl<B: Body> ComeToMeWorld<B> {
    /// A world at the start of `episode` around `body` (reset to the episode's start).
    pub fn with_body(
        config: WorldConfig,
        episode: &EpisodeSpec,
        body: B,
    ) -> Result<Self, TaskError> {
        config.validate()?;
        let mut w = Self {
            config,
            limits: config.gait.velocity_limits(),
            spec: *episode,
            body,
            human_now: episode.human.start,
            rng_body: stream(episode.seed, STREAM_BODY),
            sensing: Sensing::new(&config, episode.seed),
            time_s: 0.0,
            steps: 0,
            fell_at_s: None,
        };
        w.reset(episode);
        Ok(w)
    }

    /// Restarts at `episode` (no allocation; the configuration is kept): the body
    /// stands at the start pose with the episode's slip, the sensors forget.
    pub fn reset(&mut self, episode: &EpisodeSpec) {
        self.spec = *episode;
        self.rng_body = stream(episode.seed, STREAM_BODY);
        self.sensing.reset(episode.seed);
        self.body.reset(episode.robot_start, &mut self.rng_body);
        self.human_now = episode.human.start;
        self.time_s = 0.0;
        self.steps = 0;
        self.fell_at_s = None;
        self.sense();
    }

    /// Advances the world by one `dt` under `cmd`: the body (for the kinematic one:
    /// clamped, acceleration-limited, slipping, fall check), the human, then the
    /// sensors at the new time. No allocation (unless the body allocates).
    pub fn try_step(&mut self, cmd: B::Command) -> Result<(), B::Error> {
        let dt = self.config.dt_s;
        if self.body.step(cmd, dt, &mut self.rng_body)? {
            self.fell_at_s = Some(self.time_s + dt);
        }
        self.steps += 1;
        self.time_s = self.steps as f64 * dt;
        self.human_now = self.spec.human.position_at(self.time_s);
        self.sense();
        Ok(())
    }

    /// The head camera alone ([`Sensing::own_camera_only`]): for a world whose context
    /// comes from elsewhere (the bus graph's Kinect and fusion actors).
    pub fn own_camera_only(mut self) -> Self {
        self.sensing.own_camera_only();
        self
    }

    fn sense(&mut self) {
        let (truth, odo) = (self.body.truth(), self.body.odometry());
        self.sensing.sense(self.time_s, truth, odo, self.human_now);
    }

    /// The learner's observation in a condition.
    pub fn observation(&self, condition: Condition) -> Observation {
        self.sensing.observation(condition)
    }

    /// The configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }
    /// The episode being simulated.
    pub fn episode(&self) -> &EpisodeSpec {
        &self.spec
    }
    /// The body.
    pub fn body(&self) -> &B {
        &self.body
    }
    /// Velocity limits from the gait.
    pub fn limits(&self) -> VelocityLimits {
        self.limits
    }
    /// Acceleration limits `[x m/s^2, y m/s^2, theta rad/s^2]` of the body config.
    pub fn accel_limits(&self) -> [f64; 3] {
        self.config.body.accel_limits(self.limits)
    }
    /// Episode time, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }
    /// Steps taken this episode.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// The robot's true pose in the map frame.
    pub fn robot_pose(&self) -> Pose2 {
        self.body.truth()
    }
    /// The robot's odometry (dead-reckoned) pose; the odometry frame is the true start
    /// pose, so `robot_pose() - odometry()` is the drift.
    pub fn odometry(&self) -> Pose2 {
        self.body.odometry()
    }
    /// The robot's body velocity in the robot frame.
    pub fn body_velocity(&self) -> WalkVelocity {
        self.body.velocity()
    }
    /// Distance walked this episode, m.
    pub fn walked_m(&self) -> f64 {
        self.body.walked_m()
    }
    /// The human's true map position, m.
    pub fn human_position(&self) -> [f64; 2] {
        self.human_now
    }
    /// The human (start, walk).
    pub fn human(&self) -> &SimHuman {
        &self.spec.human
    }
    /// The head camera's sighting this step, if any.
    pub fn sighting(&self) -> Option<Sighting> {
        self.sensing.sighting()
    }
    /// The fused robot map pose (context condition), if the Kinect has localised it.
    pub fn fused_robot_pose(&self) -> Option<Pose2> {
        self.sensing.fused_robot_pose(self.body.odometry())
    }
    /// Makes the robot fall now: the hook for an external fall detector (the bus
    /// version's ZMP test from the walk engine). To rely on it alone with the
    /// kinematic body, set `body.fall_demand` to its maximum (10) so the built-in
    /// predicate never fires.
    pub fn fall(&mut self) {
        if !self.body.fallen() {
            self.body.fall();
            self.fell_at_s = Some(self.time_s);
        }
    }
    /// Whether the robot has fallen.
    pub fn fallen(&self) -> bool {
        self.body.fallen()
    }
    /// When the robot fell, s.
    pub fn fell_at_s(&self) -> Option<f64> {
        self.fell_at_s
    }
    /// Kinect frames captured and lost to dropouts so far.
    pub fn kinect_frames(&self) -> (u64, u64) {
        self.sensing.kinect_frames()
    }
}
