//! How an episode ended.

use super::observation::Condition;
use serde::{Deserialize, Serialize};

/// Why an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// The robot came to the human (stopped, close, facing, upright).
    Reached,
    /// The robot fell.
    Fell,
    /// The hard timeout (60 s) passed.
    Timeout,
}

/// The result of one episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeOutcome {
    /// Episode index.
    pub index: u64,
    /// Which observations the policy saw.
    pub condition: Condition,
    /// Whether the human walked.
    pub moving_human: bool,
    /// Why it ended.
    pub termination: Termination,
    /// Episode time at the end, s.
    pub time_s: f64,
    /// Reference ("optimal") time, s.
    pub optimal_s: f64,
    /// Time limit of the success criterion, s.
    pub time_limit_s: f64,
    /// Sum of rewards.
    pub return_sum: f64,
    /// World steps taken.
    pub steps: u64,
    /// Distance the robot walked (as odometry believes), m.
    pub walked_m: f64,
    /// True distance to the human at the end, m.
    pub final_distance_m: f64,
    /// True bearing of the human at the end, rad.
    pub final_bearing_rad: f64,
    /// Odometry position error at the end (drift), m.
    pub odometry_error_m: f64,
}

impl EpisodeOutcome {
    /// Success under the full criterion: reached, upright, and within the time limit
    /// (1.5x optimal + 2 s, at most 60 s).
    pub fn success(&self) -> bool {
        self.termination == Termination::Reached && self.time_s <= self.time_limit_s + 1e-9
    }

    /// Success under the success-only criterion: reached and upright within the 60 s
    /// timeout, whatever the time.
    pub fn success_only(&self) -> bool {
        self.termination == Termination::Reached
    }

    /// Whether the robot fell.
    pub fn fell(&self) -> bool {
        self.termination == Termination::Fell
    }

    /// Episode time over the reference time (infinite if the reference is 0).
    pub fn time_over_optimal(&self) -> f64 {
        if self.optimal_s > 0.0 {
            self.time_s / self.optimal_s
        } else {
            f64::INFINITY
        }
    }
}
