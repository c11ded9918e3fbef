//! Swing-foot trajectory: from lift-off to touch-down with a StepHeight apex.
//!
//! Horizontal position and yaw follow the minimum-jerk quintic
//! `s(τ) = 10τ³ - 15τ⁴ + 6τ⁵` (zero velocity and acceleration at both ends); height
//! follows `z(τ) = 64 h τ³ (1 - τ)³`, which peaks at `h` at mid-swing and has zero
//! velocity and acceleration at lift-off and touch-down.

use super::support::{Foot, sole_centre};
use ambit_geom::{Pose2, wrap_angle};

/// A foot pose in 3D: ground pose plus height of the sole above the ground (m).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct FootPose {
    /// Ground-plane pose of the ankle frame.
    pub pose: Pose2,
    /// Sole height above the ground (m); 0 in contact.
    pub z: f64,
}

impl FootPose {
    /// Sole-centre position `[x, y, z]` (m) of this foot (the point schemas'
    /// `FootState.position` names): the ankle pose moved to NAO's sole-box centre.
    pub fn sole_centre_position(&self, foot: Foot) -> [f64; 3] {
        let p = self.pose.to_parent(sole_centre(foot));
        [p[0], p[1], self.z]
    }

    /// Orientation as a unit quaternion `[x, y, z, w]` (a yaw about z; soles stay
    /// parallel to the ground).
    pub fn orientation_quat(&self) -> [f64; 4] {
        let (s, c) = (0.5 * self.pose.theta).sin_cos();
        [0.0, 0.0, s, c]
    }
}

/// One swing from `from` to `to` with apex `height` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingTrajectory {
    /// Lift-off pose.
    pub from: Pose2,
    /// Touch-down pose.
    pub to: Pose2,
    /// Apex height (m), StepHeight.
    pub height: f64,
}

impl SwingTrajectory {
    /// Foot pose at normalised swing time `tau` (clamped to [0, 1]).
    pub fn at(&self, tau: f64) -> FootPose {
        let t = tau.clamp(0.0, 1.0);
        let s = min_jerk(t);
        let dth = wrap_angle(self.to.theta - self.from.theta);
        let u = t * (1.0 - t);
        FootPose {
            pose: Pose2 {
                x: self.from.x + s * (self.to.x - self.from.x),
                y: self.from.y + s * (self.to.y - self.from.y),
                theta: wrap_angle(self.from.theta + s * dth),
            },
            z: 64.0 * self.height * u * u * u,
        }
    }
}

/// Minimum-jerk blend `10τ³ - 15τ⁴ + 6τ⁵` on [0, 1].
pub fn min_jerk(t: f64) -> f64 {
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn apex_and_end_points() {
        let s = SwingTrajectory {
            from: Pose2::new(0.0, 0.05, 0.0),
            to: Pose2::new(0.08, 0.05, 0.2),
            height: 0.02,
        };
        assert!((s.at(0.5).z - 0.02).abs() < 1e-15);
        assert!((s.at(0.5).pose.x - 0.04).abs() < 1e-15);
        assert_eq!(s.at(0.0).z, 0.0);
        assert_eq!(s.at(1.0).pose, s.to);
        // Zero velocity at both ends (central differences at the boundary).
        let h = 1e-5;
        assert!((s.at(h).pose.x - s.at(0.0).pose.x).abs() / h < 1e-8);
        assert!((s.at(1.0).z - s.at(1.0 - h).z).abs() / h < 1e-8);
    }
}
