//! `fusion.pose` ([`PoseFusionActor`]) on the bus: reads `odometry` (Odometry),
//! `robot_observed` (Pose, Kinect frame), `skeleton` (Skeleton) and `landmarks`
//! (LandmarkSightings from the robot's own camera: EKF-SLAM, see
//! [`ambit_fusion::landmarks`]); publishes `robot` (Pose, map frame, with covariance) and
//! `human` (HumanState) every tick. An optional `episode` (TaskEpisode) START restarts
//! the filter and the human locator from the configuration (a task carried the robot to
//! a new start pose); `results.fusion` counts over the whole run, `last_episode` over
//! the current filter life.
//!
//! Inputs that fail validation are refused, counted in `results.fusion.bad_inputs`
//! and logged once each kind; they never reach the filter. Messages become fusion's
//! own inputs, and its estimates messages, through [`super::convert`].

use super::convert::{
    bodies_from_skeleton, human_state_from_estimate, observation_from_pose,
    observation_from_sighting, pose2_from_odometry, write_map_pose,
};
use ambit_fusion::human_estimate::HumanEstimate;
use ambit_fusion::human_locator::HumanLocator;
use ambit_fusion::pose_fusion::{FusionStats, PoseFusion, PoseFusionConfig};
use ambit_perception::body_frame::BodyFrame;
use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{
    Frame, HumanState, LandmarkSightings, Odometry, Pose, Skeleton, TaskEpisode, Validate,
};
use serde::Deserialize;

/// Config of `fusion.pose`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseFusionActorConfig {
    /// The EKF (start pose, noise, camera extrinsics, gate).
    pub filter: PoseFusionConfig,
    /// Kinect joint noise, m (for the human's covariance).
    #[serde(default = "default_joint_sigma")]
    pub joint_sigma: f64,
    /// Noise multiplier of inferred joints.
    #[serde(default = "default_inferred")]
    pub inferred_factor: f64,
}

fn default_joint_sigma() -> f64 {
    0.01
}
fn default_inferred() -> f64 {
    3.0
}

/// `fusion.pose`: robot and human in the map frame.
pub struct PoseFusionActor {
    config: PoseFusionActorConfig,
    episode: Sub<TaskEpisode>,
    restarts: u64,
    /// Counters of the filter lives before the current one (episodes restart it).
    earlier: FusionStats,
    filter: PoseFusion,
    locator: HumanLocator,
    odometry: Sub<Odometry>,
    robot_observed: Sub<Pose>,
    skeleton: Sub<Skeleton>,
    landmarks: Sub<LandmarkSightings>,
    robot: Pub<Pose>,
    human: Pub<HumanState>,
    human_estimate: HumanEstimate,
    bodies: Box<BodyFrame>,
    bad_odometry: u64,
    bad_observations: u64,
    bad_landmarks: u64,
}

impl Actor for PoseFusionActor {
    const KIND: &'static str = "fusion.pose";
    type Config = PoseFusionActorConfig;

    fn new(c: PoseFusionActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        if !(c.joint_sigma.is_finite() && c.joint_sigma > 0.0) {
            return Err(ActorError::Config(format!(
                "joint_sigma = {}: give the Kinect joint noise in m, > 0",
                c.joint_sigma
            )));
        }
        let filter = PoseFusion::new(&c.filter);
        let locator =
            HumanLocator::new(*filter.map_from_camera(), c.joint_sigma, c.inferred_factor);
        let mut robot = ports.publish("robot")?;
        robot.set_frame(Frame::Map);
        let mut human = ports.publish("human")?;
        human.set_frame(Frame::Map);
        Ok(Self {
            episode: ports.subscribe("episode")?,
            restarts: 0,
            earlier: FusionStats::default(),
            config: c,
            filter,
            locator,
            odometry: ports.subscribe("odometry")?,
            robot_observed: ports.subscribe("robot_observed")?,
            skeleton: ports.subscribe("skeleton")?,
            landmarks: ports.subscribe("landmarks")?,
            robot,
            human,
            human_estimate: HumanEstimate::default(),
            bodies: Box::default(),
            bad_odometry: 0,
            bad_observations: 0,
            bad_landmarks: 0,
        })
    }

    fn tick(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        let mut restart = false;
        self.episode.drain(|e| restart |= e.is_start())?;
        if restart {
            let c = &self.config;
            // The filter restarts with the episode; its counters carry into the run's.
            self.earlier += self.filter.stats();
            self.filter = PoseFusion::new(&c.filter);
            self.locator = HumanLocator::new(
                *self.filter.map_from_camera(),
                c.joint_sigma,
                c.inferred_factor,
            );
            self.human_estimate = HumanEstimate::default();
            self.restarts += 1;
        }
        let (filter, bad) = (&mut self.filter, &mut self.bad_odometry);
        self.odometry.drain(|o| {
            let predicted = pose2_from_odometry(o)
                .map_err(|e| e.to_string())
                .and_then(|p| filter.predict_odometry(p).map_err(|e| e.to_string()));
            if let Err(e) = predicted {
                if *bad == 0 {
                    tracing::warn!("fusion.pose: refusing odometry: {e}");
                }
                *bad += 1;
            }
        })?;
        let bad = &mut self.bad_observations;
        self.robot_observed.drain(|p| {
            let fused = observation_from_pose(p)
                .map_err(|e| e.to_string())
                .and_then(|o| filter.update_camera(&o).map_err(|e| e.to_string()));
            if let Err(e) = fused {
                if *bad == 0 {
                    tracing::warn!("fusion.pose: refusing a camera observation: {e}");
                }
                *bad += 1;
            }
        })?;
        let bad = &mut self.bad_landmarks;
        self.landmarks.drain(|m| {
            let refused = m.validate().map_err(|e| e.to_string()).and_then(|()| {
                m.active().iter().try_for_each(|s| {
                    filter
                        .update_landmark(&observation_from_sighting(s))
                        .map(drop)
                        .map_err(|e| e.to_string())
                })
            });
            if let Err(e) = refused {
                if *bad == 0 {
                    tracing::warn!("fusion.pose: refusing landmark sightings: {e}");
                }
                *bad += 1;
            }
        })?;
        let x = self.filter.state();
        if let Some(s) = self.skeleton.latest()? {
            bodies_from_skeleton(s, &mut self.bodies);
            self.locator
                .locate(&self.bodies, &x, &mut self.human_estimate);
        }
        let filter = &self.filter;
        self.robot.publish_with(|m| write_map_pose(filter, m))?;
        let h = &self.human_estimate;
        self.human.publish_with(|m| human_state_from_estimate(h, m))
    }

    fn results(&self) -> Option<serde_json::Value> {
        let episode = self.filter.stats();
        let mut run = self.earlier;
        run += episode;
        let x = self.filter.state();
        let bad = (self.bad_odometry, self.bad_observations, self.bad_landmarks);
        Some(serde_json::json!({ "fusion": {
            "predictions": run.predictions, "accepted": run.accepted, "gated": run.rejected,
            "reinitialised": run.reinitialised, "episode_restarts": self.restarts,
            "bad_inputs": { "odometry": bad.0, "observations": bad.1, "landmarks": bad.2 },
            "landmarks": { "mapped": run.landmarks_mapped, "in_map": self.filter.landmark_count(),
                           "updates": run.landmark_updates, "gated": run.landmark_rejected },
            "last_episode": episode,
            "final_pose": [x.x, x.y, x.z],
        }}))
    }
}
