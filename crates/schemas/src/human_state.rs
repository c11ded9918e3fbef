//! Where the human demonstrator is, in the map and relative to the robot.

use crate::validate::{Validate, ValidationError, all_finite, finite, vec3};
use crate::{Header, Vec3};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// The human (Kinect SpineBase, facing from the shoulders) in the map frame, and as the
/// robot sees it.
///
/// C layout (168 bytes, align 8):
/// ```c
/// struct ambit_HumanState { ambit_Header header; uint64_t tracking_id; ambit_Vec3 position;
///     double heading; double distance; double bearing; double position_covariance[9];
///     double heading_variance; uint32_t visible; uint32_t reserved; };
/// ```
/// `position` m in the map frame; `heading` rad, the direction the person faces, about
/// +z from map +x; `distance` m from the robot's torso to the person in the ground plane;
/// `bearing` rad, the person's direction in the robot's frame (0 ahead, + to the left),
/// in (-pi, pi]; `position_covariance` row-major 3x3, m^2; `heading_variance` rad^2;
/// `visible` 1 when the latest skeleton tracked the person.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::HumanState")]
pub struct HumanState {
    /// Common header.
    pub header: Header,
    /// Kinect tracking id of the person.
    pub tracking_id: u64,
    /// Position in the map frame, m.
    pub position: Vec3,
    /// Facing direction, rad about +z from map +x.
    pub heading: f64,
    /// Ground-plane distance from the robot, m.
    pub distance: f64,
    /// Direction in the robot's frame, rad (0 ahead, + left).
    pub bearing: f64,
    /// Position covariance, row-major 3x3, m^2.
    pub position_covariance: [f64; 9],
    /// Heading variance, rad^2.
    pub heading_variance: f64,
    /// 1 when seen in the latest skeleton, else 0.
    pub visible: u32,
    /// Explicit padding, always 0.
    #[serde(skip)]
    pub reserved: u32,
}

crate::impl_message!(HumanState, "ambit::HumanState");

impl Validate for HumanState {
    fn validate(&self) -> Result<(), ValidationError> {
        vec3(&self.position, "position")?;
        finite(self.heading, || "heading".into())?;
        finite(self.distance, || "distance".into())?;
        finite(self.bearing, || "bearing".into())?;
        all_finite(&self.position_covariance, "position_covariance")?;
        finite(self.heading_variance, || "heading_variance".into())?;
        if self.visible > 1 {
            return Err(ValidationError::Invalid {
                field: "visible".into(),
                reason: format!("is {}, expected 0 or 1", self.visible),
            });
        }
        Ok(())
    }
}
