//! `task.fql`: the generic learner ([`FqlActor`]) with q initialised from the expert's
//! demonstrations, walked before the first tick in the same world the learner faces.
//!
//! The demonstration episodes are drawn from the seed the learner hands over (its own
//! seeded rng), so both conditions' manifests (same seed, same actor name) get the same
//! prior, and the headless trainer's `learn_setup` gets the same pairs for that seed.

use ambit_actors::fql::{CommandAxis, FqlActor, FqlPrior};
use ambit_actors::walk::WalkActorConfig;
use ambit_learn::Fql;
use ambit_walk::WalkConfig;
use serde::Deserialize;

use crate::demonstrations::{
    DemoConfig, LeggedDemoConfig, apply_demonstrations, expert_demonstrations,
    legged_expert_demonstrations,
};
use crate::{ExpertConfig, TaskConfig, WorldConfig};

/// The come-to-me learner on the bus: `task.fql`.
pub type ComeToMeLearner = FqlActor<ExpertPrior>;

/// Demonstrations that initialise q before learning: the come-to-me expert's episodes
/// (see [`expert_demonstrations`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpertPrior {
    /// Expert episodes per observation source (own camera, then context).
    pub episodes: u64,
    /// Largest q raise per rule (the share of the rule's demonstrated weight).
    pub bonus: f64,
    /// The task the demonstrations are drawn from (default: the default task).
    #[serde(default)]
    pub task: TaskConfig,
    /// The world they are walked in (default: the default world).
    #[serde(default)]
    pub world: WorldConfig,
    /// Walk them on the legged body (the LIPM walk of the bus) with this expert and walk;
    /// absent: on the headless kinematic body with the default expert.
    #[serde(default)]
    pub legged: Option<PriorLegged>,
}

/// The legged body's demonstrations: the expert's settings and the walk's, which should
/// be those of the manifest's `walk.lipm` (the crate's manifest tests check it).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PriorLegged {
    /// The expert's settings (fields default as `ExpertConfig::default`, which is
    /// tuned for the kinematic body).
    #[serde(default)]
    pub expert: ExpertConfig,
    /// walk.lipm's config table (its `step_frequency` absent: full frequency, 1).
    #[serde(default)]
    pub walk: WalkActorConfig,
}

impl PriorLegged {
    fn demo_config(&self) -> LeggedDemoConfig {
        let w = &self.walk;
        LeggedDemoConfig {
            expert: self.expert,
            walk: WalkConfig {
                gait: w.gait,
                preview: w.preview,
                timing: w.timing,
            },
            step_frequency: w.step_frequency.unwrap_or(1.0),
        }
    }
}

impl FqlPrior for ExpertPrior {
    const KIND: &'static str = "task.fql";

    fn check(&self, axes: &[CommandAxis], fql: &Fql) -> Result<(), String> {
        if !(self.bonus.is_finite() && self.bonus >= 0.0) || self.episodes > 10_000 {
            return Err(format!(
                "bonus = {} must be finite and >= 0, episodes = {} at most 10000",
                self.bonus, self.episodes
            ));
        }
        self.task.validate().map_err(|e| format!("task: {e}"))?;
        self.world.validate().map_err(|e| format!("world: {e}"))?;
        if axes != [CommandAxis::Vx, CommandAxis::Vtheta] || fql.n_rules() != 112 {
            return Err(format!(
                "the come-to-me demonstrations need axes = [\"vx\", \"vtheta\"] and the come-to-me partition (112 rules), got axes {axes:?} and {} rules",
                fql.n_rules()
            ));
        }
        Ok(())
    }

    fn initialise(&self, fql: &mut Fql, seed: u64) -> Result<usize, String> {
        let demo = DemoConfig {
            episodes: self.episodes,
            bonus: self.bonus,
            seed_offset: 0,
        };
        let pairs = match &self.legged {
            None => expert_demonstrations(&self.task, &self.world, seed, &demo),
            Some(l) => {
                legged_expert_demonstrations(&self.task, &self.world, seed, &demo, &l.demo_config())
            }
        }
        .map_err(|e| e.to_string())?;
        apply_demonstrations(fql, &pairs, self.bonus).map_err(|e| e.to_string())?;
        Ok(pairs.len())
    }
}
