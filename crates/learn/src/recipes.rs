//! Ready set-ups: FQL on CartPole-v1 (the one FQL's learning targets are measured on).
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
    let d = FqlConfig::default();
    // Optimistic start: the largest discounted return of an endless episode.
    FqlConfig {
        initial_q: 1.0 / (1.0 - d.gamma),
        ..d
    }
}

/// An FQL learner for CartPole-v1 (actions: 0 = left, 1 = right, by vote).
pub fn cartpole_fql(grid: &CartPoleGrid, config: FqlConfig) -> Result<Fql, FqlError> {
    Fql::new(grid.partition()?, &[-1.0, 1.0], config)
}

/// Our "solved" for Pendulum-v1 (Gymnasium defines none): mean return over the last
/// 100 episodes at least -400 (a random policy scores about -1200, a good one -150).
pub const PENDULUM_SOLVED_RETURN: f64 = -400.0;

/// Pendulum-v1 partition over the observation `(cos theta, sin theta, theta_dot)` and
/// candidate torques (N m); the continuous action is `sum_i phi_i a[i,U_i]`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PendulumGrid {
    /// Terms per input `[cos, sin, theta_dot]`.
    pub terms: [usize; 3],
    /// Candidate torques per rule, N m.
    pub torques: Vec<f64>,
}

impl Default for PendulumGrid {
    fn default() -> Self {
        Self {
            terms: [7, 7, 9],
            torques: vec![-2.0, -1.0, 0.0, 1.0, 2.0],
        }
    }
}

impl PendulumGrid {
    /// The partition.
    pub fn partition(&self) -> Result<FuzzyPartition, FqlError> {
        let [c, s, w] = self.terms;
        Ok(FuzzyPartition::new(vec![
            InputTerms::uniform("cos_theta", -1.0, 1.0, c),
            InputTerms::uniform("sin_theta", -1.0, 1.0, s),
            InputTerms::uniform(
                "theta_dot",
                -super::pendulum::PENDULUM_MAX_SPEED,
                super::pendulum::PENDULUM_MAX_SPEED,
                w,
            ),
        ])?)
    }
}

/// The FQL configuration used on Pendulum-v1: rewards are <= 0, so q0 = 0 is optimistic.
pub fn pendulum_config() -> FqlConfig {
    FqlConfig {
        gamma: 0.98,
        beta: 0.1,
        lambda: 0.9,
        trace: TraceKind::Accumulating,
        exploration: Exploration::EpsilonGreedy {
            epsilon: 0.1,
            decay: 0.99,
            min: 0.0,
        },
        initial_q: 0.0,
        trace_cutoff: 1e-6,
    }
}

/// An FQL learner for Pendulum-v1.
pub fn pendulum_fql(grid: &PendulumGrid, config: FqlConfig) -> Result<Fql, FqlError> {
    Fql::new(grid.partition()?, &grid.torques, config)
}

/// A hand-made PD law that balances CartPole-v1 (push right when the pole leans or
/// falls right, with light cart feedback): the demonstrator for prior knowledge.
pub fn cartpole_demonstrator(x: &[f64; 4]) -> usize {
    usize::from(x[2] + 0.5 * x[3] + 0.01 * x[0] + 0.1 * x[1] > 0.0)
}

/// `(state, action)` pairs of `episodes` demonstrator episodes on CartPole-v1, episode
/// `k` reset with seed `seed + k`.
pub fn cartpole_demonstrations(
    episodes: u64,
    seed: u64,
) -> Result<Vec<([f64; 4], usize)>, super::env::EnvError> {
    use super::env::Environment;
    let mut env = super::cartpole::CartPole::new();
    let mut pairs = Vec::new();
    for k in 0..episodes {
        let mut x = env.reset(Some(seed.wrapping_add(k)));
        loop {
            let a = cartpole_demonstrator(&x);
            pairs.push((x, a));
            let s = env.step(a)?;
            if s.done() {
                break;
            }
            x = s.observation;
        }
    }
    Ok(pairs)
}
