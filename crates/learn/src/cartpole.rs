//! CartPole-v1, ported from Gymnasium 1.x `classic_control/cartpole.py` (Barto, Sutton
//! and Anderson 1983): Euler integrator, `tau` 0.02 s, force +-10 N, gravity 9.8 m/s^2,
//! cart 1.0 kg, pole 0.1 kg, pole half length 0.5 m. Terminated when |x| > 2.4 m or
//! |theta| > 12 deg; truncated at 500 steps (Gymnasium's `TimeLimit`). Reward 1 per step,
//! the terminating step included.
//!
//! Like Gymnasium, the internal state is f64 and the observation is rounded to f32.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::env::{EnvError, Environment, Space, Step};

const GRAVITY: f64 = 9.8;
const MASS_CART: f64 = 1.0;
const MASS_POLE: f64 = 0.1;
const TOTAL_MASS: f64 = MASS_POLE + MASS_CART;
const LENGTH: f64 = 0.5;
const POLE_MASS_LENGTH: f64 = MASS_POLE * LENGTH;
const FORCE_MAG: f64 = 10.0;
const TAU: f64 = 0.02;
/// Termination angle, rad (12 degrees, as Gymnasium writes it).
pub const CARTPOLE_THETA_LIMIT: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
/// Termination cart position, m.
pub const CARTPOLE_X_LIMIT: f64 = 2.4;
/// Gymnasium's `max_episode_steps` for v1.
pub const CARTPOLE_MAX_STEPS: usize = 500;

/// CartPole-v1. Observation `[x (m), x_dot (m/s), theta (rad), theta_dot (rad/s)]`,
/// action 0 = push left, 1 = push right.
#[derive(Debug, Clone)]
pub struct CartPole {
    state: [f64; 4],
    steps: usize,
    max_steps: usize,
    active: bool,
    rng: ChaCha8Rng,
}

impl Default for CartPole {
    fn default() -> Self {
        Self::new()
    }
}

impl CartPole {
    /// A new CartPole-v1 (call `reset` before `step`).
    pub fn new() -> Self {
        Self {
            state: [0.0; 4],
            steps: 0,
            max_steps: CARTPOLE_MAX_STEPS,
            active: false,
            rng: ChaCha8Rng::seed_from_u64(0),
        }
    }

    /// Set the full f64 state (as Gymnasium's `env.unwrapped.state = ...`) and start an
    /// episode from it.
    pub fn set_state(&mut self, state: [f64; 4]) -> Result<(), EnvError> {
        if state.iter().any(|v| !v.is_finite()) {
            return Err(EnvError::InvalidState {
                env: "CartPole-v1",
                reason: format!("state {state:?} has a non-finite entry"),
            });
        }
        self.state = state;
        self.steps = 0;
        self.active = true;
        Ok(())
    }

    /// The internal f64 state.
    pub fn state(&self) -> [f64; 4] {
        self.state
    }

    fn observation(&self) -> [f64; 4] {
        self.state.map(|v| v as f32 as f64)
    }
}

impl Environment for CartPole {
    type Observation = [f64; 4];
    type Action = usize;

    fn name(&self) -> &'static str {
        "CartPole-v1"
    }

    fn observation_space(&self) -> Space {
        let high = [
            CARTPOLE_X_LIMIT * 2.0,
            f64::INFINITY,
            CARTPOLE_THETA_LIMIT * 2.0,
            f64::INFINITY,
        ];
        Space::Box {
            low: high.iter().map(|h| -h).collect(),
            high: high.to_vec(),
        }
    }

    fn action_space(&self) -> Space {
        Space::Discrete { n: 2 }
    }

    fn reset(&mut self, seed: Option<u64>) -> [f64; 4] {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        for v in &mut self.state {
            *v = self.rng.random_range(-0.05..0.05);
        }
        self.steps = 0;
        self.active = true;
        self.observation()
    }

    fn step(&mut self, action: usize) -> Result<Step<[f64; 4]>, EnvError> {
        if !self.active {
            return Err(EnvError::NeedsReset { env: "CartPole-v1" });
        }
        let force = match action {
            0 => -FORCE_MAG,
            1 => FORCE_MAG,
            _ => {
                return Err(EnvError::InvalidAction {
                    env: "CartPole-v1",
                    action: action.to_string(),
                    hint: "use 0 (push left) or 1 (push right)".into(),
                });
            }
        };
        let [x, x_dot, theta, theta_dot] = self.state;
        let (sintheta, costheta) = theta.sin_cos();
        let temp = (force + POLE_MASS_LENGTH * theta_dot * theta_dot * sintheta) / TOTAL_MASS;
        let thetaacc = (GRAVITY * sintheta - costheta * temp)
            / (LENGTH * (4.0 / 3.0 - MASS_POLE * costheta * costheta / TOTAL_MASS));
        let xacc = temp - POLE_MASS_LENGTH * thetaacc * costheta / TOTAL_MASS;
        self.state = [
            x + TAU * x_dot,
            x_dot + TAU * xacc,
            theta + TAU * theta_dot,
            theta_dot + TAU * thetaacc,
        ];
        self.steps += 1;
        let [x, _, theta, _] = self.state;
        let terminated = !(-CARTPOLE_X_LIMIT..=CARTPOLE_X_LIMIT).contains(&x)
            || !(-CARTPOLE_THETA_LIMIT..=CARTPOLE_THETA_LIMIT).contains(&theta);
        let truncated = !terminated && self.steps >= self.max_steps;
        self.active = !(terminated || truncated);
        Ok(Step {
            observation: self.observation(),
            reward: 1.0,
            terminated,
            truncated,
        })
    }
}
