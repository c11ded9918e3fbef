//! What a physical body senses beyond its joints: the torso IMU, the foot contacts (NAO's
//! eight FSRs), and a simulator's ground truth.

use crate::validate::{Validate, ValidationError, all_finite, unit_quat, vec3};
use crate::{Header, Quat, Vec3};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// The torso IMU: accelerometer, gyrometer and the attitude NAO derives from them.
///
/// C layout (88 bytes, align 8):
/// ```c
/// struct ambit_ImuState { ambit_Header header; ambit_Vec3 accelerometer;
///                         ambit_Vec3 gyrometer; double angle[2]; };
/// ```
/// `accelerometer` specific force in the torso frame, m/s^2 (+9.81 on z standing still);
/// `gyrometer` angular velocity in the torso frame, rad/s; `angle` torso roll and pitch,
/// rad (NAOqi's `AngleX`, `AngleY`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::ImuState")]
pub struct ImuState {
    /// Common header.
    pub header: Header,
    /// Specific force in the torso frame, m/s^2.
    pub accelerometer: Vec3,
    /// Angular velocity in the torso frame, rad/s.
    pub gyrometer: Vec3,
    /// Torso roll, pitch, rad.
    pub angle: [f64; 2],
}

crate::impl_message!(ImuState, "ambit::ImuState");

impl Validate for ImuState {
    fn validate(&self) -> Result<(), ValidationError> {
        vec3(&self.accelerometer, "accelerometer")?;
        vec3(&self.gyrometer, "gyrometer")?;
        all_finite(&self.angle, "angle")
    }
}

/// NAO's foot contacts: eight FSR forces and the CoP of each foot computed from them.
///
/// C layout (152 bytes, align 8):
/// ```c
/// struct ambit_FootContacts { ambit_Header header; double fsr[8]; double cop[4];
///                             double normal_force[2]; double total_normal_force;
///                             uint32_t loaded[2]; };
/// ```
/// `fsr` N: left foot FrontLeft, FrontRight, RearLeft, RearRight, then the right foot's;
/// `cop` m: left (x, y) then right (x, y), each in its sole frame, 0 when the foot is not
/// `loaded`; `normal_force` N per foot (sum of its FSRs); `total_normal_force` N;
/// `loaded` 1 when the foot carries at least 1 N (its CoP is defined), else 0.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::FootContacts")]
pub struct FootContacts {
    /// Common header.
    pub header: Header,
    /// FSR forces, N.
    pub fsr: [f64; 8],
    /// CoP per foot in its sole frame, m.
    pub cop: [f64; 4],
    /// Normal force per foot, N.
    pub normal_force: [f64; 2],
    /// Sum over both feet, N.
    pub total_normal_force: f64,
    /// 1 when the foot's CoP is defined.
    pub loaded: [u32; 2],
}

crate::impl_message!(FootContacts, "ambit::FootContacts");

impl Validate for FootContacts {
    fn validate(&self) -> Result<(), ValidationError> {
        all_finite(&self.fsr, "fsr")?;
        all_finite(&self.cop, "cop")?;
        all_finite(&self.normal_force, "normal_force")?;
        all_finite(&[self.total_normal_force], "total_normal_force")
    }
}

/// A simulator's ground truth about the body (world frame: z up, floor at z = 0).
///
/// C layout (136 bytes, align 8):
/// ```c
/// struct ambit_BodyTruth { ambit_Header header; ambit_Vec3 base_position;
///                          ambit_Quat base_orientation; ambit_Vec3 com; double zmp[2];
///                          double floor_normal_force; uint32_t zmp_valid; uint32_t fallen; };
/// ```
/// `base_position` m and `base_orientation` (unit quaternion) of the torso; `com` m;
/// `zmp` m, the CoP of the floor's contact forces (0 unless `zmp_valid`);
/// `floor_normal_force` N; `fallen` 1 once the body has fallen (judged by physics).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::BodyTruth")]
pub struct BodyTruth {
    /// Common header.
    pub header: Header,
    /// Torso position, m.
    pub base_position: Vec3,
    /// Torso orientation.
    pub base_orientation: Quat,
    /// Whole-body centre of mass, m.
    pub com: Vec3,
    /// ZMP on the floor, m.
    pub zmp: [f64; 2],
    /// Total normal force of the floor, N.
    pub floor_normal_force: f64,
    /// 1 when `zmp` is defined.
    pub zmp_valid: u32,
    /// 1 once the body has fallen.
    pub fallen: u32,
}

crate::impl_message!(BodyTruth, "ambit::BodyTruth");

impl Validate for BodyTruth {
    fn validate(&self) -> Result<(), ValidationError> {
        vec3(&self.base_position, "base_position")?;
        unit_quat(&self.base_orientation, "base_orientation")?;
        vec3(&self.com, "com")?;
        all_finite(&self.zmp, "zmp")?;
        all_finite(&[self.floor_normal_force], "floor_normal_force")
    }
}
