//! What the learner sees: distance and bearing of the human as the robot knows them,
//! with a discrete visibility state. One struct for both conditions.

use super::head_camera::Sighting;
use ambit_geom::Pose2;
use ambit_perception::kinect_planar::PlanarKinectFrame;
use serde::{Deserialize, Serialize};

/// Where the observation comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Condition {
    /// From the external camera's view of both robot and human, fused with odometry.
    Context,
    /// From the robot's own head camera only, with memory of the last sighting.
    NoContext,
}

impl Condition {
    /// Both conditions, context first.
    pub const BOTH: [Condition; 2] = [Condition::Context, Condition::NoContext];

    /// `"context"` or `"no_context"`.
    pub fn name(self) -> &'static str {
        match self {
            Condition::Context => "context",
            Condition::NoContext => "no_context",
        }
    }
}

/// The discrete visibility of the human (fuzzy terms of the learner).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Visibility {
    /// Seen in the latest frame (context: tracked by the external camera in a frame
    /// captured within `context_fresh_s`).
    Visible,
    /// Not seen since the episode began.
    NeverSeen,
    /// Seen before, not now; last seen on the left (bearing > 0 at the last sighting).
    LostLeft,
    /// Seen before, not now; last seen on the right (bearing <= 0 at the last sighting).
    LostRight,
}

impl Visibility {
    /// A stable index 0..4 (Visible, NeverSeen, LostLeft, LostRight) for tables.
    pub fn index(self) -> usize {
        match self {
            Visibility::Visible => 0,
            Visibility::NeverSeen => 1,
            Visibility::LostLeft => 2,
            Visibility::LostRight => 3,
        }
    }

    /// The inverse of [`Visibility::index`] (how a `HumanState.visible` carries it);
    /// `None` outside 0..4.
    pub fn from_index(index: u32) -> Option<Self> {
        match index {
            0 => Some(Visibility::Visible),
            1 => Some(Visibility::NeverSeen),
            2 => Some(Visibility::LostLeft),
            3 => Some(Visibility::LostRight),
            _ => None,
        }
    }

    fn lost(bearing_at_sighting: f64) -> Self {
        if bearing_at_sighting > 0.0 {
            Visibility::LostLeft
        } else {
            Visibility::LostRight
        }
    }
}

/// The learner's input, identical in shape for both conditions.
///
/// `distance` (m) and `bearing` (rad, 0 ahead, + left, in (-pi, pi]) are the best
/// current estimate: measured when `Visible`; when lost, the last estimate re-projected
/// through the robot's odometry since then (so they move as the robot turns and walks);
/// when `NeverSeen`, the placeholders [`Observation::NEVER_SEEN_DISTANCE`] and 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Distance to the human, m.
    pub distance: f64,
    /// Bearing of the human, rad.
    pub bearing: f64,
    /// Visibility state.
    pub visibility: Visibility,
    /// Time since the human was last seen, s (0 when visible; episode time when never
    /// seen).
    pub since_seen_s: f64,
    /// Episode time, s.
    pub time_s: f64,
}

impl Observation {
    /// The distance reported before any sighting, m (beyond the 4 m task range).
    pub const NEVER_SEEN_DISTANCE: f64 = 5.0;

    /// The context condition's observation: the robot's own camera while it sees the
    /// human (`own` visible), the shared external-camera `context` otherwise. Context
    /// widens the field of view; it does not replace the robot's eyes, which are the
    /// more precise at close range, where stopping and facing are judged.
    pub fn own_else_context(own: Observation, context: Observation) -> Observation {
        if own.visibility == Visibility::Visible {
            own
        } else {
            context
        }
    }

    /// The observation of a human last sighted `since_s` ago at `distance` (m) and
    /// `bearing` (rad, current estimate): `Visible` within `fresh_s` (remembering the
    /// bearing in `bearing_at_sighting`), else lost on the side it was last seen.
    pub(crate) fn of_sighting(
        distance: f64,
        bearing: f64,
        since_s: f64,
        fresh_s: f64,
        bearing_at_sighting: &mut f64,
        time_s: f64,
    ) -> Self {
        let visible = since_s <= fresh_s + 1e-9;
        if visible {
            *bearing_at_sighting = bearing;
        }
        Self {
            distance,
            bearing,
            visibility: if visible {
                Visibility::Visible
            } else {
                Visibility::lost(*bearing_at_sighting)
            },
            since_seen_s: if visible { 0.0 } else { since_s },
            time_s,
        }
    }

    /// Nothing known of the human yet at `time_s` (s): "never seen", at the far
    /// sentinel distance, straight ahead.
    pub(crate) fn never_seen(time_s: f64) -> Self {
        Self {
            distance: Self::NEVER_SEEN_DISTANCE,
            bearing: 0.0,
            visibility: Visibility::NeverSeen,
            since_seen_s: time_s,
            time_s,
        }
    }
}

