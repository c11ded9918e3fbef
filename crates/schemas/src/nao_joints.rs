//! NAO H25 V5.0 joints: one const table of the 26 joint slots (25 DoF plus
//! RHipYawPitch, which mimics LHipYawPitch), and the joint-space messages.

use crate::Header;
use crate::validate::{Validate, ValidationError, finite, in_range};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Joint slots in [`JointState`] and [`JointTargets`].
pub const NAO_JOINT_COUNT: usize = 26;

/// One NAO joint's facts (from the BSD-licensed `nao_description` V5.0 URDF).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NaoJointSpec {
    /// NAOqi name (`"LHipYawPitch"`).
    pub name: &'static str,
    /// Lower position limit, rad (for LHand/RHand: opening fraction, 0 = closed).
    pub lower: f64,
    /// Upper position limit, rad (hands: 1 = open).
    pub upper: f64,
    /// Velocity limit, rad/s.
    pub max_velocity: f64,
    /// Effort limit, N m.
    pub max_effort: f64,
    /// Slot of the joint this one mimics (RHipYawPitch follows LHipYawPitch).
    pub mimic: Option<usize>,
}

/// The 26 joint slots, in the order of NAO V5.0's URDF joint table (`nao_v50_joints.tsv`:
/// head, left leg, right leg, left arm, right arm). Index = slot in the arrays of
/// [`JointState`] and [`JointTargets`].
#[rustfmt::skip]
pub const NAO_JOINTS: [NaoJointSpec; NAO_JOINT_COUNT] = [
    NaoJointSpec { name: "HeadYaw", lower: -2.08567, upper: 2.08567, max_velocity: 8.26797, max_effort: 1.547, mimic: None },
    NaoJointSpec { name: "HeadPitch", lower: -0.671952, upper: 0.514872, max_velocity: 7.19407, max_effort: 1.532, mimic: None },
    NaoJointSpec { name: "LHipYawPitch", lower: -1.14529, upper: 0.740718, max_velocity: 4.16174, max_effort: 3.348, mimic: None },
    NaoJointSpec { name: "LHipRoll", lower: -0.379435, upper: 0.79046, max_velocity: 4.16174, max_effort: 3.348, mimic: None },
    NaoJointSpec { name: "LHipPitch", lower: -1.53589, upper: 0.48398, max_velocity: 6.40239, max_effort: 3.023, mimic: None },
    NaoJointSpec { name: "LKneePitch", lower: -0.0923279, upper: 2.11255, max_velocity: 6.40239, max_effort: 3.023, mimic: None },
    NaoJointSpec { name: "LAnklePitch", lower: -1.18944, upper: 0.922581, max_velocity: 6.40239, max_effort: 3.023, mimic: None },
    NaoJointSpec { name: "LAnkleRoll", lower: -0.397761, upper: 0.768992, max_velocity: 4.16174, max_effort: 3.348, mimic: None },
    NaoJointSpec { name: "RHipYawPitch", lower: -1.14529, upper: 0.740718, max_velocity: 4.16174, max_effort: 3.348, mimic: Some(2) },
    NaoJointSpec { name: "RHipRoll", lower: -0.79046, upper: 0.379435, max_velocity: 4.16174, max_effort: 3.348, mimic: None },
    NaoJointSpec { name: "RHipPitch", lower: -1.53589, upper: 0.48398, max_velocity: 6.40239, max_effort: 3.0226, mimic: None },
    NaoJointSpec { name: "RKneePitch", lower: -0.0923279, upper: 2.11255, max_velocity: 6.40239, max_effort: 3.0226, mimic: None },
    NaoJointSpec { name: "RAnklePitch", lower: -1.1863, upper: 0.932006, max_velocity: 6.40239, max_effort: 3.0226, mimic: None },
    NaoJointSpec { name: "RAnkleRoll", lower: -0.768992, upper: 0.397761, max_velocity: 4.16174, max_effort: 3.348, mimic: None },
    NaoJointSpec { name: "LShoulderPitch", lower: -2.08567, upper: 2.08567, max_velocity: 8.26797, max_effort: 1.329, mimic: None },
    NaoJointSpec { name: "LShoulderRoll", lower: -0.314159, upper: 1.32645, max_velocity: 7.19407, max_effort: 1.7835, mimic: None },
    NaoJointSpec { name: "LElbowYaw", lower: -2.08567, upper: 2.08567, max_velocity: 8.26797, max_effort: 1.547, mimic: None },
    NaoJointSpec { name: "LElbowRoll", lower: -1.54462, upper: -0.0349066, max_velocity: 7.19407, max_effort: 1.532, mimic: None },
    NaoJointSpec { name: "LWristYaw", lower: -1.82387, upper: 1.82387, max_velocity: 24.6229, max_effort: 0.4075, mimic: None },
    NaoJointSpec { name: "LHand", lower: 0.0, upper: 1.0, max_velocity: 8.33, max_effort: 0.292, mimic: None },
    NaoJointSpec { name: "RShoulderPitch", lower: -2.08567, upper: 2.08567, max_velocity: 8.26797, max_effort: 1.329, mimic: None },
    NaoJointSpec { name: "RShoulderRoll", lower: -1.32645, upper: 0.314159, max_velocity: 7.19407, max_effort: 1.783, mimic: None },
    NaoJointSpec { name: "RElbowYaw", lower: -2.08567, upper: 2.08567, max_velocity: 8.26797, max_effort: 1.547, mimic: None },
    NaoJointSpec { name: "RElbowRoll", lower: 0.0349066, upper: 1.54462, max_velocity: 7.19407, max_effort: 1.532, mimic: None },
    NaoJointSpec { name: "RWristYaw", lower: -1.82387, upper: 1.82387, max_velocity: 24.6229, max_effort: 0.4075, mimic: None },
    NaoJointSpec { name: "RHand", lower: 0.0, upper: 1.0, max_velocity: 8.33, max_effort: 0.292, mimic: None },
];

