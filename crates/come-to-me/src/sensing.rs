//! What the robot senses of the human, in both conditions at once: its head camera
//! with memory through its odometry (no context), and the external Kinect's frames
//! fused with that odometry (context). One sensor model for every world; each step it
//! reads the true state and gives the learner's [`Observation`].

use super::head_camera::{HeadCameraConfig, Sighting};
use super::observation::{Condition, ContextFusion, Observation, OwnCameraTracker};
use super::world::{STREAM_HEAD, STREAM_KINECT, WorldConfig, stream};
use ambit_geom::Pose2;
use ambit_perception::kinect_planar::PlanarKinect;
use rand_chacha::ChaCha8Rng;

/// The head camera and its memory, the Kinect and the context fusion, with their own
/// noise streams of the episode's seed (the world's ids, so a seed sees alike in every
/// world).
#[derive(Debug, Clone)]
pub struct Sensing {
    head_camera: HeadCameraConfig,
    fresh_s: f64,
    rng_head: ChaCha8Rng,
    rng_kinect: ChaCha8Rng,
    own: OwnCameraTracker,
    kinect: PlanarKinect,
    fusion: ContextFusion,
    sighting: Option<Sighting>,
    obs_own: Observation,
    obs_context: Observation,
    /// Whether the Kinect and its fusion run (off where the graph has its own).
    context: bool,
}

impl Sensing {
    /// The sensors of `config` with the noise streams of `seed`; nothing sensed yet.
    pub fn new(config: &WorldConfig, seed: u64) -> Self {
        Self {
            head_camera: config.head_camera,
            fresh_s: config.context_fresh_s,
            rng_head: stream(seed, STREAM_HEAD),
            rng_kinect: stream(seed, STREAM_KINECT),
            own: OwnCameraTracker::default(),
            kinect: PlanarKinect::new(config.kinect),
            fusion: ContextFusion::new(config.context_robot_gain, config.context_human_gain),
            sighting: None,
            obs_own: Observation::never_seen(0.0),
            obs_context: Observation::never_seen(0.0),
            context: true,
        }
    }

    /// The head camera alone: the Kinect and the context fusion stop running, and the
    /// context observation stays "never seen". For the bus, where `perception.kinect_sim`
    /// and `fusion.pose` are the context and the world only referees and reports the
    /// head camera's sightings; the Kinect has its own noise stream, so nothing else
    /// changes.
    pub fn own_camera_only(&mut self) {
        self.context = false;
        self.obs_context = Observation::never_seen(0.0);
    }

    /// Forgets everything and restarts the noise streams of `seed` (episode start).
    pub fn reset(&mut self, seed: u64) {
        self.rng_head = stream(seed, STREAM_HEAD);
        self.rng_kinect = stream(seed, STREAM_KINECT);
        self.kinect = PlanarKinect::new(*self.kinect.config());
        self.own.reset();
        self.fusion.reset();
    }

    /// One step at episode time `t_s` (s): the head camera sees the human (true map
    /// position `human`, m) from the robot's true map pose `truth` and remembers it
    /// through `odometry`; the Kinect captures and delivers its frames, which the
    /// fusion takes in. No allocation.
    pub fn sense(&mut self, t_s: f64, truth: Pose2, odometry: Pose2, human: [f64; 2]) {
        self.sighting = self.head_camera.measure(&truth, human, &mut self.rng_head);
        self.obs_own = self.own.update(t_s, self.sighting, odometry);
        if !self.context {
            return;
        }
        let fusion = &mut self.fusion;
        let fresh = self.fresh_s;
        self.kinect
            .tick(t_s, truth, human, odometry, &mut self.rng_kinect, |f| {
                fusion.ingest(&f, fresh)
            });
        self.obs_context = self.fusion.observe(t_s, odometry, self.fresh_s);
    }

    /// The learner's observation in a condition: context is the robot's own camera
    /// while it sees the human, the fused Kinect otherwise
    /// ([`Observation::own_else_context`]).
    pub fn observation(&self, condition: Condition) -> Observation {
        match condition {
            Condition::Context => Observation::own_else_context(self.obs_own, self.obs_context),
            Condition::NoContext => self.obs_own,
        }
    }

    /// The head camera's sighting this step, if any.
    pub fn sighting(&self) -> Option<Sighting> {
        self.sighting
    }
    /// The fused robot map pose at the current `odometry`, once the Kinect has
    /// localised the robot.
    pub fn fused_robot_pose(&self, odometry: Pose2) -> Option<Pose2> {
        self.fusion.robot_pose(odometry)
    }
    /// Kinect frames captured and lost to dropouts so far.
    pub fn kinect_frames(&self) -> (u64, u64) {
        (self.kinect.frames(), self.kinect.dropped_frames())
    }
}
