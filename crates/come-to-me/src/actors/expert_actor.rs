//! `task.expert` ([`ExpertActor`]): the hand-written come-to-me expert
//! ([`ExpertPolicy`]) in the learner's place on the bus, a baseline for what the belief
//! and the walk allow: it reads the same `belief` (HumanState, robot frame, `visible` =
//! [`Visibility::index`]) the FIS reads and publishes `command` (WalkCommand) as
//! `learning.fql` does. An `episode` START (TaskEpisode) resets it.
//!
//! The belief carries no "time since seen", so the actor counts it itself: the time
//! since the last tick whose belief was `Visible` (the expert coasts on a lost estimate
//! for `coast_s`, then searches).

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{HumanState, TaskEpisode, WalkCommand};
use serde::Deserialize;

use crate::expert::{ExpertConfig, ExpertPolicy};
use crate::observation::{Observation, Visibility};
use crate::world::WorldConfig;

/// Config of `task.expert`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpertActorConfig {
    /// The expert's settings (default: [`ExpertConfig::default`], tuned for the
    /// kinematic body; the LIPM walk wants `yaw_gain = 0.5, stop_distance_m = 0.3`).
    #[serde(default)]
    pub expert: ExpertConfig,
    /// The world whose gait and acceleration limits bound the commands (default: the
    /// default world, as the task's).
    #[serde(default)]
    pub world: WorldConfig,
}

/// The `task.expert` actor.
pub struct ExpertActor {
    policy: ExpertPolicy,
    episode: Sub<TaskEpisode>,
    belief: Sub<HumanState>,
    command: Pub<WalkCommand>,
    last: Option<HumanState>,
    episode_start_ns: u64,
    seen_at_s: Option<f64>,
    refused: u64,
}

impl Actor for ExpertActor {
    const KIND: &'static str = "task.expert";
    type Config = ExpertActorConfig;

    fn new(c: ExpertActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        c.world
            .validate()
            .map_err(|e| ActorError::Config(format!("task.expert: world: {e}")))?;
        let limits = c.world.gait.velocity_limits();
        let accel = c.world.body.accel_limits(limits);
        Ok(Self {
            policy: ExpertPolicy::new(c.expert, limits, accel, c.world.dt_s),
            episode: ports.subscribe("episode")?,
            belief: ports.subscribe("belief")?,
            command: ports.publish("command")?,
            last: None,
            episode_start_ns: 0,
            seen_at_s: None,
            refused: 0,
        })
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let mut restart = false;
        self.episode.drain(|e| restart |= e.is_start())?;
        if restart {
            self.policy.reset();
            self.last = None;
            self.episode_start_ns = ctx.now_ns();
            self.seen_at_s = None;
        }
        // Episode time from the run's clock, as task.human_belief counts it.
        let t = ctx.now_ns().saturating_sub(self.episode_start_ns) as f64 * 1e-9;
        if let Some(b) = self.belief.latest()? {
            match Visibility::from_index(b.visible) {
                Some(_) if b.distance.is_finite() && b.bearing.is_finite() => self.last = Some(*b),
                _ => {
                    if self.refused == 0 {
                        tracing::warn!(
                            visible = b.visible,
                            distance = b.distance,
                            bearing = b.bearing,
                            "task.expert: refusing a belief (visible must be 0-3, distance and bearing finite); keeping the last good one"
                        );
                    }
                    self.refused += 1;
                }
            }
        }
        let obs = match self.last {
            None => Observation::never_seen(t),
            Some(b) => {
                let v = Visibility::from_index(b.visible).unwrap_or(Visibility::NeverSeen);
                if v == Visibility::Visible {
                    self.seen_at_s = Some(t);
                }
                Observation {
                    distance: b.distance,
                    bearing: b.bearing,
                    visibility: v,
                    since_seen_s: self.seen_at_s.map_or(t, |seen| t - seen),
                    time_s: t,
                }
            }
        };
        let a = self.policy.act(&obs);
        self.command.publish_with(|m| {
            m.vx = a.vx;
            m.vy = a.vy;
            m.vtheta = a.vtheta;
        })
    }

    fn results(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "expert": { "refused_beliefs": self.refused } }))
    }
}
