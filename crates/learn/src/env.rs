//! The environment contract, Gymnasium style: `reset(seed)` then `step(action)` until the
//! episode is terminated (a true end: no bootstrapping past it) or truncated (cut off by a
//! time limit: the value of the last state still counts).

use thiserror::Error;

/// The shape of an observation or action space.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Space {
    /// `n` choices, numbered `0..n`.
    Discrete {
        /// Number of choices.
        n: usize,
    },
    /// A box of reals, one `[low, high]` interval per dimension (units per environment).
    Box {
        /// Lower bounds (may be `-inf`).
        low: Vec<f64>,
        /// Upper bounds (may be `+inf`).
        high: Vec<f64>,
    },
}

impl Space {
    /// Number of dimensions of a box, or 1 for a discrete space.
    pub fn dim(&self) -> usize {
        match self {
            Space::Discrete { .. } => 1,
            Space::Box { low, .. } => low.len(),
        }
    }
}

/// What one `step` returns (Gymnasium's `(obs, reward, terminated, truncated)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step<O> {
    /// The observation after the action.
    pub observation: O,
    /// The reward for the transition.
    pub reward: f64,
    /// The episode ended in a terminal state (its value is 0).
    pub terminated: bool,
    /// The episode was cut off (time limit); the state is not terminal.
    pub truncated: bool,
}

impl<O> Step<O> {
    /// True when the episode is over, for either reason.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// Errors an environment reports for bad use.
#[derive(Debug, Error, PartialEq)]
pub enum EnvError {
    /// The action is outside the action space or not allowed in this state.
    #[error("{env}: action {action} is not allowed here ({hint})")]
    InvalidAction {
        /// Environment name.
        env: &'static str,
        /// The action, printed.
        action: String,
        /// What is allowed.
        hint: String,
    },
    /// `step` was called before `reset` or after the episode ended.
    #[error("{env}: step called without an active episode; call reset(seed) first")]
    NeedsReset {
        /// Environment name.
        env: &'static str,
    },
    /// A state given to `set_state` is outside the environment's domain.
    #[error("{env}: invalid state: {reason}")]
    InvalidState {
        /// Environment name.
        env: &'static str,
        /// Why.
        reason: String,
    },
}

/// A reinforcement-learning environment (Gymnasium's `Env`).
pub trait Environment {
    /// What the agent observes.
    type Observation: Clone;
    /// What the agent does.
    type Action: Copy + std::fmt::Debug;

    /// A short stable name, e.g. `"CartPole-v1"`.
    fn name(&self) -> &'static str;
    /// The observation space.
    fn observation_space(&self) -> Space;
    /// The action space.
    fn action_space(&self) -> Space;
    /// Start a new episode. `Some(seed)` reseeds the environment's own RNG (ChaCha8);
    /// `None` continues its stream.
    fn reset(&mut self, seed: Option<u64>) -> Self::Observation;
    /// Apply one action.
    fn step(&mut self, action: Self::Action) -> Result<Step<Self::Observation>, EnvError>;
}
