//! The paper's six-room toy problem (Fig. 1-3): rooms 0..5, an action is the next room,
//! allowed where `R >= 0`; room 5 is the goal (reward 100 for entering or staying).
//!
//! Reaching the goal *truncates* the episode instead of terminating it: the paper's
//! converged Q has `Q(5,5) = 500 = 100 / (1 - 0.8)`, i.e. the goal is not absorbing and
//! its value keeps counting. Episodes only stop there, as in the paper's
//! "do while not in goal state" loop.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::env::{EnvError, Environment, Space, Step};

/// The reward matrix of Fig. 3 (`-1` = not allowed), rows = state, columns = next room.
pub const SIX_ROOMS_R: [[f64; 6]; 6] = [
    [-1.0, -1.0, -1.0, -1.0, 0.0, -1.0],
    [-1.0, -1.0, -1.0, 0.0, -1.0, 100.0],
    [-1.0, -1.0, -1.0, 0.0, -1.0, -1.0],
    [-1.0, 0.0, 0.0, -1.0, 0.0, -1.0],
    [0.0, -1.0, -1.0, 0.0, -1.0, 100.0],
    [-1.0, 0.0, -1.0, -1.0, 0.0, 100.0],
];

/// The goal room.
pub const SIX_ROOMS_GOAL: usize = 5;

/// The six-room environment; observation and action are room indices.
#[derive(Debug, Clone)]
pub struct SixRooms {
    state: usize,
    steps: usize,
    max_steps: usize,
    active: bool,
    rng: ChaCha8Rng,
}

impl Default for SixRooms {
    fn default() -> Self {
        Self::new(100)
    }
}

impl SixRooms {
    /// A new environment whose episodes are also truncated after `max_steps` moves (a
    /// guard against a policy that cycles forever; the paper has no such limit).
    pub fn new(max_steps: usize) -> Self {
        Self {
            state: 0,
            steps: 0,
            max_steps: max_steps.max(1),
            active: false,
            rng: ChaCha8Rng::seed_from_u64(0),
        }
    }

    /// Whether moving from `state` to room `action` is allowed (`R >= 0`).
    pub fn allowed(state: usize, action: usize) -> bool {
        state < 6 && action < 6 && SIX_ROOMS_R[state][action] >= 0.0
    }

    /// Start an episode in a chosen room.
    pub fn reset_to(&mut self, room: usize) -> Result<usize, EnvError> {
        if room >= 6 {
            return Err(EnvError::InvalidState {
                env: "SixRooms",
                reason: format!("room {room} does not exist (rooms are 0..=5)"),
            });
        }
        self.state = room;
        self.steps = 0;
        self.active = true;
        Ok(room)
    }

    /// The current room.
    pub fn state(&self) -> usize {
        self.state
    }
}

impl Environment for SixRooms {
    type Observation = usize;
    type Action = usize;

    fn name(&self) -> &'static str {
        "SixRooms"
    }

    fn observation_space(&self) -> Space {
        Space::Discrete { n: 6 }
    }

    fn action_space(&self) -> Space {
        Space::Discrete { n: 6 }
    }

    fn reset(&mut self, seed: Option<u64>) -> usize {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        // The paper: "select a random initial state" (the goal included).
        let room = self.rng.random_range(0..6);
        self.state = room;
        self.steps = 0;
        self.active = true;
        room
    }

    fn step(&mut self, action: usize) -> Result<Step<usize>, EnvError> {
        if !self.active {
            return Err(EnvError::NeedsReset { env: "SixRooms" });
        }
        if !Self::allowed(self.state, action) {
            let ok: Vec<usize> = (0..6).filter(|&a| Self::allowed(self.state, a)).collect();
            return Err(EnvError::InvalidAction {
                env: "SixRooms",
                action: action.to_string(),
                hint: format!("from room {} the allowed next rooms are {ok:?}", self.state),
            });
        }
        let reward = SIX_ROOMS_R[self.state][action];
        self.state = action;
        self.steps += 1;
        let truncated = action == SIX_ROOMS_GOAL || self.steps >= self.max_steps;
        self.active = !truncated;
        Ok(Step {
            observation: action,
            reward,
            terminated: false,
            truncated,
        })
    }
}
