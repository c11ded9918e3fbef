//! Ready set-ups: FQL on CartPole-v1 (the one the targets are measured on).
//!
//! CartPole: a grid partition of `(x, x_dot, theta, theta_dot)`, two candidate actions
//! per rule (push left / right, chosen by the weighted vote), optimistic initial q
//! `1 / (1 - gamma)` (the largest possible return of 1-per-step rewards) so that greedy
//! choices explore by themselves, and lambda 0.9.

use super::cartpole::{CARTPOLE_THETA_LIMIT, CARTPOLE_X_LIMIT};
use super::fql::{Exploration, Fql, FqlConfig, FqlError, TraceKind};
use super::partition::{FuzzyPartition, InputTerms};

/// CartPole-v1's "solved": mean return over the last 100 episodes.
pub const CARTPOLE_SOLVED_RETURN: f64 = 475.0;
/// Window of the solve criterion, episodes.
pub const SOLVE_WINDOW: usize = 100;

/// Term counts and half-ranges of the CartPole partition.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CartPoleGrid {
    /// Terms per input `[x, x_dot, theta, theta_dot]`.
    pub terms: [usize; 4],
    /// Outermost peaks `+-range` per input (m, m/s, rad, rad/s).
    pub range: [f64; 4],
}

impl Default for CartPoleGrid {
    fn default() -> Self {
        Self {
            terms: [2, 2, 5, 5],
            range: [CARTPOLE_X_LIMIT, 2.0, CARTPOLE_THETA_LIMIT, 2.0],
        }
    }
}

impl CartPoleGrid {
    /// The partition.
    pub fn partition(&self) -> Result<FuzzyPartition, FqlError> {
        let names = ["x", "x_dot", "theta", "theta_dot"];
        let inputs = (0..4)
            .map(|d| InputTerms::uniform(names[d], -self.range[d], self.range[d], self.terms[d]))
            .collect();
        Ok(FuzzyPartition::new(inputs)?)
    }
}

/// The FQL configuration used on CartPole-v1.
pub fn cartpole_config() -> FqlConfig {
    let gamma = 0.99;
    FqlConfig {
        gamma,
        beta: 0.1,
        lambda: 0.9,
        trace: TraceKind::Accumulating,
        exploration: Exploration::EpsilonGreedy {
            epsilon: 0.0,
            decay: 1.0,
            min: 0.0,
        },
        initial_q: 1.0 / (1.0 - gamma),
        trace_cutoff: 1e-6,
    }
}

/// An FQL learner for CartPole-v1 (actions: 0 = left, 1 = right, by vote).
pub fn cartpole_fql(grid: &CartPoleGrid, config: FqlConfig) -> Result<Fql, FqlError> {
    Fql::new(grid.partition()?, &[-1.0, 1.0], config)
}
