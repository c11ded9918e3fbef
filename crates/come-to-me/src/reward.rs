//! The shaped reward for reinforcement learning, computed from the TRUE state (the task
//! is the world's referee; the learner sees only its observation).
//!
//! Per step: `progress_per_m * (d(prev robot, human now) - d(robot, human now))
//!          + facing_per_rad * (|b(prev robot, human now)| - |b(robot, human now)|)
//!          - time_per_s * dt`.
//! Both shaping terms are differences of a potential evaluated at the human's CURRENT
//! position, so the human's own walking neither rewards nor punishes the robot, and a
//! return telescopes to (initial - final) potential (Ng et al. 1999, gamma = 1).
//! At the end: `+ success_bonus` (reached in time), `+ late_bonus` (reached, too late
//! for the time criterion), `- fall_penalty` (fell), `- timeout_penalty` (60 s).

use super::error::{TaskError, check_range};
use ambit_geom::Pose2;
use serde::{Deserialize, Serialize};

/// Reward weights.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// Per metre of progress toward the human.
    pub progress_per_m: f64,
    /// Per radian of bearing error removed. 3 (was 1): at 1 a step's progress (10 /m)
    /// dwarfed turning, and learners on the LIPM walk settled on walking past a human
    /// 30-60 deg off their heading and circling at 0.7 m until the timeout (bus, seeds
    /// 1, 4, 6, 10, context: final success 0.72 -> 0.87 mean; timeouts in the last 50
    /// episodes of 10 seeds 24 -> 1, 3 with gamma 0.99; 6 /rad was worse again, 0.82).
    pub facing_per_rad: f64,
    /// Per second of episode time (a cost).
    pub time_per_s: f64,
    /// On success (reached in time).
    pub success_bonus: f64,
    /// On reaching the human after the time limit (success-only criterion).
    pub late_bonus: f64,
    /// On a fall (a cost).
    pub fall_penalty: f64,
    /// On the 60 s timeout (a cost).
    pub timeout_penalty: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            progress_per_m: 10.0,
            facing_per_rad: 3.0,
            time_per_s: 0.5,
            success_bonus: 10.0,
            late_bonus: 2.0,
            fall_penalty: 10.0,
            timeout_penalty: 5.0,
        }
    }
}

impl RewardConfig {
    /// Checks the ranges (all weights finite and >= 0; costs are subtracted).
    pub fn validate(&self) -> Result<(), TaskError> {
        for (f, v) in [
            ("reward.progress_per_m", self.progress_per_m),
            ("reward.facing_per_rad", self.facing_per_rad),
            ("reward.time_per_s", self.time_per_s),
            ("reward.success_bonus", self.success_bonus),
            ("reward.late_bonus", self.late_bonus),
            ("reward.fall_penalty", self.fall_penalty),
            ("reward.timeout_penalty", self.timeout_penalty),
        ] {
            check_range(f, v, 0.0, 1e6, "")?;
        }
        Ok(())
    }

    /// The shaping part of one step's reward.
    pub fn step(&self, prev: &Pose2, now: &Pose2, human: [f64; 2], dt_s: f64) -> f64 {
        let (d0, b0) = prev.range_bearing(human);
        let (d1, b1) = now.range_bearing(human);
        self.progress_per_m * (d0 - d1) + self.facing_per_rad * (b0.abs() - b1.abs())
            - self.time_per_s * dt_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_reward_hand_computed() {
        let r = RewardConfig::default();
        // 1 cm toward a human straight ahead: 10 * 0.01 - 0.5 * 0.02 = 0.09.
        let v = r.step(
            &Pose2::default(),
            &Pose2::new(0.01, 0.0, 0.0),
            [2.0, 0.0],
            0.02,
        );
        assert!((v - 0.09).abs() < 1e-12, "{v}");
        // Turning 0.1 rad toward a human at +90 deg: 1 * 0.1 - 0.01 = 0.09.
        let v = r.step(
            &Pose2::default(),
            &Pose2::new(0.0, 0.0, 0.1),
            [0.0, 2.0],
            0.02,
        );
        // 0.1 rad of bearing removed at 3 /rad, minus 0.5 /s for 20 ms.
        assert!((v - 0.29).abs() < 1e-12, "{v}");
    }
}
