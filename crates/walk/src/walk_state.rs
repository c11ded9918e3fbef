//! What one tick of the [`WalkEngine`] produces: [`WalkState`] (CoM, ZMP, feet, support
//! phase), its [`SupportPhase`] and the desired [`TorsoPose`].
//!
//! [`WalkEngine`]: super::WalkEngine

use super::footstep::Footstep;
use super::support::{Foot, SupportPolygon};
use super::swing::FootPose;

/// Which feet carry the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum SupportPhase {
    /// Both feet on the ground.
    Double,
    /// Only the left foot on the ground (the right swings).
    Left,
    /// Only the right foot on the ground (the left swings).
    Right,
}

/// Desired torso pose for the balancer/IK: position of the CoM (m) and orientation
/// (rad, roll-pitch-yaw); roll and pitch are TorsoWx/TorsoWy.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct TorsoPose {
    /// CoM position `[x, y, z]` in the world frame (m).
    pub position: [f64; 3],
    /// Roll about x (rad).
    pub roll: f64,
    /// Pitch about y (rad).
    pub pitch: f64,
    /// Yaw about z (rad): the mean heading of the feet.
    pub yaw: f64,
}

impl TorsoPose {
    /// Orientation as a unit quaternion `[x, y, z, w]` from roll, pitch, yaw applied
    /// as `Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn orientation_quat(&self) -> [f64; 4] {
        let (sr, cr) = (0.5 * self.roll).sin_cos();
        let (sp, cp) = (0.5 * self.pitch).sin_cos();
        let (sy, cy) = (0.5 * self.yaw).sin_cos();
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    }
}

/// Everything one tick produces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkState {
    /// Ticks done.
    pub tick: u64,
    /// Engine time (s) of this state.
    pub time_s: f64,
    /// Support phase.
    pub phase: SupportPhase,
    /// CoM position `[x, y, z]` (m); z is the constant LIPM height.
    pub com: [f64; 3],
    /// CoM velocity (m/s).
    pub com_velocity: [f64; 3],
    /// CoM acceleration (m/s²).
    pub com_acceleration: [f64; 3],
    /// ZMP of the cart-table model (m).
    pub zmp: [f64; 2],
    /// ZMP reference at this time (m).
    pub zmp_reference: [f64; 2],
    /// Left foot pose (sole height z > 0 while swinging).
    pub left: FootPose,
    /// Right foot pose.
    pub right: FootPose,
    /// Desired torso (CoM) pose.
    pub torso: TorsoPose,
    /// Support polygon of the feet in contact.
    pub support: SupportPolygon,
    /// Signed ZMP margin to the support polygon (m), positive inside.
    pub support_margin: f64,
    /// The fall predicate: ZMP outside the support polygon.
    pub falling: bool,
    /// The step in progress, if walking.
    pub step: Option<Footstep>,
}

impl WalkState {
    /// Whether `foot` bears weight (stance) in this state.
    pub fn in_contact(&self, foot: Foot) -> bool {
        match self.phase {
            SupportPhase::Double => true,
            SupportPhase::Left => foot == Foot::Left,
            SupportPhase::Right => foot == Foot::Right,
        }
    }
}
