//! Wire messages to and from the science crates' values, at the actor boundary: the
//! perception and fusion crates never see `ambit-schemas`, so their bindings convert
//! here. Every conversion copies numbers as they are (same precision, no rounding), so
//! a value survives a round trip bit for bit; header `seq` and `stamp_ns` are the
//! publisher's (`Pub` overwrites them).

use ambit_fusion::human_estimate::HumanEstimate;
use ambit_fusion::landmarks::LandmarkObservation;
use ambit_fusion::pose_fusion::PoseFusion;
use ambit_geom::Pose2;
use ambit_geom::glam::{DQuat, DVec3, Quat as GlamQuatf, Vec3 as GlamVec3f};
use ambit_perception::body_frame::{BodyFrame, MAX_BODIES, TrackedBody, TrackedJoint};
use ambit_perception::context_document::ContextDocument;
use ambit_perception::joint_type::{JOINT_COUNT, TrackingState};
use ambit_perception::robot_observation::RobotObservation;
use ambit_schemas::{
    Body, ContextEvent, Frame, HumanState, Joint, LandmarkSighting, Odometry, Pose, Quat, Quatf,
    Skeleton, Validate, ValidationError, Vec3, Vec3f,
};

// The two crates name the same Kinect vocabulary; a mismatch would be a silent reindex.
const _: () = assert!(JOINT_COUNT == ambit_schemas::JOINT_COUNT);
const _: () = assert!(MAX_BODIES == ambit_schemas::MAX_BODIES);

/// A body frame as a `Skeleton` message (Kinect frame; `stamp_ns` copied).
pub fn skeleton_from_bodies(f: &BodyFrame, out: &mut Skeleton) {
    out.header.frame = Frame::Kinect as u32;
    out.header.stamp_ns = f.stamp_ns;
    out.body_count = f.body_count.min(MAX_BODIES) as u32;
    out.reserved = 0;
    for (slot, body) in out.bodies.iter_mut().zip(f.bodies.iter()) {
        *slot = Body {
            tracking_id: body.tracking_id,
            tracked: u32::from(body.tracked),
            reserved: 0,
            joints: body.joints.map(|j| Joint {
                position: Vec3f::new(j.position.x, j.position.y, j.position.z),
                orientation: Quatf::new(
                    j.orientation.x,
                    j.orientation.y,
                    j.orientation.z,
                    j.orientation.w,
                ),
                tracking: j.tracking as u32,
            }),
        };
    }
}

/// A `Skeleton` message as a body frame, leniently: an unknown tracking value reads as
/// NotTracked and any nonzero `tracked` as tracked (a consumer cannot trust such a
/// joint, and this is how the human locator always read them); at most 6 bodies.
pub fn bodies_from_skeleton(s: &Skeleton, out: &mut BodyFrame) {
    out.stamp_ns = s.header.stamp_ns;
    out.body_count = s.bodies().len();
    for (slot, body) in out.bodies.iter_mut().zip(s.bodies.iter()) {
        *slot = TrackedBody {
            tracking_id: body.tracking_id,
            tracked: body.is_tracked(),
            joints: body.joints.map(|j| TrackedJoint {
                position: GlamVec3f::new(j.position.x, j.position.y, j.position.z),
                orientation: GlamQuatf::from_xyzw(
                    j.orientation.x,
                    j.orientation.y,
                    j.orientation.z,
                    j.orientation.w,
                ),
                tracking: TrackingState::from_u32(j.tracking).unwrap_or(TrackingState::NotTracked),
            }),
        };
    }
}

/// A context document as a `ContextEvent` message (no spatial frame; `stamp_ns`
/// copied).
pub fn context_event_from_document(
    d: &ContextDocument,
    out: &mut ContextEvent,
) -> Result<(), ValidationError> {
    out.header.frame = Frame::None as u32;
    out.header.stamp_ns = d.stamp_ns;
    out.set_document(d.as_str())
}

/// The Kinect's view of the robot as a `Pose` message (Kinect frame).
pub fn pose_from_observation(o: &RobotObservation, out: &mut Pose) {
    out.header.frame = Frame::Kinect as u32;
    out.position = Vec3::new(o.position.x, o.position.y, o.position.z);
    out.orientation = Quat::new(
        o.orientation.x,
        o.orientation.y,
        o.orientation.z,
        o.orientation.w,
    );
    out.covariance = o.covariance;
}

