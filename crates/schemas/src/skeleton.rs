//! Kinect v2 body tracking: up to 6 bodies of 25 joints in Microsoft's `JointType`
//! order, in the camera frame ([`crate::Frame::Kinect`]: x left, y up, z forward, m).

use crate::validate::{Validate, ValidationError, finite};
use crate::{Header, Quatf, Vec3f};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Joints per Kinect v2 body.
pub const JOINT_COUNT: usize = 25;
/// Bodies a Kinect v2 tracks at once.
pub const MAX_BODIES: usize = 6;

/// Kinect v2 joint names, indexed by [`JointType`] (Microsoft's `JointType` order).
pub const KINECT_JOINT_NAMES: [&str; JOINT_COUNT] = [
    "SpineBase",
    "SpineMid",
    "Neck",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
    "SpineShoulder",
    "HandTipLeft",
    "ThumbLeft",
    "HandTipRight",
    "ThumbRight",
];

/// Kinect v2 joints, with Microsoft's `JointType` values (the index into
/// [`Body::joints`]).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[allow(missing_docs)]
pub enum JointType {
    SpineBase = 0,
    SpineMid = 1,
    Neck = 2,
    Head = 3,
    ShoulderLeft = 4,
    ElbowLeft = 5,
    WristLeft = 6,
    HandLeft = 7,
    ShoulderRight = 8,
    ElbowRight = 9,
    WristRight = 10,
    HandRight = 11,
    HipLeft = 12,
    KneeLeft = 13,
    AnkleLeft = 14,
    FootLeft = 15,
    HipRight = 16,
    KneeRight = 17,
    AnkleRight = 18,
    FootRight = 19,
    SpineShoulder = 20,
    HandTipLeft = 21,
    ThumbLeft = 22,
    HandTipRight = 23,
    ThumbRight = 24,
}

impl JointType {
    /// Every joint, in index order.
    pub const ALL: [JointType; JOINT_COUNT] = {
        use JointType::*;
        [
            SpineBase,
            SpineMid,
            Neck,
            Head,
            ShoulderLeft,
            ElbowLeft,
            WristLeft,
            HandLeft,
            ShoulderRight,
            ElbowRight,
            WristRight,
            HandRight,
            HipLeft,
            KneeLeft,
            AnkleLeft,
            FootLeft,
            HipRight,
            KneeRight,
            AnkleRight,
            FootRight,
            SpineShoulder,
            HandTipLeft,
            ThumbLeft,
            HandTipRight,
            ThumbRight,
        ]
    };

    /// Index into [`Body::joints`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Microsoft's name for the joint (`"SpineBase"`).
    pub const fn name(self) -> &'static str {
        KINECT_JOINT_NAMES[self as usize]
    }

    /// The joint for an index, `None` past 24.
    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }

    /// The joint for Microsoft's name, `None` if unknown.
    pub fn from_name(name: &str) -> Option<Self> {
        KINECT_JOINT_NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| Self::ALL[i])
    }
}

/// Kinect's per-joint tracking state, with Microsoft's `TrackingState` values.
#[repr(u32)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TrackingState {
    /// Not seen and not estimated (the position is meaningless).
    #[default]
    NotTracked = 0,
    /// Not seen (occluded) but estimated from neighbouring joints.
    Inferred = 1,
    /// Seen.
    Tracked = 2,
}

impl TrackingState {
    /// The state for a raw value, `None` if unknown.
    pub const fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::NotTracked),
            1 => Some(Self::Inferred),
            2 => Some(Self::Tracked),
            _ => None,
        }
    }
}

/// One joint of one body.
///
/// C layout (32 bytes, align 4):
/// ```c
/// struct ambit_Joint { ambit_Vec3f position; ambit_Quatf orientation; uint32_t tracking; };
/// ```
/// `position` in m, camera frame; `orientation` the joint's absolute orientation
/// (zeros for leaf joints); `tracking` a [`TrackingState`] value (raw, since the bytes
/// may come from another language: read it with [`Joint::tracking_state`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::Joint")]
pub struct Joint {
    /// Position, m, camera frame.
    pub position: Vec3f,
    /// Absolute orientation, scalar last (zeros when the sensor gives none).
    pub orientation: Quatf,
    /// Raw [`TrackingState`] value.
    pub tracking: u32,
}

