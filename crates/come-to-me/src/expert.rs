//! A hand-written expert for come-to-me: turn toward the human, walk, stop when close;
//! search toward the remembered side when the human is not in view. It proves the world
//! and the criterion are feasible, and can serve as a demonstrator.

use super::gait::{VelocityLimits, WalkVelocity};
use super::observation::{Observation, Visibility};
use serde::{Deserialize, Serialize};

/// The expert's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExpertConfig {
    /// Turn in place while the bearing exceeds this, rad.
    pub walk_cone_rad: f64,
    /// Stop walking at this estimated distance, m (inside the 0.35 m success radius,
    /// leaving room for the 2 cm the body needs to stop and for sensing noise).
    pub stop_distance_m: f64,
    /// Yaw rate per rad of bearing, 1/s.
    pub yaw_gain: f64,
    /// When stopped, do not correct bearings below this, rad (so the body comes to
    /// rest; the facing tolerance is 20 deg).
    pub facing_deadband_rad: f64,
    /// Keep acting on a lost human's remembered estimate for this long, s (bridges
    /// missed detections and Kinect dropouts), then search.
    pub coast_s: f64,
    /// Behind the robot (|bearing| above this, rad) keep the current turn direction
    /// instead of following the sign of a noisy bearing near +-pi.
    pub behind_rad: f64,
}

impl Default for ExpertConfig {
    fn default() -> Self {
        Self {
            walk_cone_rad: 0.2,
            stop_distance_m: 0.25,
            yaw_gain: 3.0,
            facing_deadband_rad: 0.15,
            coast_s: 1.0,
            behind_rad: 2.6,
        }
    }
}

/// The expert controller. Its command changes no faster than the body's acceleration
/// limits (slew-limited), so it never trips the fall predicate.
#[derive(Debug, Clone)]
pub struct ExpertPolicy {
    config: ExpertConfig,
    limits: VelocityLimits,
    max_delta: [f64; 3],
    last: WalkVelocity,
    turn_dir: f64,
}

impl ExpertPolicy {
    /// An expert for these velocity limits, acceleration limits `[x, y, theta]` (per
    /// s) and control step `dt_s`.
    pub fn new(config: ExpertConfig, limits: VelocityLimits, accel: [f64; 3], dt_s: f64) -> Self {
        Self {
            config,
            limits,
            max_delta: [accel[0] * dt_s, accel[1] * dt_s, accel[2] * dt_s],
            last: WalkVelocity::STOP,
            turn_dir: 1.0,
        }
    }

    /// Forgets the episode (call at each episode start).
    pub fn reset(&mut self) {
        self.last = WalkVelocity::STOP;
        self.turn_dir = 1.0;
    }

    /// The command for this observation.
    pub fn act(&mut self, obs: &Observation) -> WalkVelocity {
        let target = self.target(obs);
        let slew = |last: f64, want: f64, d: f64| last + (want - last).clamp(-d, d);
        self.last = WalkVelocity {
            vx: slew(self.last.vx, target.vx, self.max_delta[0]),
            vy: slew(self.last.vy, target.vy, self.max_delta[1]),
            vtheta: slew(self.last.vtheta, target.vtheta, self.max_delta[2]),
        };
        self.last
    }

    fn target(&mut self, obs: &Observation) -> WalkVelocity {
        let c = &self.config;
        let w_max = self.limits.vtheta_max;
        let usable = match obs.visibility {
            Visibility::Visible => true,
            Visibility::LostLeft | Visibility::LostRight => obs.since_seen_s <= c.coast_s,
            Visibility::NeverSeen => false,
        };
        if !usable {
            // Search: turn toward the side the human was last seen on (left if never).
            self.turn_dir = if obs.visibility == Visibility::LostRight {
                -1.0
            } else {
                1.0
            };
            return WalkVelocity::new(0.0, 0.0, self.turn_dir * w_max);
        }
        let (d, b) = (obs.distance, obs.bearing);
        if d <= c.stop_distance_m {
            let w = if b.abs() > c.facing_deadband_rad {
                (c.yaw_gain * b).clamp(-w_max, w_max)
            } else {
                0.0
            };
            return WalkVelocity::new(0.0, 0.0, w);
        }
        if b.abs() > c.walk_cone_rad {
            if b.abs() < c.behind_rad {
                self.turn_dir = b.signum();
            }
            let w = if b.abs() >= c.behind_rad {
                self.turn_dir * w_max
            } else {
                (c.yaw_gain * b).clamp(-w_max, w_max)
            };
            return WalkVelocity::new(0.0, 0.0, w);
        }
        WalkVelocity::new(
            self.limits.vx_max,
            0.0,
            (c.yaw_gain * b).clamp(-w_max, w_max),
        )
    }
}
