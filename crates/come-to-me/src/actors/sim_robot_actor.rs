//! `fusion.sim_robot` ([`SimRobotActor`]): a simulated NAO walking a fixed velocity
//! command (a circle, a straight line) with the task family's body model
//! ([`crate::KinematicBody`]: gait and acceleration limits, foot slip, drifting
//! odometry). It is the robot side of graphs that exercise perception and fusion
//! without the learner, e.g. `manifests/context-demo.toml`.
//!
//! Publishes `truth` (Pose, map frame: where the robot really is, for the simulated
//! Kinect to observe and for scoring), `odometry` (Odometry, odom frame: what the
//! robot believes it walked; the odom frame is the true start pose, so drift is
//! `truth - odometry`) and, when the config maps landmarks, `landmarks`
//! (LandmarkSightings, robot frame: what its own camera sees of them every
//! `landmark_every` ticks, [`ambit_fusion::landmarks_camera`]) for `fusion.pose`'s EKF-SLAM.

use crate::body::{Body, BodyConfig};
use crate::gait::{GaitLimits, WalkVelocity};
use crate::kinematic_body::KinematicBody;
use ambit_actors::convert::sighting_from_observation;
use ambit_fusion::landmarks_camera::{LandmarkCameraConfig, MapLandmark};
use ambit_geom::Pose2;
use ambit_runtime::{Actor, ActorError, Context, Ports, Pub};
use ambit_schemas::{Frame, LandmarkSightings, Odometry, Pose, Quat, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// Torso height above the ground of a standing NAO, m (the odometry's z).
const TORSO_HEIGHT: f64 = 0.33;

/// Config of `fusion.sim_robot`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimRobotConfig {
    /// Start pose in the map `[x m, y m, yaw rad]`.
    pub start: [f64; 3],
    /// Commanded body velocity `[vx m/s, vy m/s, vtheta rad/s]`, clamped to NAO's gait
    /// limits (0.095 m/s forward, 0.048 m/s lateral, 0.415 rad/s); `vx / vtheta` is the
    /// radius of the circle walked, m.
    pub velocity: [f64; 3],
    /// Acceleration, fall threshold and foot slip.
    #[serde(default)]
    pub body: BodyConfig,
    /// Landmarks in the map that the robot's camera can sight (empty: none published).
    #[serde(default)]
    pub landmarks: Vec<MapLandmark>,
    /// The robot camera's field of view, range and noise.
    #[serde(default)]
    pub camera: LandmarkCameraConfig,
    /// Ticks between landmark sightings (camera frames), >= 1.
    #[serde(default = "default_landmark_every")]
    pub landmark_every: u32,
}

fn default_landmark_every() -> u32 {
    5
}

/// `fusion.sim_robot`: truth and drifting odometry of a walking NAO.
pub struct SimRobotActor {
    config: SimRobotConfig,
    body: Option<KinematicBody>,
    truth: Pub<Pose>,
    odometry: Pub<Odometry>,
    landmarks: Pub<LandmarkSightings>,
    sightings: LandmarkSightings,
    camera_rng: ChaCha8Rng,
    steps: u64,
    sightings_published: u64,
}

impl Actor for SimRobotActor {
    const KIND: &'static str = "fusion.sim_robot";
    type Config = SimRobotConfig;

    fn new(config: SimRobotConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let finite = config
            .start
            .iter()
            .chain(&config.velocity)
            .all(|v| v.is_finite());
        if !finite {
            return Err(ActorError::Config(format!(
                "start = {:?}, velocity = {:?}: give finite numbers (m, rad, m/s, rad/s)",
                config.start, config.velocity
            )));
        }
        config
            .body
            .validate()
            .map_err(|e| ActorError::Config(e.to_string()))?;
        config.camera.validate().map_err(ActorError::Config)?;
        if config.landmark_every == 0 {
            return Err(ActorError::Config(
                "landmark_every = 0: give the ticks between camera frames, >= 1".into(),
            ));
        }
        if let Some(l) = config
            .landmarks
            .iter()
            .find(|l| !l.position.iter().all(|v| v.is_finite()))
        {
            return Err(ActorError::Config(format!(
                "landmarks: id {} has position {:?}: give finite map coordinates, m",
                l.id, l.position
            )));
        }
        let mut landmarks = ports.publish("landmarks")?;
        landmarks.set_frame(Frame::Robot);
        let mut truth = ports.publish("truth")?;
        truth.set_frame(Frame::Map);
        let mut odometry = ports.publish("odometry")?;
        odometry.set_frame(Frame::Odom);
        Ok(Self {
            config,
            body: None,
            truth,
            odometry,
            landmarks,
            sightings: LandmarkSightings::default(),
            camera_rng: ChaCha8Rng::seed_from_u64(0),
            steps: 0,
            sightings_published: 0,
        })
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let c = &self.config;
        if self.body.is_none() {
            // Built on the first tick from the run's seed: the slip biases, then the
            // camera's own noise stream, so the walk is the same with or without
            // landmarks.
            self.body = Some(KinematicBody::new(
                GaitLimits::default().velocity_limits(),
                c.body,
                Pose2::new(c.start[0], c.start[1], c.start[2]),
                ctx.rng(),
            ));
            self.camera_rng = ChaCha8Rng::seed_from_u64(ctx.rng().random());
        }
        let Some(body) = &mut self.body else {
            return Ok(());
        };
        let [vx, vy, vtheta] = c.velocity;
        let dt = ctx.period_s();
        let Ok(_fell) = body.step(WalkVelocity { vx, vy, vtheta }, dt, ctx.rng());
        self.steps += 1;
        let (truth, odom, v) = (body.truth(), body.odometry(), body.velocity());
        self.truth.publish_with(|m| {
            m.position = Vec3::new(truth.x, truth.y, 0.0);
            m.orientation = Quat::from_yaw(truth.theta);
        })?;
        self.odometry.publish_with(|m| {
            m.position = Vec3::new(odom.x, odom.y, TORSO_HEIGHT);
            m.orientation = Quat::from_yaw(odom.theta);
            m.linear_velocity = Vec3::new(v.vx, v.vy, 0.0);
            m.angular_velocity = Vec3::new(0.0, 0.0, v.vtheta);
        })?;
        let c = &self.config;
        // The first tick sights, then every `landmark_every`-th.
        if !c.landmarks.is_empty() && (self.steps - 1).is_multiple_of(u64::from(c.landmark_every)) {
            self.sightings = LandmarkSightings::default();
            for o in c.camera.sight(truth, &c.landmarks, &mut self.camera_rng) {
                if !self.sightings.push(sighting_from_observation(&o)) {
                    break;
                }
            }
            let s = &self.sightings;
            self.landmarks.publish_with(|m| *m = *s)?;
            self.sightings_published += 1;
        }
        Ok(())
    }

    fn results(&self) -> Option<serde_json::Value> {
        let b = self.body.as_ref()?;
        let (t, o) = (b.truth(), b.odometry());
        Some(serde_json::json!({ "sim_robot": {
            "steps": self.steps,
            "walked_m": b.walked_m(),
            "final_truth": [t.x, t.y, t.theta],
            "final_odometry": [o.x, o.y, o.theta],
            "odometry_drift_m": (t.x - o.x).hypot(t.y - o.y),
            "landmark_frames": self.sightings_published,
        }}))
    }
}