/// Why a message was not handed to a science type.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConvertError {
    /// The message failed its own validation.
    #[error("{what}: {source}")]
    Invalid {
        /// Which input.
        what: &'static str,
        /// The field that failed.
        source: ValidationError,
    },
    /// The message is in another frame than the input expects.
    #[error("{what}: header.frame is {got}, expected {want:?}")]
    WrongFrame {
        /// Which input.
        what: &'static str,
        /// Frame found.
        got: u32,
        /// Frame expected.
        want: Frame,
    },
}

/// A Kinect-frame `Pose` message of the robot, checked, as the observation fusion
/// takes.
pub fn observation_from_pose(p: &Pose) -> Result<RobotObservation, ConvertError> {
    let what = "camera observation";
    p.validate()
        .map_err(|source| ConvertError::Invalid { what, source })?;
    if p.header.frame != Frame::Kinect as u32 {
        return Err(ConvertError::WrongFrame {
            what,
            got: p.header.frame,
            want: Frame::Kinect,
        });
    }
    let (v, q) = (p.position, p.orientation);
    Ok(RobotObservation {
        position: DVec3::new(v.x, v.y, v.z),
        orientation: DQuat::from_xyzw(q.x, q.y, q.z, q.w),
        covariance: p.covariance,
    })
}

/// An `Odometry` message, checked, as the ground pose (m, m, rad) fusion dead-reckons
/// from.
pub fn pose2_from_odometry(o: &Odometry) -> Result<Pose2, ConvertError> {
    o.validate().map_err(|source| ConvertError::Invalid {
        what: "odometry",
        source,
    })?;
    Ok(Pose2 {
        x: o.position.x,
        y: o.position.y,
        theta: o.orientation.yaw(),
    })
}

/// Fusion's estimate of the robot as a map-frame `Pose` message: z = 0, covariance over
/// x, y, yaw, with tiny variances on the unobserved z, roll and pitch.
pub fn write_map_pose(f: &PoseFusion, out: &mut Pose) {
    let (x, p) = (f.state(), f.covariance());
    out.header.frame = Frame::Map as u32;
    out.position = Vec3::new(x[0], x[1], 0.0);
    out.orientation = Quat::from_yaw(x[2]);
    out.covariance = [0.0; 36];
    let idx = [0usize, 1, 5];
    for (a, &i) in idx.iter().enumerate() {
        for (b, &j) in idx.iter().enumerate() {
            out.covariance[i * 6 + j] = p[(a, b)];
        }
    }
    for i in [2usize, 3, 4] {
        out.covariance[i * 6 + i] = 1e-9;
    }
}

/// Fusion's estimate of the human as a `HumanState` message (map frame).
pub fn human_state_from_estimate(h: &HumanEstimate, out: &mut HumanState) {
    out.header.frame = Frame::Map as u32;
    out.tracking_id = h.tracking_id;
    out.position = Vec3::new(h.position.x, h.position.y, h.position.z);
    out.heading = h.heading;
    out.distance = h.distance;
    out.bearing = h.bearing;
    out.position_covariance = h.position_covariance;
    out.heading_variance = h.heading_variance;
    out.visible = u32::from(h.visible);
    out.reserved = 0;
}

/// A landmark sighting on the wire as fusion's observation.
pub fn observation_from_sighting(s: &LandmarkSighting) -> LandmarkObservation {
    LandmarkObservation {
        id: s.id,
        range: s.range,
        bearing: s.bearing,
        range_sigma: s.range_sigma,
        bearing_sigma: s.bearing_sigma,
    }
}

/// Fusion's landmark observation as a sighting on the wire.
pub fn sighting_from_observation(o: &LandmarkObservation) -> LandmarkSighting {
    LandmarkSighting {
        id: o.id,
        reserved: 0,
        range: o.range,
        bearing: o.bearing,
        range_sigma: o.range_sigma,
        bearing_sigma: o.bearing_sigma,
    }
}
