//! Small geometric value types shared by the messages: vectors and quaternions in `f64`
//! (poses, odometry, targets) and `f32` (Kinect joints, which the sensor delivers as
//! single precision).

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// A 3-vector, `f64` (units given by the field that holds it: m, m/s, rad/s).
///
/// C layout (24 bytes, align 8): `struct ambit_Vec3 { double x, y, z; };`
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::Vec3")]
pub struct Vec3 {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

impl Vec3 {
    /// A vector from its components.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }
    /// The components as an array `[x, y, z]`.
    pub const fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
}

/// A quaternion `x i + y j + z k + w`, `f64`, Hamilton convention (scalar last, like
/// Kinect, ROS and Eigen's storage order).
///
/// C layout (32 bytes, align 8): `struct ambit_Quat { double x, y, z, w; };`
/// The all-zero default is *not* a rotation; use [`Quat::IDENTITY`].
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::Quat")]
pub struct Quat {
    /// i component.
    pub x: f64,
    /// j component.
    pub y: f64,
    /// k component.
    pub z: f64,
    /// Scalar component.
    pub w: f64,
}

impl Quat {
    /// The identity rotation.
    pub const IDENTITY: Quat = Quat {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// A quaternion from its components (scalar last).
    pub const fn new(x: f64, y: f64, z: f64, w: f64) -> Self {
        Self { x, y, z, w }
    }

    /// The rotation by `yaw` rad about +z.
    pub fn from_yaw(yaw: f64) -> Self {
        let (s, c) = (0.5 * yaw).sin_cos();
        Self {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }

    /// The rotation's yaw about +z, rad in (-pi, pi] (ZYX Euler convention).
    pub fn yaw(&self) -> f64 {
        let siny = 2.0 * (self.w * self.z + self.x * self.y);
        let cosy = 1.0 - 2.0 * (self.y * self.y + self.z * self.z);
        siny.atan2(cosy)
    }

    /// Euclidean norm (1 for a rotation).
    pub fn norm(&self) -> f64 {
        (self.x * self.x + self.y * self.y + self.z * self.z + self.w * self.w).sqrt()
    }
}

/// A 3-vector, `f32` (Kinect `CameraSpacePoint`, m).
///
/// C layout (12 bytes, align 4): `struct ambit_Vec3f { float x, y, z; };`
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::Vec3f")]
pub struct Vec3f {
    /// x component.
    pub x: f32,
    /// y component.
    pub y: f32,
    /// z component.
    pub z: f32,
}

impl Vec3f {
    /// A vector from its components.
    pub const fn new(x: f32, y: f32, z: f32) -> Self {
        Self { x, y, z }
    }
}

/// A quaternion, `f32`, scalar last (Kinect `Vector4` joint orientation).
///
/// C layout (16 bytes, align 4): `struct ambit_Quatf { float x, y, z, w; };`
/// Kinect reports all zeros for the leaf joints (head, hand tips, thumbs, feet), which
/// have no orientation; the zero default keeps that meaning.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::Quatf")]
pub struct Quatf {
    /// i component.
    pub x: f32,
    /// j component.
    pub y: f32,
    /// k component.
    pub z: f32,
    /// Scalar component.
    pub w: f32,
}

impl Quatf {
    /// The identity rotation.
    pub const IDENTITY: Quatf = Quatf {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// A quaternion from its components (scalar last).
    pub const fn new(x: f32, y: f32, z: f32, w: f32) -> Self {
        Self { x, y, z, w }
    }
}