/// The slot of a joint by NAOqi name, `None` if unknown.
pub fn nao_joint_index(name: &str) -> Option<usize> {
    NAO_JOINTS.iter().position(|j| j.name == name)
}

/// Measured joint state of the robot (sensors), in [`NAO_JOINTS`] order.
///
/// C layout (648 bytes, align 8):
/// ```c
/// struct ambit_JointState { ambit_Header header; double position[26]; double velocity[26];
///                           double effort[26]; };
/// ```
/// `position` rad (hands: opening fraction 0..1), `velocity` rad/s, `effort` N m.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::JointState")]
pub struct JointState {
    /// Common header.
    pub header: Header,
    /// Joint positions, rad.
    pub position: [f64; NAO_JOINT_COUNT],
    /// Joint velocities, rad/s.
    pub velocity: [f64; NAO_JOINT_COUNT],
    /// Joint efforts, N m.
    pub effort: [f64; NAO_JOINT_COUNT],
}

crate::impl_message!(JointState, "ambit::JointState");

/// Commanded joint targets to the robot, in [`NAO_JOINTS`] order.
///
/// C layout (648 bytes, align 8):
/// ```c
/// struct ambit_JointTargets { ambit_Header header; double position[26]; double velocity[26];
///                             double stiffness[26]; };
/// ```
/// `position` rad (hands: 0..1), `velocity` feed-forward rad/s, `stiffness` NAO's
/// motor stiffness in `[0, 1]` (0 = limp).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::JointTargets")]
pub struct JointTargets {
    /// Common header.
    pub header: Header,
    /// Target positions, rad.
    pub position: [f64; NAO_JOINT_COUNT],
    /// Feed-forward velocities, rad/s.
    pub velocity: [f64; NAO_JOINT_COUNT],
    /// Stiffness, `[0, 1]`.
    pub stiffness: [f64; NAO_JOINT_COUNT],
}

crate::impl_message!(JointTargets, "ambit::JointTargets");

/// Position tolerance past the URDF limits accepted by [`Validate`], rad (sensor noise
/// and encoder resolution put real readings slightly outside).
pub const LIMIT_TOLERANCE: f64 = 0.02;

impl Validate for JointState {
    fn validate(&self) -> Result<(), ValidationError> {
        for (i, spec) in NAO_JOINTS.iter().enumerate() {
            let (lo, hi) = (spec.lower - LIMIT_TOLERANCE, spec.upper + LIMIT_TOLERANCE);
            in_range(self.position[i], lo, hi, "rad", || {
                format!("position[{i}] ({})", spec.name)
            })?;
            finite(self.velocity[i], || {
                format!("velocity[{i}] ({})", spec.name)
            })?;
            finite(self.effort[i], || format!("effort[{i}] ({})", spec.name))?;
        }
        Ok(())
    }
}

impl Validate for JointTargets {
    fn validate(&self) -> Result<(), ValidationError> {
        for (i, spec) in NAO_JOINTS.iter().enumerate() {
            let name = spec.name;
            in_range(self.position[i], spec.lower, spec.upper, "rad", || {
                format!("position[{i}] ({name})")
            })?;
            let v = spec.max_velocity;
            in_range(self.velocity[i], -v, v, "rad/s", || {
                format!("velocity[{i}] ({name})")
            })?;
            in_range(self.stiffness[i], 0.0, 1.0, "(stiffness)", || {
                format!("stiffness[{i}] ({name})")
            })?;
        }
        Ok(())
    }
}
