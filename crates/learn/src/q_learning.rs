//! Tabular Q-learning (paper eq. 5, Watkins):
//! `Q(s,a) += alpha [r + gamma max_a' Q(s',a') - Q(s,a)]`, epsilon-greedy with a
//! per-episode decay, greedy ties broken by the lowest action index, and an optional mask
//! of allowed actions (the six rooms allow only `R >= 0`).

use rand::Rng;
use thiserror::Error;

use super::env::{EnvError, Environment};
use super::trainer::EpisodeStats;

/// Q-learning hyper-parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QConfig {
    /// Learning rate alpha in (0, 1].
    pub alpha: f64,
    /// Discount gamma in [0, 1].
    pub gamma: f64,
    /// Exploration rate at episode 0.
    pub epsilon: f64,
    /// Multiplied into epsilon after every episode.
    pub epsilon_decay: f64,
    /// Lower bound of epsilon.
    pub epsilon_min: f64,
}

impl Default for QConfig {
    fn default() -> Self {
        Self {
            alpha: 1.0,
            gamma: 0.8,
            epsilon: 1.0,
            epsilon_decay: 1.0,
            epsilon_min: 0.0,
        }
    }
}

/// Bad Q-learning set-up or use.
#[derive(Debug, Error, PartialEq)]
pub enum QError {
    /// A hyper-parameter is out of range.
    #[error("Q-learning config: {0}")]
    Config(String),
    /// A state or action index is out of range.
    #[error("Q-learning: {what} {index} out of range 0..{len}")]
    Index {
        /// "state" or "action".
        what: &'static str,
        /// The index given.
        index: usize,
        /// The size.
        len: usize,
    },
    /// A state has no allowed action.
    #[error("Q-learning: state {0} has no allowed action; fix the mask")]
    NoAction(usize),
    /// The environment refused a step.
    #[error(transparent)]
    Env(#[from] EnvError),
}

/// A tabular Q-learner over `n_states x n_actions`.
#[derive(Debug, Clone, PartialEq)]
pub struct QLearner {
    config: QConfig,
    n_states: usize,
    n_actions: usize,
    q: Vec<f64>,
    allowed: Vec<bool>,
    epsilon: f64,
    episodes: usize,
}

impl QLearner {
    /// A learner with Q = 0 and every action allowed.
    pub fn new(n_states: usize, n_actions: usize, config: QConfig) -> Result<Self, QError> {
        let check = |ok: bool, msg: &str| {
            if ok {
                Ok(())
            } else {
                Err(QError::Config(msg.into()))
            }
        };
        check(
            n_states > 0 && n_actions > 0,
            "need at least one state and one action",
        )?;
        check(
            config.alpha > 0.0 && config.alpha <= 1.0,
            "alpha must be in (0, 1]",
        )?;
        check(
            (0.0..=1.0).contains(&config.gamma),
            "gamma must be in [0, 1]",
        )?;
        check(
            (0.0..=1.0).contains(&config.epsilon),
            "epsilon must be in [0, 1]",
        )?;
        check(
            (0.0..=1.0).contains(&config.epsilon_decay),
            "epsilon_decay must be in [0, 1]",
        )?;
        check(
            (0.0..=1.0).contains(&config.epsilon_min),
            "epsilon_min must be in [0, 1]",
        )?;
        Ok(Self {
            epsilon: config.epsilon,
            config,
            n_states,
            n_actions,
            q: vec![0.0; n_states * n_actions],
            allowed: vec![true; n_states * n_actions],
            episodes: 0,
        })
    }

    /// Restrict actions: `allowed(s, a)` says whether `a` may be taken in `s`.
    pub fn with_mask(mut self, allowed: impl Fn(usize, usize) -> bool) -> Result<Self, QError> {
        for s in 0..self.n_states {
            for a in 0..self.n_actions {
                self.allowed[s * self.n_actions + a] = allowed(s, a);
            }
            if !(0..self.n_actions).any(|a| self.allowed[s * self.n_actions + a]) {
                return Err(QError::NoAction(s));
            }
        }
        Ok(self)
    }

    /// The Q table, row-major `[state][action]`.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Q of one state-action pair.
    pub fn q_value(&self, s: usize, a: usize) -> f64 {
        self.q[s * self.n_actions + a]
    }

