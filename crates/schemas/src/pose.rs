//! A pose with uncertainty: position, orientation and a 6x6 covariance.

use crate::validate::{Validate, ValidationError, covariance6, unit_quat, vec3};
use crate::{Header, Quat, Vec3};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// A 6-DoF pose with covariance in the frame named by `header.frame`.
///
/// C layout (368 bytes, align 8):
/// ```c
/// struct ambit_Pose { ambit_Header header; ambit_Vec3 position; ambit_Quat orientation;
///                     double covariance[36]; };
/// ```
/// `position` in m; `orientation` a unit quaternion (scalar last) rotating the body
/// frame into the parent frame; `covariance` row-major over
/// `(x m, y m, z m, rot_x rad, rot_y rad, rot_z rad)` (the ROS `PoseWithCovariance`
/// order, rotations as small angles about the parent's fixed axes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::Pose")]
pub struct Pose {
    /// Common header.
    pub header: Header,
    /// Position, m.
    pub position: Vec3,
    /// Orientation, unit quaternion.
    pub orientation: Quat,
    /// 6x6 covariance, row-major, m^2 / m rad / rad^2.
    #[serde(with = "crate::serde_array")]
    pub covariance: [f64; 36],
}

crate::impl_message!(Pose, "ambit::Pose");

impl Default for Pose {
    /// All zeros (the orientation too: not a rotation until set).
    fn default() -> Self {
        Self {
            header: Header::default(),
            position: Vec3::default(),
            orientation: Quat::default(),
            covariance: [0.0; 36],
        }
    }
}

impl Pose {
    /// Covariance entry `(row, col)`, both in `0..6`.
    pub const fn cov(&self, row: usize, col: usize) -> f64 {
        self.covariance[row * 6 + col]
    }
}

impl Validate for Pose {
    fn validate(&self) -> Result<(), ValidationError> {
        vec3(&self.position, "position")?;
        unit_quat(&self.orientation, "orientation")?;
        covariance6(&self.covariance, "covariance")
    }
}
