//! The simulated human demonstrator: standing and beckoning, or walking slowly to a
//! second spot while beckoning.

use ambit_geom::distance;
use serde::{Deserialize, Serialize};

/// The human's walk to a second spot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HumanWalk {
    /// Where the human walks to, map frame, m.
    pub goal: [f64; 2],
    /// Walking speed, m/s.
    pub speed: f64,
    /// Episode time at which the human starts walking, s.
    pub start_s: f64,
}

/// A human at a fixed spot, optionally walking at constant speed to a second spot.
/// Deterministic: its position is a pure function of time, which is what lets the task
/// compute the optimal interception time in advance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimHuman {
    /// Starting spot, map frame, m.
    pub start: [f64; 2],
    /// The walk, if any.
    pub walk: Option<HumanWalk>,
}

impl SimHuman {
    /// The position at episode time `t_s`, map frame, m.
    pub fn position_at(&self, t_s: f64) -> [f64; 2] {
        let Some(w) = self.walk else {
            return self.start;
        };
        let len = distance(self.start, w.goal);
        let walked = (w.speed * (t_s - w.start_s)).clamp(0.0, len);
        if len <= 0.0 {
            return self.start;
        }
        let f = walked / len;
        [
            self.start[0] + f * (w.goal[0] - self.start[0]),
            self.start[1] + f * (w.goal[1] - self.start[1]),
        ]
    }

    /// Whether the human is walking at `t_s`.
    pub fn is_walking_at(&self, t_s: f64) -> bool {
        match self.walk {
            None => false,
            Some(w) => {
                t_s >= w.start_s && w.speed * (t_s - w.start_s) < distance(self.start, w.goal)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walks_at_constant_speed_and_stops_at_the_goal() {
        let h = SimHuman {
            start: [1.0, 0.0],
            walk: Some(HumanWalk {
                goal: [1.0, 2.0],
                speed: 0.25,
                start_s: 1.0,
            }),
        };
        assert_eq!(h.position_at(0.5), [1.0, 0.0]);
        let p = h.position_at(3.0); // 2 s of walking = 0.5 m
        assert!((p[1] - 0.5).abs() < 1e-12 && (p[0] - 1.0).abs() < 1e-12);
        assert_eq!(h.position_at(100.0), [1.0, 2.0]);
        assert!(h.is_walking_at(3.0) && !h.is_walking_at(9.5));
    }
}
