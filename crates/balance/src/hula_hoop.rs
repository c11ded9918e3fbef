//! `HulaHoop`: the NAO hula-hoop torso motion (paper section IV.C, NAO's example).
//!
//! Checkpoints relative to the start pose: 1 forward / bend backward (+dx, RotY(-dwy)),
//! 2 right / bend left (-dy, RotX(-dwx)), 3 backward / bend forward (-dx, RotY(+dwy)),
//! 4 left / bend right (+dy, RotX(+dwx)); path 1,2,3,4,1,2,3,4,1,start, one move each
//! `move_s`. Offsets are world-axis (robot frame) translations and rotations applied to
//! the start pose.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
use serde::Deserialize;

use super::error::BalanceError;
use super::se3::{Se3Spline, SpeedLimits};

/// Hula-hoop parameters (defaults are NAO's example).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct HulaHoop {
    /// Forward/backward torso offset, m.
    pub dx_m: f64,
    /// Lateral torso offset, m.
    pub dy_m: f64,
    /// Roll bend, rad.
    pub dwx_rad: f64,
    /// Pitch bend, rad.
    pub dwy_rad: f64,
    /// Duration of each move, s.
    pub move_s: f64,
    /// Linear speed limit of the torso path, m/s.
    pub max_linear_m_s: f64,
    /// Angular speed limit of the torso path, rad/s.
    pub max_angular_rad_s: f64,
}

impl Default for HulaHoop {
    fn default() -> Self {
        Self {
            dx_m: 0.03,
            dy_m: 0.03,
            dwx_rad: 8f64.to_radians(),
            dwy_rad: 8f64.to_radians(),
            move_s: 0.5,
            max_linear_m_s: 0.5,
            max_angular_rad_s: 2.0,
        }
    }
}

/// The path's checkpoint numbers, 0 = back to the start.
pub const HULA_PATH: [usize; 10] = [1, 2, 3, 4, 1, 2, 3, 4, 1, 0];

impl HulaHoop {
    /// Offset `[dx, dy, dz, wx, wy, wz]` of checkpoint `k` (1..=4; 0 = start).
    pub fn offset(&self, k: usize) -> Vector6<f64> {
        match k {
            1 => Vector6::new(self.dx_m, 0.0, 0.0, 0.0, -self.dwy_rad, 0.0),
            2 => Vector6::new(0.0, -self.dy_m, 0.0, -self.dwx_rad, 0.0, 0.0),
            3 => Vector6::new(-self.dx_m, 0.0, 0.0, 0.0, self.dwy_rad, 0.0),
            4 => Vector6::new(0.0, self.dy_m, 0.0, self.dwx_rad, 0.0, 0.0),
            _ => Vector6::zeros(),
        }
    }

    /// Checkpoint `k` as a world pose, given the start pose.
    pub fn checkpoint(&self, start: &Isometry3<f64>, k: usize) -> Isometry3<f64> {
        let o = self.offset(k);
        let rot = UnitQuaternion::from_scaled_axis(Vector3::new(o[3], o[4], o[5]));
        Isometry3::from_parts(
            Translation3::from(start.translation.vector + Vector3::new(o[0], o[1], o[2])),
            rot * start.rotation,
        )
    }

    /// The whole path as an SE(3) spline from `start` at rest.
    pub fn spline(&self, start: &Isometry3<f64>) -> Result<Se3Spline, BalanceError> {
        let waypoints: Vec<(Isometry3<f64>, f64)> = HULA_PATH
            .iter()
            .map(|&k| (self.checkpoint(start, k), self.move_s))
            .collect();
        Se3Spline::new(
            *start,
            Vector6::zeros(),
            &waypoints,
            SpeedLimits {
                linear_m_s: self.max_linear_m_s,
                angular_rad_s: self.max_angular_rad_s,
            },
        )
    }
}
