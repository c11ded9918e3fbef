//! Pendulum-v1 swing-up, ported from Gymnasium 1.x `classic_control/pendulum.py`: the
//! continuous-action environment. g = 10 m/s^2, m = 1 kg, l = 1 m, dt = 0.05 s, torque
//! clipped to +-2 N m, speed clipped to +-8 rad/s, truncated at 200 steps. Reward
//! `-(angle^2 + 0.1 thdot^2 + 0.001 u^2)` with the angle wrapped to [-pi, pi).

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::env::{EnvError, Environment, Space, Step};

const G: f64 = 10.0;
const M: f64 = 1.0;
const L: f64 = 1.0;
const DT: f64 = 0.05;
/// Maximum angular speed, rad/s.
pub const PENDULUM_MAX_SPEED: f64 = 8.0;
/// Maximum torque, N m.
pub const PENDULUM_MAX_TORQUE: f64 = 2.0;
/// Gymnasium's `max_episode_steps` for v1.
pub const PENDULUM_MAX_STEPS: usize = 200;

/// Wrap an angle to [-pi, pi) as Gymnasium's `angle_normalize` (Python's modulo).
pub fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

/// Pendulum-v1. Observation `[cos theta, sin theta, theta_dot (rad/s)]` (f32-rounded),
/// action = torque in N m (clipped to +-2). Upright is theta = 0.
#[derive(Debug, Clone)]
pub struct Pendulum {
    theta: f64,
    theta_dot: f64,
    steps: usize,
    active: bool,
    rng: ChaCha8Rng,
}

impl Default for Pendulum {
    fn default() -> Self {
        Self::new()
    }
}

impl Pendulum {
    /// A new Pendulum-v1 (call `reset` before `step`).
    pub fn new() -> Self {
        Self {
            theta: 0.0,
            theta_dot: 0.0,
            steps: 0,
            active: false,
            rng: ChaCha8Rng::seed_from_u64(0),
        }
    }

    /// Start an episode from `theta` (rad, 0 = upright) and `theta_dot` (rad/s).
    pub fn set_state(&mut self, theta: f64, theta_dot: f64) -> Result<(), EnvError> {
        if !theta.is_finite() || !theta_dot.is_finite() {
            return Err(EnvError::InvalidState {
                env: "Pendulum-v1",
                reason: format!("theta {theta}, theta_dot {theta_dot} must be finite"),
            });
        }
        self.theta = theta;
        self.theta_dot = theta_dot;
        self.steps = 0;
        self.active = true;
        Ok(())
    }

    /// Internal state `(theta rad, theta_dot rad/s)`.
    pub fn state(&self) -> (f64, f64) {
        (self.theta, self.theta_dot)
    }

    fn observation(&self) -> [f64; 3] {
        [
            self.theta.cos() as f32 as f64,
            self.theta.sin() as f32 as f64,
            self.theta_dot as f32 as f64,
        ]
    }
}

impl Environment for Pendulum {
    type Observation = [f64; 3];
    type Action = f64;

    fn name(&self) -> &'static str {
        "Pendulum-v1"
    }

    fn observation_space(&self) -> Space {
        Space::Box {
            low: vec![-1.0, -1.0, -PENDULUM_MAX_SPEED],
            high: vec![1.0, 1.0, PENDULUM_MAX_SPEED],
        }
    }

    fn action_space(&self) -> Space {
        Space::Box {
            low: vec![-PENDULUM_MAX_TORQUE],
            high: vec![PENDULUM_MAX_TORQUE],
        }
    }

    fn reset(&mut self, seed: Option<u64>) -> [f64; 3] {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        self.theta = self.rng.random_range(-PI..PI);
        self.theta_dot = self.rng.random_range(-1.0..1.0);
        self.steps = 0;
        self.active = true;
        self.observation()
    }

    fn step(&mut self, torque: f64) -> Result<Step<[f64; 3]>, EnvError> {
        if !self.active {
            return Err(EnvError::NeedsReset { env: "Pendulum-v1" });
        }
        if !torque.is_finite() {
            return Err(EnvError::InvalidAction {
                env: "Pendulum-v1",
                action: torque.to_string(),
                hint: "the torque must be a finite number of N m (clipped to +-2)".into(),
            });
        }
        let u = torque.clamp(-PENDULUM_MAX_TORQUE, PENDULUM_MAX_TORQUE);
        let th = self.theta;
        let thdot = self.theta_dot;
        let costs = angle_normalize(th).powi(2) + 0.1 * thdot * thdot + 0.001 * u * u;
        let mut new_thdot = thdot + (3.0 * G / (2.0 * L) * th.sin() + 3.0 / (M * L * L) * u) * DT;
        new_thdot = new_thdot.clamp(-PENDULUM_MAX_SPEED, PENDULUM_MAX_SPEED);
        self.theta = th + new_thdot * DT;
        self.theta_dot = new_thdot;
        self.steps += 1;
        let truncated = self.steps >= PENDULUM_MAX_STEPS;
        self.active = !truncated;
        Ok(Step {
            observation: self.observation(),
            reward: -costs,
            terminated: false,
            truncated,
        })
    }
}