impl Joint {
    /// The tracking state, `None` if the raw value is unknown.
    pub const fn tracking_state(&self) -> Option<TrackingState> {
        TrackingState::from_u32(self.tracking)
    }
}

/// One tracked person.
///
/// C layout (816 bytes, align 8):
/// ```c
/// struct ambit_Body { uint64_t tracking_id; uint32_t tracked; uint32_t reserved;
///                     ambit_Joint joints[25]; };
/// ```
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::Body")]
pub struct Body {
    /// Kinect's tracking id, stable while the person stays in view.
    pub tracking_id: u64,
    /// 1 when the body is tracked, 0 otherwise.
    pub tracked: u32,
    /// Explicit padding, always 0.
    #[serde(skip)]
    pub reserved: u32,
    /// Joints in [`JointType`] order.
    pub joints: [Joint; JOINT_COUNT],
}

impl Body {
    /// The joint `j`.
    pub const fn joint(&self, j: JointType) -> &Joint {
        &self.joints[j as usize]
    }
    /// Whether the body is tracked.
    pub const fn is_tracked(&self) -> bool {
        self.tracked != 0
    }
}

/// A Kinect v2 body frame: up to 6 bodies, the first `body_count` meaningful.
///
/// C layout (4928 bytes, align 8):
/// ```c
/// struct ambit_Skeleton { ambit_Header header; uint32_t body_count; uint32_t reserved;
///                         ambit_Body bodies[6]; };
/// ```
/// `header.frame` is normally [`crate::Frame::Kinect`]. Offsets are pinned in
/// `crates/schemas/tests/schemas/layout.rs`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::Skeleton")]
pub struct Skeleton {
    /// Common header.
    pub header: Header,
    /// Number of meaningful entries of `bodies` (at most 6).
    pub body_count: u32,
    /// Explicit padding, always 0.
    #[serde(skip)]
    pub reserved: u32,
    /// The bodies; entries at and after `body_count` are zero.
    pub bodies: [Body; MAX_BODIES],
}

crate::impl_message!(Skeleton, "ambit::Skeleton");

impl Skeleton {
    /// The meaningful bodies (`bodies[..body_count]`, clamped to 6).
    pub fn bodies(&self) -> &[Body] {
        &self.bodies[..(self.body_count as usize).min(MAX_BODIES)]
    }
}

impl Validate for Skeleton {
    fn validate(&self) -> Result<(), ValidationError> {
        if self.body_count as usize > MAX_BODIES {
            return Err(ValidationError::OutOfRange {
                field: "body_count".into(),
                value: f64::from(self.body_count),
                min: 0.0,
                max: MAX_BODIES as f64,
                unit: "bodies",
            });
        }
        for (b, body) in self.bodies().iter().enumerate() {
            if body.tracked > 1 {
                return Err(ValidationError::Invalid {
                    field: format!("bodies[{b}].tracked"),
                    reason: format!("is {}, expected 0 or 1", body.tracked),
                });
            }
            for (j, joint) in body.joints.iter().enumerate() {
                let name = KINECT_JOINT_NAMES[j];
                if joint.tracking_state().is_none() {
                    return Err(ValidationError::Invalid {
                        field: format!("bodies[{b}].joints[{j}] ({name}).tracking"),
                        reason: format!(
                            "is {}, expected 0 NotTracked, 1 Inferred or 2 Tracked",
                            joint.tracking
                        ),
                    });
                }
                let p = &joint.position;
                let q = &joint.orientation;
                for (c, v) in [
                    ("position.x", p.x),
                    ("position.y", p.y),
                    ("position.z", p.z),
                    ("orientation.x", q.x),
                    ("orientation.y", q.y),
                    ("orientation.z", q.z),
                    ("orientation.w", q.w),
                ] {
                    finite(f64::from(v), || {
                        format!("bodies[{b}].joints[{j}] ({name}).{c}")
                    })?;
                }
            }
        }
        Ok(())
    }
}
