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

use super::expert::{ExpertConfig, ExpertPolicy};
use super::observation::{Observation, Visibility};
use super::world::WorldConfig;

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
    dt_s: f64,
    episode: Sub<TaskEpisode>,
    belief: Sub<HumanState>,
    command: Pub<WalkCommand>,
    last: Option<HumanState>,
    time_s: f64,
    seen_at_s: Option<f64>,
    refused: u64,
}

fn visibility(index: u32) -> Option<Visibility> {
    [
        Visibility::Visible,
        Visibility::NeverSeen,
        Visibility::LostLeft,
        Visibility::LostRight,
    ]
    .into_iter()
    .find(|v| v.index() == index as usize)
}

impl Actor for ExpertActor {
    const KIND: &'static str = "task.expert";
    type Config = ExpertActorConfig;

    fn new(c: ExpertActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        c.world
            .validate()
            .map_err(|e| ActorError::Config(format!("task.expert: world: {e}")))?;
        let limits = c.world.gait.velocity_limits();
        let t = c.world.body.accel_time_s;
        let accel = [limits.vx_max / t, limits.vy_max / t, limits.vtheta_max / t];
        Ok(Self {
            policy: ExpertPolicy::new(c.expert, limits, accel, c.world.dt_s),
            dt_s: c.world.dt_s,
            episode: ports.subscribe("episode")?,
            belief: ports.subscribe("belief")?,
            command: ports.publish("command")?,
            last: None,
            time_s: 0.0,
            seen_at_s: None,
            refused: 0,
        })
    }

    fn tick(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        let mut restart = false;
        self.episode.drain(|e| restart |= e.is_start())?;
        if restart {
            self.policy.reset();
            self.last = None;
            self.time_s = 0.0;
            self.seen_at_s = None;
        }
        if let Some(b) = self.belief.latest()? {
            match visibility(b.visible) {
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
            None => Observation::never_seen(self.time_s),
            Some(b) => {
                let v = visibility(b.visible).unwrap_or(Visibility::NeverSeen);
                if v == Visibility::Visible {
                    self.seen_at_s = Some(self.time_s);
                }
                Observation {
                    distance: b.distance,
                    bearing: b.bearing,
                    visibility: v,
                    since_seen_s: self.seen_at_s.map_or(self.time_s, |t| self.time_s - t),
                    time_s: self.time_s,
                }
            }
        };
        let a = self.policy.act(&obs);
        self.time_s += self.dt_s;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn belief_visibility_indices_round_trip_and_others_are_refused() {
        for v in [
            Visibility::Visible,
            Visibility::NeverSeen,
            Visibility::LostLeft,
            Visibility::LostRight,
        ] {
            assert_eq!(visibility(v.index() as u32), Some(v));
        }
        assert_eq!(visibility(4), None);
    }
}
