//! Dead-reckoned robot motion in the odometry frame.

use crate::validate::{Validate, ValidationError, covariance6, unit_quat, vec3};
use crate::{Header, Quat, Vec3};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// The robot torso's pose in the odometry frame ([`crate::Frame::Odom`], fixed at
/// start, drifting) and its velocity in the torso frame.
///
/// C layout (416 bytes, align 8):
/// ```c
/// struct ambit_Odometry { ambit_Header header; ambit_Vec3 position; ambit_Quat orientation;
///                         ambit_Vec3 linear_velocity; ambit_Vec3 angular_velocity;
///                         double covariance[36]; };
/// ```
/// `position` m, `orientation` unit quaternion, `linear_velocity` m/s and
/// `angular_velocity` rad/s in the torso frame; `covariance` of the pose, row-major over
/// `(x, y, z, rot_x, rot_y, rot_z)` as in [`crate::Pose`].
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::Odometry")]
pub struct Odometry {
    /// Common header.
    pub header: Header,
    /// Torso position in the odometry frame, m.
    pub position: Vec3,
    /// Torso orientation in the odometry frame, unit quaternion.
    pub orientation: Quat,
    /// Linear velocity in the torso frame, m/s.
    pub linear_velocity: Vec3,
    /// Angular velocity in the torso frame, rad/s.
    pub angular_velocity: Vec3,
    /// Pose covariance, row-major 6x6.
    #[serde(with = "crate::serde_array")]
    pub covariance: [f64; 36],
}

crate::impl_message!(Odometry, "ambit::Odometry");

impl Default for Odometry {
    /// All zeros (the orientation too: not a rotation until set).
    fn default() -> Self {
        Self {
            header: Header::default(),
            position: Vec3::default(),
            orientation: Quat::default(),
            linear_velocity: Vec3::default(),
            angular_velocity: Vec3::default(),
            covariance: [0.0; 36],
        }
    }
}

impl Validate for Odometry {
    fn validate(&self) -> Result<(), ValidationError> {
        vec3(&self.position, "position")?;
        unit_quat(&self.orientation, "orientation")?;
        vec3(&self.linear_velocity, "linear_velocity")?;
        vec3(&self.angular_velocity, "angular_velocity")?;
        covariance6(&self.covariance, "covariance")
    }
}
