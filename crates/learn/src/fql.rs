//! Fuzzy Q-Learning with eligibility traces, FQL(lambda) (Glorennec & Jouffe 1997;
//! Jouffe 1998), exactly as the papers write it:
//!
//! - `phi_i = alpha_i / sum(alpha)` from a [`FuzzyPartition`] (or any [`Firing`]);
//! - per rule, pick `U_i` among its `m` candidate actions (epsilon-greedy, or Jouffe's
//!   directed exploration `argmax_j q[i,j] + theta / exp(n[i,j]) + s_f * noise`);
//! - continuous action `a(x) = sum_i phi_i a[i,U_i]`, per dimension when the candidate
//!   actions are d-dimensional vectors (e.g. `[vx, vtheta]`), and for discrete
//!   environments a vote `argmax_k sum_i phi_i [U_i = k]` (ties to the lowest index);
//! - `Q(x,a) = sum_i phi_i q[i,U_i]`, `V(x) = sum_i phi_i max_j q[i,j]`;
//! - `delta = r + gamma V(x') - Q(x,a)` (`V = 0` past a terminal state);
//! - traces `e = gamma lambda e + phi_i [j = U_i]` (accumulating) or replacing, and
//!   `q += beta delta e`, touching only rules whose trace is nonzero.
//!
//! The hot path (`step`) allocates nothing: every buffer is sized at construction.
//!
//! Here: the learner, its set-up and read-outs; `fql/choose.rs`: the action choice
//! (greedy, epsilon-greedy, directed); `fql/update.rs`: episodes, the TD update, traces.

use thiserror::Error;

pub use super::fql_config::{Exploration, FqlConfig, TraceKind};
use super::partition::{Firing, FuzzyPartition, PartitionError};

mod choose;
mod update;

/// Bad FQL set-up or use.
#[derive(Debug, Error, PartialEq)]
pub enum FqlError {
    /// A hyper-parameter is out of range.
    #[error("FQL config: {0}")]
    Config(String),
    /// The partition refused an input.
    #[error(transparent)]
    Partition(#[from] PartitionError),
    /// `step` without `begin`.
    #[error("FQL: step called outside an episode; call begin(x) first")]
    NoEpisode,
    /// An index outside the rule base or action set.
    #[error("FQL: {0}")]
    Index(String),
}

/// The action FQL proposes at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FqlAction {
    /// Continuous global action `sum_i phi_i a[i,U_i]` (units of the action values); for
    /// vector actions its first dimension (all of it: [`Fql::action_vector`]).
    pub value: f64,
    /// Weighted vote `argmax_k sum_i phi_i [U_i = k]`, for discrete environments.
    pub index: usize,
}

/// What one learning step produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FqlStep {
    /// TD error delta of the transition just learnt.
    pub delta: f64,
    /// The next action, unless the episode ended.
    pub action: Option<FqlAction>,
}

/// How a transition ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition {
    /// The episode goes on from `x'`.
    Continue,
    /// `x'` is terminal: `V(x') = 0`, episode over.
    Terminated,
    /// Cut off by a time limit: bootstrap from `V(x')`, episode over.
    Truncated,
}

/// An FQL(lambda) learner over a fuzzy partition with `m` candidate actions per rule.
#[derive(Debug, Clone)]
pub struct Fql {
    pub(super) config: FqlConfig,
    pub(super) partition: FuzzyPartition,
    pub(super) n_rules: usize,
    pub(super) m: usize,
    /// Dimensions of one candidate action (1: scalar).
    pub(super) dims: usize,
    /// Candidate action values, `[rule][j][dim]`.
    pub(super) actions: Vec<f64>,
    /// The global action of the last choice, one value per dimension.
    global: Vec<f64>,
    pub(super) q: Vec<f64>,
    pub(super) visits: Vec<f64>,
    pub(super) epsilon: f64,
    pub(super) episodes: u64,
    e: Vec<f64>,
    active: Vec<usize>,
    in_active: Vec<bool>,
    cur: Firing,
    next: Firing,
    chosen: Vec<usize>,
    votes: Vec<f64>,
    q_sa: f64,
    in_episode: bool,
}

impl Fql {
    /// A learner whose every rule has the same candidate actions `action_values`.
    pub fn new(
        partition: FuzzyPartition,
        action_values: &[f64],
        config: FqlConfig,
    ) -> Result<Self, FqlError> {
        let n = partition.n_rules();
        let per_rule: Vec<f64> = (0..n).flat_map(|_| action_values.iter().copied()).collect();
        Self::with_rule_actions(partition, action_values.len(), per_rule, config)
    }

    /// A learner with per-rule candidate actions, row-major `[rule][j]`, `m` per rule.
    pub fn with_rule_actions(
        partition: FuzzyPartition,
        m: usize,
        actions: Vec<f64>,
        config: FqlConfig,
    ) -> Result<Self, FqlError> {
        Self::with_rule_vector_actions(partition, m, 1, actions, config)
    }

    /// A learner whose every rule has the same `dims`-dimensional candidate actions,
    /// `candidates` row-major `[j][dim]` (e.g. `[vx m/s, vtheta rad/s]` pairs).
    pub fn with_vector_actions(
        partition: FuzzyPartition,
        dims: usize,
        candidates: &[f64],
        config: FqlConfig,
    ) -> Result<Self, FqlError> {
        if dims == 0 || !candidates.len().is_multiple_of(dims) {
            return Err(FqlError::Config(format!(
                "{} candidate values do not split into {dims}-dimensional actions",
                candidates.len()
            )));
        }
        let n = partition.n_rules();
        let per_rule: Vec<f64> = (0..n).flat_map(|_| candidates.iter().copied()).collect();
        Self::with_rule_vector_actions(partition, candidates.len() / dims, dims, per_rule, config)
    }

