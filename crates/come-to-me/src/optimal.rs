//! The reference ("optimal") time of the success criterion: turn in place toward the
//! meeting point, then walk straight to the success radius, both rest to rest at the
//! gait's velocity and acceleration limits.
//!
//! For a walking human the meeting point is the earliest point of the human's (known)
//! path that such a turn-then-walk can reach by the time the human is there:
//! `T* = min { t : T_turn_walk(start, h(t)) <= t }`. For a static human this is just
//! `T_turn_walk(start, h)`. It is the spec's reference motion, not a strict lower bound:
//! an omnidirectional walk that turns while walking can beat it slightly.

use super::human::SimHuman;
use ambit_geom::Pose2;
use serde::{Deserialize, Serialize};

/// Time (s) to cover `dist` from rest to rest with speed `v_max` and acceleration
/// `a_max` (trapezoidal profile, triangular when the distance is too short to cruise).
pub fn rest_to_rest_time(dist: f64, v_max: f64, a_max: f64) -> f64 {
    if dist <= 0.0 {
        return 0.0;
    }
    if dist >= v_max * v_max / a_max {
        dist / v_max + v_max / a_max
    } else {
        2.0 * (dist / a_max).sqrt()
    }
}

/// The limits of the reference motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReferenceMotion {
    /// Forward speed, m/s.
    pub speed: f64,
    /// Forward acceleration, m/s^2.
    pub accel: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Yaw acceleration, rad/s^2.
    pub yaw_accel: f64,
    /// Stop this far from the target, m (the success radius).
    pub stop_radius: f64,
}

impl ReferenceMotion {
    /// Turn in place to face `target`, then walk straight until `stop_radius` from it, s.
    pub fn turn_then_walk(&self, start: &Pose2, target: [f64; 2]) -> f64 {
        let (d, b) = start.range_bearing(target);
        rest_to_rest_time(b.abs(), self.yaw_rate, self.yaw_accel)
            + rest_to_rest_time((d - self.stop_radius).max(0.0), self.speed, self.accel)
    }

    /// The earliest meeting time with a human who follows `human`'s path, s; `None` if
    /// no meeting happens within `horizon_s`. Scans at `dt_s`, then bisects the first
    /// bracket to 1e-6 s.
    pub fn meeting_time(
        &self,
        start: &Pose2,
        human: &SimHuman,
        dt_s: f64,
        horizon_s: f64,
    ) -> Option<f64> {
        if human.walk.is_none() {
            let t = self.turn_then_walk(start, human.start);
            return (t <= horizon_s).then_some(t);
        }
        let slack = |t: f64| self.turn_then_walk(start, human.position_at(t)) - t;
        if slack(0.0) <= 0.0 {
            return Some(0.0);
        }
        let mut prev = 0.0;
        let steps = (horizon_s / dt_s).ceil() as u64;
        for k in 1..=steps {
            let t = (k as f64 * dt_s).min(horizon_s);
            if slack(t) <= 0.0 {
                let (mut lo, mut hi) = (prev, t);
                while hi - lo > 1e-6 {
                    let mid = 0.5 * (lo + hi);
                    if slack(mid) <= 0.0 {
                        hi = mid
                    } else {
                        lo = mid
                    }
                }
                return Some(hi);
            }
            prev = t;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::human::HumanWalk;

    #[test]
    fn rest_to_rest_hand_computed() {
        // v = 0.1, a = 0.25: ramp distance v^2/a = 0.04 m.
        assert!((rest_to_rest_time(1.0, 0.1, 0.25) - (10.0 + 0.4)).abs() < 1e-12);
        // 0.01 m < 0.04 m: triangular, 2 sqrt(0.01 / 0.25) = 0.4 s.
        assert!((rest_to_rest_time(0.01, 0.1, 0.25) - 0.4).abs() < 1e-12);
        // Continuous at the switch: 0.04 m -> 0.4 + 0.4 = 0.8 = 2 sqrt(0.16).
        assert!((rest_to_rest_time(0.04, 0.1, 0.25) - 0.8).abs() < 1e-12);
        assert_eq!(rest_to_rest_time(0.0, 0.1, 0.25), 0.0);
    }

    #[test]
    fn meeting_a_human_walking_toward_the_robot() {
        // No turning needed (human straight ahead); v = 0.1 m/s, huge accel so the
        // profile is v-limited; stop radius 0. The human starts 3 m ahead and walks
        // toward the robot at 0.2 m/s from t = 0: meet when 0.1 t = 3 - 0.2 t -> t = 10.
        let m = ReferenceMotion {
            speed: 0.1,
            accel: 1e9,
            yaw_rate: 1.0,
            yaw_accel: 1e9,
            stop_radius: 0.0,
        };
        let h = SimHuman {
            start: [3.0, 0.0],
            walk: Some(HumanWalk {
                goal: [1.0, 0.0],
                speed: 0.2,
                start_s: 0.0,
            }),
        };
        let t = m.meeting_time(&Pose2::default(), &h, 0.02, 60.0).unwrap();
        assert!((t - 10.0).abs() < 1e-5, "{t}");
        // Walking away to 5 m at 0.2 m/s (faster than the robot): meet at the goal,
        // 5 m / 0.1 m/s = 50 s.
        let away = SimHuman {
            start: [3.0, 0.0],
            walk: Some(HumanWalk {
                goal: [5.0, 0.0],
                speed: 0.2,
                start_s: 0.0,
            }),
        };
        let t = m
            .meeting_time(&Pose2::default(), &away, 0.02, 60.0)
            .unwrap();
        assert!((t - 50.0).abs() < 1e-5, "{t}");
        assert!(
            m.meeting_time(&Pose2::default(), &away, 0.02, 40.0)
                .is_none()
        );
    }
}
