//! What the robot knows of the human WITH context, from the pose fusion's outputs
//! (pure: no bus, no clock). [`ContextBelief`] turns the fused robot pose and the fused
//! human position into the learner's [`Observation`]; without context the robot uses
//! [`OwnCameraTracker`](super::observation::OwnCameraTracker) on its head camera instead.

use super::observation::Observation;
use ambit_geom::Pose2;

/// Context belief: `Visible` while the fused human was tracked within `fresh_s` and the
/// fused robot pose is localised (position SD at most `localised_sd_m`); after that
/// `LostLeft` / `LostRight` by the bearing at the last sighting, the distance and
/// bearing re-computed from the current fused pose; `NeverSeen` before any sighting
/// in the episode (or while the robot is not localised).
#[derive(Debug, Clone, Copy)]
pub struct ContextBelief {
    fresh_s: f64,
    localised_sd_m: f64,
    human: Option<([f64; 2], f64)>,
    bearing_at_sighting: f64,
}

impl ContextBelief {
    /// A belief with the freshness window (s) and the localisation bound (m).
    pub fn new(fresh_s: f64, localised_sd_m: f64) -> Self {
        Self {
            fresh_s,
            localised_sd_m,
            human: None,
            bearing_at_sighting: 0.0,
        }
    }

    /// Forgets the human (episode start).
    pub fn reset(&mut self) {
        *self = Self::new(self.fresh_s, self.localised_sd_m);
    }

    /// The observation at episode time `time_s` (s) from the fused robot pose and its
    /// position SD (m), if any, and the fused human position (map, m) if tracked now.
    pub fn update(
        &mut self,
        time_s: f64,
        robot: Option<(Pose2, f64)>,
        human_tracked: Option<[f64; 2]>,
    ) -> Observation {
        if let Some(h) = human_tracked {
            self.human = Some((h, time_s));
        }
        let robot = robot.filter(|(_, sd)| *sd <= self.localised_sd_m);
        let (Some((robot, _)), Some((human, t_seen))) = (robot, self.human) else {
            return Observation::never_seen(time_s);
        };
        let (distance, bearing) = robot.range_bearing(human);
        Observation::of_sighting(
            distance,
            bearing,
            time_s - t_seen,
            self.fresh_s,
            &mut self.bearing_at_sighting,
            time_s,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observation::Visibility;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn visible_then_lost_on_the_side_last_seen_and_never_seen_until_localised() {
        let mut b = ContextBelief::new(0.25, 0.3);
        // Human tracked, robot not localised yet (SD 2 m): never seen.
        let o = b.update(0.0, Some((Pose2::default(), 2.0)), Some([0.0, 2.0]));
        assert_eq!(o.visibility, Visibility::NeverSeen);
        // Localised at the origin facing +x: the human at (0, 2) is 2 m on the left.
        let o = b.update(0.02, Some((Pose2::default(), 0.05)), Some([0.0, 2.0]));
        assert_eq!(o.visibility, Visibility::Visible);
        assert!((o.distance - 2.0).abs() < 1e-12 && (o.bearing - FRAC_PI_2).abs() < 1e-12);
        // Not tracked for 0.2 s: still fresh; for 0.3 s: lost left, the bearing
        // following the robot's turn (facing +y now: the human straight ahead).
        assert_eq!(
            b.update(0.22, Some((Pose2::default(), 0.05)), None)
                .visibility,
            Visibility::Visible
        );
        let turned = Pose2::new(0.0, 0.0, FRAC_PI_2);
        let o = b.update(0.32, Some((turned, 0.05)), None);
        assert_eq!(o.visibility, Visibility::LostLeft);
        assert!(o.bearing.abs() < 1e-12 && (o.since_seen_s - 0.3).abs() < 1e-12);
        b.reset();
        let o = b.update(0.0, Some((turned, 0.05)), None);
        assert_eq!(o.visibility, Visibility::NeverSeen);
        assert_eq!(o.distance, Observation::NEVER_SEEN_DISTANCE);
    }
}
