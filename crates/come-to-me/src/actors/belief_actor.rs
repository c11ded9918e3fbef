//! `task.human_belief` ([`HumanBeliefActor`]): what the robot KNOWS of the human, the
//! learner's input, in one of two conditions.
//!
//! - `context`: the head camera while it sees the human, else the pose fusion's
//!   `robot` (Pose, map) and `human` (HumanState, map) through [`ContextBelief`]
//!   ([`Observation::own_else_context`]);
//! - `no_context`: from the head camera's `camera` (HumanState, robot frame, `visible`
//!   0/1) and memory through `odometry` (Odometry) with [`OwnCameraTracker`].
//!
//! Publishes `belief` (HumanState, robot frame): `distance` m, `bearing` rad, `visible`
//! = [`Visibility::index`](crate::observation::Visibility::index) (0 visible, 1 never
//! seen, 2 lost left, 3 lost right), and `position` the human in the robot frame. An `episode` START (TaskEpisode) forgets
//! everything: episode time restarts at 0.

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{Frame, HumanState, Odometry, Pose, TaskEpisode, Vec3};
use serde::Deserialize;

use crate::belief::ContextBelief;
use crate::head_camera::Sighting;
use crate::observation::{Condition, Observation, OwnCameraTracker};
use ambit_geom::Pose2;

fn default_fresh() -> f64 {
    0.25
}
fn default_localised() -> f64 {
    0.25
}

/// Config of `task.human_belief`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumanBeliefConfig {
    /// `"context"` or `"no_context"`.
    pub condition: Condition,
    /// Context: how long a fused sighting stays "visible", s (0.25, as the headless
    /// world's `context_fresh_s`).
    #[serde(default = "default_fresh")]
    pub fresh_s: f64,
    /// Context: the fused robot pose counts as localised when its position SD is at
    /// most this, m.
    #[serde(default = "default_localised")]
    pub localised_sd_m: f64,
}

/// The `task.human_belief` actor.
pub struct HumanBeliefActor {
    condition: Condition,
    context: ContextBelief,
    own: OwnCameraTracker,
    episode: Sub<TaskEpisode>,
    robot: Sub<Pose>,
    human: Sub<HumanState>,
    camera: Sub<HumanState>,
    odometry: Sub<Odometry>,
    belief: Pub<HumanState>,
    episode_start_ns: u64,
    counts: [u64; 4],
    resets: u64,
}

impl Actor for HumanBeliefActor {
    const KIND: &'static str = "task.human_belief";
    type Config = HumanBeliefConfig;

    fn new(c: HumanBeliefConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        if !(c.fresh_s.is_finite() && (0.0..=5.0).contains(&c.fresh_s)) {
            return Err(ActorError::Config(format!(
                "task.human_belief: fresh_s = {} must be within [0, 5] s",
                c.fresh_s
            )));
        }
        if !(c.localised_sd_m.is_finite() && c.localised_sd_m > 0.0) {
            return Err(ActorError::Config(format!(
                "task.human_belief: localised_sd_m = {} must be > 0 m",
                c.localised_sd_m
            )));
        }
        let mut belief = ports.publish("belief")?;
        belief.set_frame(Frame::Robot);
        Ok(Self {
            condition: c.condition,
            context: ContextBelief::new(c.fresh_s, c.localised_sd_m),
            own: OwnCameraTracker::default(),
            episode: ports.subscribe("episode")?,
            robot: ports.subscribe("robot")?,
            human: ports.subscribe("human")?,
            camera: ports.subscribe("camera")?,
            odometry: ports.subscribe("odometry")?,
            belief,
            episode_start_ns: 0,
            counts: [0; 4],
            resets: 0,
        })
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let mut restart = false;
        self.episode.drain(|e| restart |= e.is_start())?;
        if restart {
            self.context.reset();
            self.own.reset();
            self.episode_start_ns = ctx.now_ns();
            self.resets += 1;
        }
        let t = ctx.now_ns().saturating_sub(self.episode_start_ns) as f64 * 1e-9;
        // The own camera with memory through odometry: the no-context belief, and the
        // context belief while the robot sees the human itself.
        let own = match self.odometry.latest()?.copied() {
            Some(odo) => {
                let sighting = self
                    .camera
                    .latest()?
                    .filter(|c| c.visible == 1 && c.distance.is_finite() && c.bearing.is_finite())
                    .map(|c| Sighting {
                        distance: c.distance,
                        bearing: c.bearing,
                    });
                let pose = Pose2::new(odo.position.x, odo.position.y, odo.orientation.yaw());
                Some(self.own.update(t, sighting, pose))
            }
            None => None,
        };
        let obs = match self.condition {
            Condition::Context => {
                let robot = self.robot.latest()?.map(|p| {
                    let sd = (0.5 * (p.cov(0, 0) + p.cov(1, 1))).max(0.0).sqrt();
                    (
                        Pose2::new(p.position.x, p.position.y, p.orientation.yaw()),
                        sd,
                    )
                });
                let human = self
                    .human
                    .latest()?
                    .filter(|h| h.visible == 1)
                    .map(|h| [h.position.x, h.position.y]);
                let context = self.context.update(t, robot, human);
                match own {
                    Some(own) => Observation::own_else_context(own, context),
                    None => context,
                }
            }
            Condition::NoContext => match own {
                Some(own) => own,
                None => Observation::never_seen(t),
            },
        };
        self.publish(obs)
    }

    fn results(&self) -> Option<serde_json::Value> {
        let [v, n, l, r] = self.counts;
        Some(serde_json::json!({ "human_belief": {
            "condition": self.condition.name(),
            "ticks": { "visible": v, "never_seen": n, "lost_left": l, "lost_right": r },
            "episode_resets": self.resets,
        }}))
    }
}

impl HumanBeliefActor {
    fn publish(&mut self, o: Observation) -> Result<(), ActorError> {
        let i = o.visibility.index();
        self.counts[i] += 1;
        self.belief.publish_with(|m| {
            let (s, c) = o.bearing.sin_cos();
            m.position = Vec3::new(o.distance * c, o.distance * s, 0.0);
            m.distance = o.distance;
            m.bearing = o.bearing;
            m.visible = i as u32;
        })
    }
}