/// No context: the head camera's sightings, remembered as a point in the odometry
/// frame so that the estimate follows the robot's own (drifting) motion.
#[derive(Debug, Clone, Copy, Default)]
pub struct OwnCameraTracker {
    last: Option<Memory>,
}

#[derive(Debug, Clone, Copy)]
struct Memory {
    point_odom: [f64; 2],
    bearing_at_sighting: f64,
    t_seen: f64,
}

impl OwnCameraTracker {
    /// Forgets everything (episode start).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// The observation at `time_s` given this frame's sighting (if any) and the current
    /// odometry pose.
    pub fn update(
        &mut self,
        time_s: f64,
        sighting: Option<Sighting>,
        odometry: Pose2,
    ) -> Observation {
        if let Some(s) = sighting {
            let local = [s.distance * s.bearing.cos(), s.distance * s.bearing.sin()];
            self.last = Some(Memory {
                point_odom: odometry.to_parent(local),
                bearing_at_sighting: s.bearing,
                t_seen: time_s,
            });
            return Observation {
                distance: s.distance,
                bearing: s.bearing,
                visibility: Visibility::Visible,
                since_seen_s: 0.0,
                time_s,
            };
        }
        match self.last {
            None => Observation::never_seen(time_s),
            Some(m) => {
                let (distance, bearing) = odometry.range_bearing(m.point_odom);
                Observation {
                    distance,
                    bearing,
                    visibility: Visibility::lost(m.bearing_at_sighting),
                    since_seen_s: time_s - m.t_seen,
                    time_s,
                }
            }
        }
    }
}

/// Context: what pose fusion would give from the external camera, as a light
/// complementary filter (a stand-in for the fusion actor's EKF). The robot's map pose
/// is `map_T_odom ⊕ odometry`; each Kinect fix corrects the pose predicted for its
/// capture time (`map_T_odom ⊕ odometry_at_capture`, so the 50 ms latency is
/// compensated exactly) a fraction `robot_gain` toward the fix. The human's position is
/// smoothed with `human_gain` per frame, and reset on re-acquisition.
#[derive(Debug, Clone, Copy)]
pub struct ContextFusion {
    robot_gain: f64,
    human_gain: f64,
    map_t_odom: Option<Pose2>,
    human: Option<([f64; 2], f64)>,
    bearing_at_sighting: f64,
}

impl ContextFusion {
    /// A filter with per-frame gains in (0, 1] (1 = take each fix as is).
    pub fn new(robot_gain: f64, human_gain: f64) -> Self {
        Self {
            robot_gain,
            human_gain,
            map_t_odom: None,
            human: None,
            bearing_at_sighting: 0.0,
        }
    }

    /// Forgets everything (episode start).
    pub fn reset(&mut self) {
        *self = Self::new(self.robot_gain, self.human_gain);
    }

    /// Takes in one delivered frame.
    pub fn ingest(&mut self, frame: &PlanarKinectFrame, fresh_s: f64) {
        let odo = frame.odometry_at_capture;
        if let Some(fix) = frame.robot {
            let corrected = match self.map_t_odom {
                None => fix,
                Some(m) => m.compose(&odo).blend_toward(&fix, self.robot_gain),
            };
            self.map_t_odom = Some(corrected.compose(&odo.inverse()));
        }
        if let Some(h) = frame.human {
            let smoothed = match self.human {
                Some((p, t)) if frame.t_capture - t <= fresh_s + 1e-9 => {
                    let k = self.human_gain;
                    [p[0] + k * (h[0] - p[0]), p[1] + k * (h[1] - p[1])]
                }
                _ => h,
            };
            self.human = Some((smoothed, frame.t_capture));
        }
    }

    /// The fused robot pose in the map frame at the current odometry pose.
    pub fn robot_pose(&self, odometry: Pose2) -> Option<Pose2> {
        self.map_t_odom.map(|m| m.compose(&odometry))
    }

    /// The observation at `time_s`: `Visible` if the human was in a frame captured
    /// within `fresh_s` and the robot has been localised at least once.
    pub fn observe(&mut self, time_s: f64, odometry: Pose2, fresh_s: f64) -> Observation {
        let (Some(robot), Some((human, t_seen))) = (self.robot_pose(odometry), self.human) else {
            return Observation::never_seen(time_s);
        };
        let (distance, bearing) = robot.range_bearing(human);
        Observation::of_sighting(
            distance,
            bearing,
            time_s - t_seen,
            fresh_s,
            &mut self.bearing_at_sighting,
            time_s,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visibility_indices_round_trip_and_others_are_refused() {
        for v in [
            Visibility::Visible,
            Visibility::NeverSeen,
            Visibility::LostLeft,
            Visibility::LostRight,
        ] {
            assert_eq!(Visibility::from_index(v.index() as u32), Some(v));
        }
        assert_eq!(Visibility::from_index(4), None);
    }
}