    /// The current exploration rate.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// Episodes finished so far.
    pub fn episodes(&self) -> usize {
        self.episodes
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    fn check_state(&self, s: usize) -> Result<(), QError> {
        if s < self.n_states {
            Ok(())
        } else {
            Err(QError::Index {
                what: "state",
                index: s,
                len: self.n_states,
            })
        }
    }

    /// The greedy action (lowest index among equal maxima) and its value.
    pub fn greedy(&self, s: usize) -> Result<(usize, f64), QError> {
        self.check_state(s)?;
        let row = &self.q[s * self.n_actions..(s + 1) * self.n_actions];
        let mask = &self.allowed[s * self.n_actions..(s + 1) * self.n_actions];
        let mut best: Option<(usize, f64)> = None;
        for (a, (&v, &ok)) in row.iter().zip(mask).enumerate() {
            if ok && best.is_none_or(|(_, b)| v > b) {
                best = Some((a, v));
            }
        }
        best.ok_or(QError::NoAction(s))
    }

    /// Epsilon-greedy choice: with probability epsilon a uniformly random allowed action.
    pub fn choose(&self, s: usize, rng: &mut impl Rng) -> Result<usize, QError> {
        self.check_state(s)?;
        if self.epsilon > 0.0 && rng.random::<f64>() < self.epsilon {
            let n_ok = (0..self.n_actions)
                .filter(|&a| self.allowed[s * self.n_actions + a])
                .count();
            let k = rng.random_range(0..n_ok);
            let a = (0..self.n_actions)
                .filter(|&a| self.allowed[s * self.n_actions + a])
                .nth(k)
                .ok_or(QError::NoAction(s))?;
            return Ok(a);
        }
        Ok(self.greedy(s)?.0)
    }

    /// One eq. 5 update; returns the TD error. `terminated` drops the bootstrap term.
    pub fn update(
        &mut self,
        s: usize,
        a: usize,
        r: f64,
        s_next: usize,
        terminated: bool,
    ) -> Result<f64, QError> {
        self.check_state(s)?;
        if a >= self.n_actions {
            return Err(QError::Index {
                what: "action",
                index: a,
                len: self.n_actions,
            });
        }
        let target = if terminated {
            r
        } else {
            r + self.config.gamma * self.greedy(s_next)?.1
        };
        let i = s * self.n_actions + a;
        let delta = target - self.q[i];
        self.q[i] += self.config.alpha * delta;
        Ok(delta)
    }

    /// Close an episode: count it and decay epsilon.
    pub fn end_episode(&mut self) {
        self.episodes += 1;
        self.epsilon = (self.epsilon * self.config.epsilon_decay).max(self.config.epsilon_min);
    }

    /// Run one episode on a discrete environment, learning online.
    pub fn run_episode<E>(
        &mut self,
        env: &mut E,
        seed: Option<u64>,
        rng: &mut impl Rng,
    ) -> Result<EpisodeStats, QError>
    where
        E: Environment<Observation = usize, Action = usize>,
    {
        let mut s = env.reset(seed);
        let (mut ret, mut len, mut sum_delta) = (0.0, 0usize, 0.0);
        let epsilon = self.epsilon;
        loop {
            let a = self.choose(s, rng)?;
            let step = env.step(a)?;
            let delta = self.update(s, a, step.reward, step.observation, step.terminated)?;
            ret += step.reward;
            len += 1;
            sum_delta += delta.abs();
            s = step.observation;
            if step.done() {
                break;
            }
        }
        let stats = EpisodeStats {
            episode: self.episodes as u64,
            ret,
            length: len,
            epsilon,
            mean_abs_delta: sum_delta / len as f64,
        };
        self.end_episode();
        Ok(stats)
    }

    /// Follow the greedy policy from `start` for at most `max_steps` moves of a
    /// deterministic model `next(s, a)`, stopping at `goal`.
    pub fn greedy_path(
        &self,
        start: usize,
        goal: usize,
        max_steps: usize,
        next: impl Fn(usize, usize) -> usize,
    ) -> Result<Vec<usize>, QError> {
        let mut path = vec![start];
        let mut s = start;
        while s != goal && path.len() <= max_steps {
            s = next(s, self.greedy(s)?.0);
            path.push(s);
        }
        Ok(path)
    }
}

/// Exact Q* of a deterministic finite MDP by value iteration:
/// `Q(s,a) = r(s,a) + gamma max_a' Q(s',a')` over allowed actions, iterated until the
/// largest change is below `tol`. `model(s, a)` is `Some((next, reward))` when allowed;
/// disallowed entries stay 0. Returns `(Q row-major, iterations)`.
pub fn q_value_iteration(
    n_states: usize,
    n_actions: usize,
    model: impl Fn(usize, usize) -> Option<(usize, f64)>,
    gamma: f64,
    tol: f64,
    max_iter: usize,
) -> (Vec<f64>, usize) {
    let mut q = vec![0.0; n_states * n_actions];
    let v = |q: &[f64], s: usize| {
        (0..n_actions)
            .filter(|&a| model(s, a).is_some())
            .map(|a| q[s * n_actions + a])
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
            .unwrap_or(0.0) // a state with no action has value 0
    };
    for it in 1..=max_iter {
        let mut change: f64 = 0.0;
        let mut next_q = q.clone();
        for s in 0..n_states {
            for a in 0..n_actions {
                if let Some((s2, r)) = model(s, a) {
                    let new = r + gamma * v(&q, s2);
                    change = change.max((new - q[s * n_actions + a]).abs());
                    next_q[s * n_actions + a] = new;
                }
            }
        }
        q = next_q;
        if change < tol {
            return (q, it);
        }
    }
    (q, max_iter)
}