    /// The general form: `m` candidate actions per rule of `dims` dimensions each,
    /// row-major `[rule][j][dim]`.
    pub fn with_rule_vector_actions(
        partition: FuzzyPartition,
        m: usize,
        dims: usize,
        actions: Vec<f64>,
        config: FqlConfig,
    ) -> Result<Self, FqlError> {
        let cfg = |ok: bool, msg: &str| {
            if ok {
                Ok(())
            } else {
                Err(FqlError::Config(msg.into()))
            }
        };
        let n = partition.n_rules();
        cfg(m > 0, "need at least one action per rule")?;
        cfg(dims > 0, "an action needs at least one dimension")?;
        cfg(
            actions.len() == n * m * dims,
            "per-rule actions must be n_rules x m x dims values",
        )?;
        cfg(
            actions.iter().all(|a| a.is_finite()),
            "action values must be finite",
        )?;
        cfg(
            (0.0..=1.0).contains(&config.gamma),
            "gamma must be in [0, 1]",
        )?;
        cfg(
            config.beta > 0.0 && config.beta <= 1.0,
            "beta must be in (0, 1]",
        )?;
        cfg(
            (0.0..=1.0).contains(&config.lambda),
            "lambda must be in [0, 1]",
        )?;
        cfg(config.initial_q.is_finite(), "initial_q must be finite")?;
        cfg(
            config.trace_cutoff >= 0.0 && config.trace_cutoff < 1.0,
            "trace_cutoff must be in [0, 1)",
        )?;
        let epsilon = match config.exploration {
            Exploration::EpsilonGreedy {
                epsilon,
                decay,
                min,
            } => {
                for (v, name) in [(epsilon, "epsilon"), (decay, "decay"), (min, "min")] {
                    cfg(
                        (0.0..=1.0).contains(&v),
                        &format!("exploration {name} must be in [0, 1]"),
                    )?;
                }
                epsilon
            }
            Exploration::Directed { theta, noise } => {
                cfg(
                    theta.is_finite() && noise.is_finite() && theta >= 0.0 && noise >= 0.0,
                    "directed theta and noise must be finite and >= 0",
                )?;
                0.0
            }
        };
        let cap = partition
            .firing_buffer()
            .rules()
            .len()
            .max(1 << partition.n_inputs().min(16));
        Ok(Self {
            q: vec![config.initial_q; n * m],
            visits: vec![0.0; n * m],
            e: vec![0.0; n * m],
            active: Vec::with_capacity(n),
            in_active: vec![false; n],
            cur: partition.firing_buffer(),
            next: partition.firing_buffer(),
            chosen: Vec::with_capacity(cap),
            votes: vec![0.0; m],
            q_sa: 0.0,
            in_episode: false,
            epsilon,
            episodes: 0,
            n_rules: n,
            m,
            dims,
            global: vec![0.0; dims],
            actions,
            partition,
            config,
        })
    }

    /// The partition (the FIS) this learner uses.
    pub fn partition(&self) -> &FuzzyPartition {
        &self.partition
    }

    /// The configuration.
    pub fn config(&self) -> &FqlConfig {
        &self.config
    }

    /// Number of rules.
    pub fn n_rules(&self) -> usize {
        self.n_rules
    }

    /// Candidate actions per rule.
    pub fn n_actions(&self) -> usize {
        self.m
    }

    /// Dimensions of one action (1 for scalar actions).
    pub fn n_dims(&self) -> usize {
        self.dims
    }

    /// Candidate actions, row-major `[rule][j][dim]`.
    pub fn actions(&self) -> &[f64] {
        &self.actions
    }

    /// The global action `sum_i phi_i a[i,U_i]` of the last choice (`begin`/`step`),
    /// one value per dimension.
    pub fn action_vector(&self) -> &[f64] {
        &self.global
    }

    /// The q table, row-major `[rule][j]`.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Mutable q table (for prior knowledge set by hand).
    pub fn q_mut(&mut self) -> &mut [f64] {
        &mut self.q
    }

    /// Eligibility traces, row-major `[rule][j]`.
    pub fn traces(&self) -> &[f64] {
        &self.e
    }

    /// Current epsilon (0 under directed exploration).
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// Episodes completed.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// The last firing (of the state the current action was chosen in).
    pub fn firing(&self) -> &Firing {
        &self.cur
    }

    /// `Q(x, a)` of the action chosen last.
    pub fn q_chosen(&self) -> f64 {
        self.q_sa
    }

    /// `V(x) = sum_i phi_i max_j q[i,j]` for a firing.
    pub fn value_of(&self, firing: &Firing) -> f64 {
        firing.iter().map(|(i, p)| p * self.row_max(i)).sum()
    }

    /// `V(x)` of a crisp input.
    pub fn value(&self, x: &[f64]) -> Result<f64, FqlError> {
        let mut f = self.partition.firing_buffer();
        self.partition.fire(x, &mut f)?;
        Ok(self.value_of(&f))
    }

    #[inline]
    fn row_max(&self, i: usize) -> f64 {
        self.q[i * self.m..(i + 1) * self.m]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }

    #[inline]
    fn row_argmax(&self, i: usize) -> usize {
        argmax(&self.q[i * self.m..(i + 1) * self.m])
    }
}

/// Index of the largest value, lowest index on ties.
#[inline]
pub fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (j, &x) in v.iter().enumerate().skip(1) {
        if x > v[best] {
            best = j;
        }
    }
    best
}
