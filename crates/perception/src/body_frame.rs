//! One Kinect v2 body frame as perception sees it: up to 6 bodies of 25 joints in the
//! camera frame (Kinect convention: x left, y up, z forward, m), in the sensor's own
//! single precision.

use super::joint_type::{JOINT_COUNT, JointType, TrackingState};
use ambit_geom::glam::{Quat, Vec3};

/// Bodies a Kinect v2 tracks at once.
pub const MAX_BODIES: usize = 6;

/// One joint of one body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedJoint {
    /// Position, m, camera frame (zeros when NotTracked).
    pub position: Vec3,
    /// Absolute orientation as the sensor gives it, components `x, y, z, w`; all zeros
    /// when it gives none (leaf joints), which is why this is not normalised.
    pub orientation: Quat,
    /// Whether the sensor saw, inferred or lost the joint.
    pub tracking: TrackingState,
}

impl TrackedJoint {
    /// Kinect's "no orientation": all four components zero.
    pub const NO_ORIENTATION: Quat = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);

    /// A NotTracked joint at the origin without orientation.
    pub const NOT_TRACKED: TrackedJoint = TrackedJoint {
        position: Vec3::ZERO,
        orientation: Self::NO_ORIENTATION,
        tracking: TrackingState::NotTracked,
    };
}

impl Default for TrackedJoint {
    /// [`TrackedJoint::NOT_TRACKED`].
    fn default() -> Self {
        Self::NOT_TRACKED
    }
}

/// One person in a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedBody {
    /// Kinect's tracking id, stable while the person stays in view (0: nobody).
    pub tracking_id: u64,
    /// Whether the body is tracked (an untracked slot's joints are NotTracked).
    pub tracked: bool,
    /// Joints in [`JointType`] order.
    pub joints: [TrackedJoint; JOINT_COUNT],
}

impl Default for TrackedBody {
    /// An untracked slot: id 0, every joint NotTracked.
    fn default() -> Self {
        Self {
            tracking_id: 0,
            tracked: false,
            joints: [TrackedJoint::NOT_TRACKED; JOINT_COUNT],
        }
    }
}

impl TrackedBody {
    /// The joint `j`.
    pub const fn joint(&self, j: JointType) -> &TrackedJoint {
        &self.joints[j as usize]
    }
}

/// A Kinect v2 body frame: the first `body_count` of `bodies` are meaningful, the rest
/// default (untracked).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyFrame {
    /// Capture time on the producer's clock, ns (0 when none is known).
    pub stamp_ns: u64,
    /// Meaningful entries of `bodies`, at most [`MAX_BODIES`].
    pub body_count: usize,
    /// The body slots.
    pub bodies: [TrackedBody; MAX_BODIES],
}

impl BodyFrame {
    /// The meaningful bodies (`bodies[..body_count]`, clamped to 6).
    pub fn bodies(&self) -> &[TrackedBody] {
        &self.bodies[..self.body_count.min(MAX_BODIES)]
    }

    /// Empties every body slot, keeping the stamp and the body count (a frame in
    /// which the sensor tracked nobody).
    pub fn clear_bodies(&mut self) {
        self.bodies = [TrackedBody::default(); MAX_BODIES];
    }
}
