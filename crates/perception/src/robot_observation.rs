//! The robot as the external Kinect sees it: its torso pose in the Kinect frame, with
//! the measurement's covariance.

use ambit_geom::glam::{DQuat, DVec3};

/// The robot torso's pose in the Kinect's camera frame (x left, y up, z forward).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotObservation {
    /// Torso position, m.
    pub position: DVec3,
    /// Torso orientation, a unit quaternion rotating the torso frame into the camera's.
    pub orientation: DQuat,
    /// Covariance, row-major 6x6 over `(x m, y m, z m, rot_x rad, rot_y rad, rot_z rad)`
    /// (rotations as small angles about the camera's axes).
    pub covariance: [f64; 36],
}

impl Default for RobotObservation {
    /// At the camera, unrotated, with zero covariance.
    fn default() -> Self {
        Self {
            position: DVec3::ZERO,
            orientation: DQuat::IDENTITY,
            covariance: [0.0; 36],
        }
    }
}

impl RobotObservation {
    /// Covariance entry `(row, col)`, both in `0..6`.
    pub const fn cov(&self, row: usize, col: usize) -> f64 {
        self.covariance[row * 6 + col]
    }
}
