//! The headless come-to-me trainer: the real [`FuzzyEngine`](crate::fuzzy::FuzzyEngine)
//! over `manifests/come-to-me.fis.toml` and [`Fql`](crate::learning::Fql) with vector
//! actions `[vx, vtheta]`, learning over [`ComeToMeWorld`] episodes in either
//! [`Condition`], seeded. Demonstrations ([`expert_demonstrations`]) initialise q the
//! same way in both conditions; the criterion is [`CriterionTracker`]'s (90% over 20
//! consecutive episodes), on the training episodes themselves (exploration included),
//! as the bus run measures it.

use serde::{Deserialize, Serialize};

use super::criterion::{CriterionReport, CriterionTracker};
use super::episode::{ComeToMeTask, TaskConfig};
use super::learn_setup::{
    COME_TO_ME_FIS, ComeToMeLearner, DemoConfig, LearnError, apply_demonstrations,
    come_to_me_actions, expert_demonstrations,
};
use super::observation::Condition;
use super::outcome::EpisodeOutcome;
use super::runner::EpisodeRun;
use super::world::{ComeToMeWorld, WorldConfig};
use crate::learning::fql::{Exploration, FqlConfig, TraceKind};
use crate::learning::trainer::seeded_rng;

/// Everything the trainer needs besides the world, task and seed. The same for both
/// conditions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearnConfig {
    /// Episode budget.
    pub episodes: u64,
    /// FQL hyper-parameters.
    pub fql: FqlConfig,
    /// Demonstrations that initialise q.
    pub demonstrations: DemoConfig,
    /// Criterion window (episodes) and threshold.
    pub window: usize,
    /// Success rate the window must reach.
    pub threshold: f64,
    /// Window of the final success rate, episodes.
    pub final_window: usize,
}

/// The tuned FQL settings for come-to-me (both conditions).
pub fn come_to_me_fql() -> FqlConfig {
    FqlConfig {
        gamma: 0.99,
        beta: 0.05,
        lambda: 0.9,
        trace: TraceKind::Replacing,
        exploration: Exploration::EpsilonGreedy {
            epsilon: 0.1,
            decay: 0.99,
            min: 0.01,
        },
        initial_q: 0.0,
        trace_cutoff: 1e-3,
    }
}

impl Default for LearnConfig {
    fn default() -> Self {
        Self {
            episodes: 400,
            fql: come_to_me_fql(),
            demonstrations: DemoConfig::default(),
            window: 20,
            threshold: 0.9,
            final_window: 50,
        }
    }
}

/// One run's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnReport {
    /// `"context"` or `"no_context"`.
    pub condition: String,
    /// Run seed.
    pub seed: u64,
    /// The criterion summary (episodes to criterion under both criteria, final success
    /// rate, time to goal over optimal, falls, falls after the criterion).
    pub summary: CriterionReport,
    /// Success rate of the first `window` episodes (right after the demonstrations).
    pub first_window_success_rate: f64,
    /// Largest |q| seen at the end of any episode.
    pub max_abs_q: f64,
    /// Largest |q| after the demonstrations, before learning.
    pub max_abs_q_prior: f64,
    /// Demonstration pairs applied.
    pub demonstration_pairs: usize,
    /// Per episode: success (full criterion).
    pub successes: Vec<bool>,
}

/// Trains one learner for `cfg.episodes` episodes of the task seeded `seed` in
/// `condition`, from the come-to-me FIS, actions and demonstrations.
pub fn train(
    task: &TaskConfig,
    world: &WorldConfig,
    condition: Condition,
    seed: u64,
    cfg: &LearnConfig,
) -> Result<LearnReport, LearnError> {
    world.validate()?;
    let task_cfg = TaskConfig { seed, ..*task };
    let come = ComeToMeTask::new(task_cfg, world)?;
    let mut w = ComeToMeWorld::new(*world, &come.episode(0)?)?;
    let actions = come_to_me_actions(&w.limits());
    let mut learner = ComeToMeLearner::new(COME_TO_ME_FIS, &actions, cfg.fql.clone())?;
    let demos = expert_demonstrations(task, world, seed, &cfg.demonstrations)?;
    apply_demonstrations(learner.fql_mut(), &demos, cfg.demonstrations.bonus)?;
    let max_abs_q_prior = learner.max_abs_q();
    let mut rng = seeded_rng(seed);
    let mut tracker = CriterionTracker::new(cfg.window, cfg.threshold, cfg.final_window);
    let mut max_abs_q = max_abs_q_prior;
    for e in 0..cfg.episodes {
        w.reset(&come.episode(e)?);
        let outcome = run_learning_episode(&mut learner, &mut w, &come, condition, &mut rng)?;
        max_abs_q = max_abs_q.max(learner.max_abs_q());
        if !max_abs_q.is_finite() {
            return Err(LearnError::Config(format!(
                "q diverged in episode {e} (max |q| not finite); lower fql.beta"
            )));
        }
        tracker.push(outcome);
    }
    let outcomes = tracker.outcomes();
    let first = &outcomes[..cfg.window.min(outcomes.len())];
    Ok(LearnReport {
        condition: condition.name().to_string(),
        seed,
        summary: tracker.report(),
        first_window_success_rate: first.iter().filter(|o| o.success()).count() as f64
            / first.len().max(1) as f64,
        max_abs_q,
        max_abs_q_prior,
        demonstration_pairs: demos.len(),
        successes: outcomes.iter().map(EpisodeOutcome::success).collect(),
    })
}

/// One learning episode of the episode `world` was last reset to.
pub fn run_learning_episode(
    learner: &mut ComeToMeLearner,
    world: &mut ComeToMeWorld,
    task: &ComeToMeTask,
    condition: Condition,
    rng: &mut impl rand::Rng,
) -> Result<EpisodeOutcome, LearnError> {
    let mut run = EpisodeRun::begin(world, task, condition);
    let mut cmd = learner.begin(&run.observation(), rng)?;
    loop {
        let t = run.step(cmd);
        match learner.step(t.reward, &t.observation, t.outcome.is_some(), rng)? {
            Some(next) => cmd = next,
            None => {
                return t.outcome.ok_or_else(|| {
                    LearnError::Config("the learner ended an episode the task did not".into())
                });
            }
        }
    }
}
