//! `fusion.sim_robot` ([`SimRobotActor`]): a simulated NAO walking a fixed velocity
//! command (a circle, a straight line) with the task family's body model
//! ([`crate::task::body::SimBody`]: gait and acceleration limits, foot slip, drifting
//! odometry). It is the robot side of graphs that exercise perception and fusion
//! without the learner, e.g. `manifests/context-demo.toml`.
//!
//! Publishes `truth` (Pose, map frame: where the robot really is, for the simulated
//! Kinect to observe and for scoring) and `odometry` (Odometry, odom frame: what the
//! robot believes it walked; the odom frame is the true start pose, so drift is
//! `truth - odometry`).

use crate::task::body::{BodyConfig, SimBody};
use crate::task::gait::{GaitLimits, WalkVelocity};
use crate::task::geometry::Pose2;
use ambit_runtime::{Actor, ActorError, Context, Ports, Pub};
use ambit_schemas::{Frame, Odometry, Pose, Quat, Vec3};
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
}

/// `fusion.sim_robot`: truth and drifting odometry of a walking NAO.
pub struct SimRobotActor {
    config: SimRobotConfig,
    body: Option<SimBody>,
    truth: Pub<Pose>,
    odometry: Pub<Odometry>,
    steps: u64,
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
        let mut truth = ports.publish("truth")?;
        truth.set_frame(Frame::Map);
        let mut odometry = ports.publish("odometry")?;
        odometry.set_frame(Frame::Odom);
        Ok(Self {
            config,
            body: None,
            truth,
            odometry,
            steps: 0,
        })
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let c = &self.config;
        let body = match &mut self.body {
            Some(b) => b,
            // Built on the first tick: its slip biases are drawn from the run's seed.
            None => self.body.insert(SimBody::new(
                GaitLimits::default().velocity_limits(),
                c.body,
                Pose2::new(c.start[0], c.start[1], c.start[2]),
                ctx.rng(),
            )),
        };
        let [vx, vy, vtheta] = c.velocity;
        let dt = ctx.period_s();
        body.step(WalkVelocity { vx, vy, vtheta }, dt, ctx.rng());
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
        })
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
        }}))
    }
}
