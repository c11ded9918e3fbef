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
use super::kinematics::Kinematics;
use super::model::RobotModel;
use super::plan_target::{PlanFoot, PlanTarget};
use super::se3::{Se3Spline, SpeedLimits};
use super::stance::base_in_robot_frame;
use super::support::SoleRect;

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

/// The hula-hoop as a [`PlanTarget`] stream (what `balance.hula_hoop` publishes): the
/// torso on the motion's spline from where it stood at the start, both feet down where
/// they stood, in the robot frame of the start stance (odom).
#[derive(Debug, Clone)]
pub struct HulaTargets {
    spline: Se3Spline,
    /// Left and right sole poses at the start.
    feet: [Isometry3<f64>; 2],
}

impl HulaTargets {
    /// Starts `hula` at posture `q` (rad, one per dof of `model`, which needs `l_sole`
    /// and `r_sole`): the torso's pose in the robot frame of that stance is the start
    /// pose. `kin` is scratch.
    pub fn start(
        hula: &HulaHoop,
        model: &RobotModel,
        kin: &mut Kinematics,
        q: &[f64],
    ) -> Result<Self, BalanceError> {
        let (lsole, rsole) = (model.link_index("l_sole")?, model.link_index("r_sole")?);
        let base = base_in_robot_frame(model, kin, q, lsole, rsole)?;
        let feet = [*kin.pose(lsole), *kin.pose(rsole)];
        Ok(Self {
            spline: hula.spline(&base)?,
            feet,
        })
    }

    /// Duration of the motion, s.
    pub fn duration(&self) -> f64 {
        self.spline.duration()
    }

    /// The target asking for the torso pose of the path `t_s` s after the start (the
    /// start pose before, the end pose after); feet at their sole-box centres, in contact.
    pub fn target_at(&self, t_s: f64) -> PlanTarget {
        let (pose, _) = self.spline.sample(t_s);
        PlanTarget {
            torso_position: pose.translation.vector,
            torso_orientation: *pose.rotation.quaternion(),
            com: Vector3::zeros(),
            left_foot: sole_centre(&self.feet[0], &SoleRect::NAO_LEFT),
            right_foot: sole_centre(&self.feet[1], &SoleRect::NAO_RIGHT),
        }
    }
}

/// The plan's foot: the sole-box centre of `rect` at sole pose `p`, in contact.
fn sole_centre(p: &Isometry3<f64>, rect: &SoleRect) -> PlanFoot {
    let centre = Translation3::new(
        0.5 * (rect.x_min + rect.x_max),
        0.5 * (rect.y_min + rect.y_max),
        0.0,
    );
    let c = p * centre;
    PlanFoot {
        position: c.translation.vector,
        orientation: *c.rotation.quaternion(),
        contact: true,
    }
}
