//! The come-to-me world: body, human, head camera and external Kinect, stepped at a
//! fixed dt, producing the learner's observation in both conditions.

use super::body::{BodyConfig, SimBody};
use super::episode::EpisodeSpec;
use super::error::{TaskError, check_range};
use super::gait::{GaitLimits, VelocityLimits, WalkVelocity};
use super::head_camera::{HeadCameraConfig, Sighting};
use super::human::SimHuman;
use super::kinect::{KinectConfig, SimKinect};
use super::observation::{Condition, ContextFusion, Observation, OwnCameraTracker};
use ambit_geom::Pose2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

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
    /// The external Kinect.
    pub kinect: KinectConfig,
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
            kinect: KinectConfig::default(),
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
        self.kinect.validate()?;
        check_range("context_fresh_s", self.context_fresh_s, 0.0, 5.0, "s")?;
        check_range("context_robot_gain", self.context_robot_gain, 0.01, 1.0, "")?;
        check_range("context_human_gain", self.context_human_gain, 0.01, 1.0, "")
    }
}

/// Random stream ids: one stream per noise source, so that, e.g., the head camera's
/// noise is the same whatever the Kinect does.
/// The bus version's worlds use the same ids, so a seed slips and sees alike.
pub(crate) const STREAM_BODY: u64 = 1;
pub(crate) const STREAM_HEAD: u64 = 2;
pub(crate) const STREAM_KINECT: u64 = 3;

/// The random stream `id` of `seed`.
pub(crate) fn stream(seed: u64, id: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(id);
    r
}

/// The simulated world of one episode. Both conditions' sensors run on every step (the
/// world is the same whichever the learner reads), so a seed gives the same world in
/// both conditions, up to what the robot does.
#[derive(Debug, Clone)]
pub struct ComeToMeWorld {
    config: WorldConfig,
    limits: VelocityLimits,
    spec: EpisodeSpec,
    body: SimBody,
    human: SimHuman,
    human_now: [f64; 2],
    kinect: SimKinect,
    rng_body: ChaCha8Rng,
    rng_head: ChaCha8Rng,
    rng_kinect: ChaCha8Rng,
    own: OwnCameraTracker,
    fusion: ContextFusion,
    sighting: Option<Sighting>,
    obs_context: Observation,
    obs_own: Observation,
    time_s: f64,
    steps: u64,
    fell_at_s: Option<f64>,
}

impl ComeToMeWorld {
    /// A world at the start of `episode`.
    pub fn new(config: WorldConfig, episode: &EpisodeSpec) -> Result<Self, TaskError> {
        config.validate()?;
        let limits = config.gait.velocity_limits();
        let mut rng_body = stream(episode.seed, STREAM_BODY);
        let body = SimBody::new(limits, config.body, episode.robot_start, &mut rng_body);
        let mut w = Self {
            config,
            limits,
            spec: *episode,
            body,
            human: episode.human,
            human_now: episode.human.start,
            kinect: SimKinect::new(config.kinect),
            rng_body,
            rng_head: stream(episode.seed, STREAM_HEAD),
            rng_kinect: stream(episode.seed, STREAM_KINECT),
            own: OwnCameraTracker::default(),
            fusion: ContextFusion::new(config.context_robot_gain, config.context_human_gain),
            sighting: None,
            obs_context: Observation {
                distance: 0.0,
                bearing: 0.0,
                visibility: super::Visibility::NeverSeen,
                since_seen_s: 0.0,
                time_s: 0.0,
            },
            obs_own: Observation {
                distance: 0.0,
                bearing: 0.0,
                visibility: super::Visibility::NeverSeen,
                since_seen_s: 0.0,
                time_s: 0.0,
            },
            time_s: 0.0,
            steps: 0,
            fell_at_s: None,
        };
        w.sense();
        Ok(w)
    }

    /// Restarts at `episode` (no allocation; the configuration is kept).
    pub fn reset(&mut self, episode: &EpisodeSpec) {
        self.spec = *episode;
        self.rng_body = stream(episode.seed, STREAM_BODY);
        self.rng_head = stream(episode.seed, STREAM_HEAD);
        self.rng_kinect = stream(episode.seed, STREAM_KINECT);
        self.body = SimBody::new(
            self.limits,
            self.config.body,
            episode.robot_start,
            &mut self.rng_body,
        );
        self.human = episode.human;
        self.human_now = episode.human.start;
        self.kinect = SimKinect::new(self.config.kinect);
        self.own.reset();
        self.fusion.reset();
        self.time_s = 0.0;
        self.steps = 0;
        self.fell_at_s = None;
        self.sense();
    }

    /// Advances the world by one `dt` under `cmd` (robot frame): body (clamped,
    /// acceleration-limited, slipping, fall check), human, then the sensors at the new
    /// time. No allocation.
    pub fn step(&mut self, cmd: WalkVelocity) {
        let dt = self.config.dt_s;
        if self.body.step(cmd, dt, &mut self.rng_body) {
            self.fell_at_s = Some(self.time_s + dt);
        }
        self.steps += 1;
        self.time_s = self.steps as f64 * dt;
        self.human_now = self.human.position_at(self.time_s);
        self.sense();
    }

    fn sense(&mut self) {
        let truth = self.body.truth();
        let odo = self.body.odometry();
        let t = self.time_s;
        self.sighting = self
            .config
            .head_camera
            .measure(&truth, self.human_now, &mut self.rng_head);
        self.obs_own = self.own.update(t, self.sighting, odo);
        let fusion = &mut self.fusion;
        let fresh = self.config.context_fresh_s;
        self.kinect
            .tick(t, truth, self.human_now, odo, &mut self.rng_kinect, |f| {
                fusion.ingest(&f, fresh)
            });
        self.obs_context = self.fusion.observe(t, odo, self.config.context_fresh_s);
    }

    /// The learner's observation in a condition.
    pub fn observation(&self, condition: Condition) -> Observation {
        match condition {
            Condition::Context => Observation::own_else_context(self.obs_own, self.obs_context),
            Condition::NoContext => self.obs_own,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }
    /// The episode being simulated.
    pub fn episode(&self) -> &EpisodeSpec {
        &self.spec
    }
    /// Velocity limits from the gait.
    pub fn limits(&self) -> VelocityLimits {
        self.limits
    }
    /// Acceleration limits `[x m/s^2, y m/s^2, theta rad/s^2]`.
    pub fn accel_limits(&self) -> [f64; 3] {
        self.body.accel_limits()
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
        &self.human
    }
    /// The head camera's sighting this step, if any.
    pub fn sighting(&self) -> Option<Sighting> {
        self.sighting
    }
    /// The fused robot map pose (context condition), if the Kinect has localised it.
    pub fn fused_robot_pose(&self) -> Option<Pose2> {
        self.fusion.robot_pose(self.body.odometry())
    }
    /// Makes the robot fall now: the hook for an external fall detector (the bus
    /// version's ZMP test from the walk engine). To rely on it alone, set
    /// `body.fall_demand` to its maximum (10) so the built-in predicate never fires.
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
    /// The low-passed velocity demand the fall predicate watches.
    pub fn fall_demand(&self) -> f64 {
        self.body.filtered_demand()
    }
    /// Kinect frames captured and lost to dropouts so far.
    pub fn kinect_frames(&self) -> (u64, u64) {
        (self.kinect.frames(), self.kinect.dropped_frames())
    }
}
