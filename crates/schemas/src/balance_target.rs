//! What the whole-body balancer should hold: torso pose, CoM and the feet.

use crate::validate::{Validate, ValidationError, unit_quat, vec3};
use crate::{Header, Quat, Vec3};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// One foot's target pose and contact.
///
/// C layout (64 bytes, align 8):
/// ```c
/// struct ambit_FootState { ambit_Vec3 position; ambit_Quat orientation;
///                          uint32_t contact; uint32_t reserved; };
/// ```
/// `position` m (sole centre), `orientation` unit quaternion, `contact` 1 when the foot
/// bears weight (stance: the QP fixes it), 0 when it swings.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::FootState")]
pub struct FootState {
    /// Sole-centre position, m.
    pub position: Vec3,
    /// Sole orientation, unit quaternion.
    pub orientation: Quat,
    /// 1 = in contact (stance), 0 = swing.
    pub contact: u32,
    /// Explicit padding, always 0.
    #[serde(skip)]
    pub reserved: u32,
}

impl FootState {
    /// Whether the foot is in contact.
    pub const fn in_contact(&self) -> bool {
        self.contact != 0
    }
}

/// Balancer target, all in the frame named by `header.frame` (normally
/// [`crate::Frame::Robot`]'s start pose or [`crate::Frame::Odom`]).
///
/// C layout (232 bytes, align 8):
/// ```c
/// struct ambit_BalanceTarget { ambit_Header header; ambit_Vec3 torso_position;
///                              ambit_Quat torso_orientation; ambit_Vec3 com;
///                              ambit_FootState left_foot; ambit_FootState right_foot; };
/// ```
/// Positions m, orientations unit quaternions; `com` is the desired centre of mass.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::BalanceTarget")]
pub struct BalanceTarget {
    /// Common header.
    pub header: Header,
    /// Torso position, m.
    pub torso_position: Vec3,
    /// Torso orientation, unit quaternion.
    pub torso_orientation: Quat,
    /// Desired centre of mass, m.
    pub com: Vec3,
    /// Left foot.
    pub left_foot: FootState,
    /// Right foot.
    pub right_foot: FootState,
}

crate::impl_message!(BalanceTarget, "ambit::BalanceTarget");

impl Validate for BalanceTarget {
    fn validate(&self) -> Result<(), ValidationError> {
        vec3(&self.torso_position, "torso_position")?;
        unit_quat(&self.torso_orientation, "torso_orientation")?;
        vec3(&self.com, "com")?;
        for (name, f) in [
            ("left_foot", &self.left_foot),
            ("right_foot", &self.right_foot),
        ] {
            vec3(&f.position, &format!("{name}.position"))?;
            unit_quat(&f.orientation, &format!("{name}.orientation"))?;
            if f.contact > 1 {
                return Err(ValidationError::Invalid {
                    field: format!("{name}.contact"),
                    reason: format!("is {}, expected 0 (swing) or 1 (stance)", f.contact),
                });
            }
        }
        if !self.left_foot.in_contact() && !self.right_foot.in_contact() {
            return Err(ValidationError::Invalid {
                field: "left_foot.contact, right_foot.contact".into(),
                reason: "both feet swing: a walking robot keeps at least one foot down".into(),
            });
        }
        Ok(())
    }
}
