//! The headless come-to-me trainer: the real [`FuzzyEngine`](ambit_fuzzy::FuzzyEngine)
//! over `manifests/fis/come-to-me.fis.toml` and [`Fql`](ambit_learn::Fql) with vector
//! actions `[vx, vtheta]`, learning over [`ComeToMeWorld`] episodes in either
//! [`Condition`], seeded. Demonstrations ([`expert_demonstrations`]) initialise q the
//! same way in both conditions; the criterion is [`CriterionTracker`]'s (90% over 20
//! consecutive episodes), on the training episodes themselves (exploration included),
//! as the bus run measures it.

use serde::{Deserialize, Serialize};

use super::criterion::{CriterionReport, CriterionTracker};
use super::demonstrations::{DemoConfig, apply_demonstrations, expert_demonstrations};
use super::episode::{ComeToMeTask, TaskConfig};
use super::gait::WalkVelocity;
use super::learn_setup::{COME_TO_ME_FIS, ComeToMeLearner, LearnError, come_to_me_actions};
use super::observation::Condition;
use super::outcome::EpisodeOutcome;
use super::runner::EpisodeRun;
use super::world::{ComeToMeWorld, WorldConfig};
use ambit_learn::fql::{Exploration, FqlConfig, TraceKind};
use ambit_learn::trainer::seeded_rng;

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
    /// World steps (20 ms) per learner decision: the command is held and the rewards
    /// summed in between (the bus: fuzzy.engine and learning.fql at 50 / this Hz).
    pub decision_steps: u32,
}

/// The tuned FQL settings for come-to-me (both conditions).
///
/// `gamma` 0.99 per 0.2 s decision (was 0.98): the in-time bonus arrives 10-40 s after
/// the decisions that earn it, discounted by 0.98^100 = 0.13 at 20 s but 0.37 at 0.99
/// (bus, facing 3 /rad, seeds 1, 4, 6, 10, context: final success 0.87 -> 0.91 mean,
/// 1.30x -> 1.28x optimal; 0.995 was worse, 0.85). `epsilon` 0.05 (was 0.1) and
/// `lambda` 0.95 (was 0.9), with the 0.25 / 0.35 m, +-0.6 rad grid (bus, context, means
/// of seeds 1-10: final success 0.90 -> 0.93, 1.26x -> 1.25x; epsilon alone 0.92, lambda
/// alone 0.91, beta 0.05 unstable mid-run).
pub fn come_to_me_fql() -> FqlConfig {
    FqlConfig {
        gamma: 0.99,
        beta: 0.03,
        lambda: 0.95,
        trace: TraceKind::Replacing,
        exploration: Exploration::EpsilonGreedy {
            epsilon: 0.05,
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
            decision_steps: 10,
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
        let outcome = run_learning_episode(
            &mut learner,
            &mut w,
            &come,
            condition,
            cfg.decision_steps,
            &mut rng,
        )?;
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

/// Rate limit of the walk command sent to the body: each step moves `[vx, vtheta]` at
/// most `max_delta` toward the learner's command (the body's acceleration limits times
/// the step), so a switch between candidate actions, e.g. an exploratory turn the other
/// way, is a ramp and not a step the walk cannot absorb (the fall predicate).
#[derive(Debug, Clone, Copy)]
pub struct CommandSlew {
    max_delta: [f64; 2],
    last: [f64; 2],
}

impl CommandSlew {
    /// Starts at rest; `max_delta` = `[m/s, rad/s]` per step.
    pub fn new(max_delta: [f64; 2]) -> Self {
        Self {
            max_delta,
            last: [0.0; 2],
        }
    }

    /// The command to send this step.
    pub fn apply(&mut self, want: WalkVelocity) -> WalkVelocity {
        for (k, w) in [want.vx, want.vtheta].into_iter().enumerate() {
            let d = self.max_delta[k];
            self.last[k] += (w - self.last[k]).clamp(-d, d);
        }
        WalkVelocity::new(self.last[0], 0.0, self.last[1])
    }
}

/// One learning episode of the episode `world` was last reset to, one decision every
/// `decision_steps` world steps (rewards summed in between).
pub fn run_learning_episode(
    learner: &mut ComeToMeLearner,
    world: &mut ComeToMeWorld,
    task: &ComeToMeTask,
    condition: Condition,
    decision_steps: u32,
    rng: &mut impl rand::Rng,
) -> Result<EpisodeOutcome, LearnError> {
    let accel = world.accel_limits();
    let dt = world.config().dt_s;
    let mut slew = CommandSlew::new([accel[0] * dt, accel[2] * dt]);
    let mut run = EpisodeRun::begin(world, task, condition);
    let mut cmd = learner.begin(&run.observation(), rng)?;
    loop {
        let mut reward = 0.0;
        let mut t = run.step(slew.apply(cmd));
        reward += t.reward;
        for _ in 1..decision_steps.max(1) {
            if t.outcome.is_some() {
                break;
            }
            t = run.step(slew.apply(cmd));
            reward += t.reward;
        }
        match learner.step(reward, &t.observation, t.outcome.is_some(), rng)? {
            Some(next) => cmd = next,
            None => {
                return t.outcome.ok_or_else(|| {
                    LearnError::Config("the learner ended an episode the task did not".into())
                });
            }
        }
    }
}
