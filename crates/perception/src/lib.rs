//! # ambit-perception: the external Kinect v2 and the context that reaches Ambit from outside
//!
//! No bus, no clock, no wire types: perception speaks its own values (below), and the
//! bus bindings `perception.kinect_sim`, `perception.replay` and
//! `perception.context_ingress` in ambit-actors turn them into messages. 3-D geometry is
//! ambit-geom's [`ambit_geom::Frame3`] on glam.
//!
//! - [`joint_type`]: Kinect v2's vocabulary, [`joint_type::JointType`] (the 25 joints in
//!   Microsoft's order) and [`joint_type::TrackingState`].
//! - [`body_frame`]: [`body_frame::BodyFrame`], one Kinect frame of up to 6
//!   [`body_frame::TrackedBody`]s of 25 [`body_frame::TrackedJoint`]s (camera frame, m,
//!   single precision as the sensor gives them).
//! - [`robot_observation`]: [`robot_observation::RobotObservation`], the robot's torso
//!   pose in the Kinect frame with its covariance.
//! - [`context_document`]: [`context_document::ContextDocument`], a checked JSON-LD
//!   document held inline (at most 4096 bytes).
//! - [`body_model`]: human proportions and forward kinematics to Kinect's 25 joints.
//! - [`human_motion`]: what the demonstrator does (stand, walk to, beckon, hula-hoop).
//! - [`kinect_camera`]: extrinsics, range / field of view, occlusion, noise.
//! - [`kinect_json`]: the usual Kinect JSON shape, strictly parsed and written
//!   (`kinect_json_de`: the allocation-free serde visitors behind the parser).
//! - [`kinect_sim`]: [`kinect_sim::KinectSim`], the simulated sensor writing
//!   `BodyFrame`s and `RobotObservation`s (its tests in `kinect_sim/tests.rs`).
//! - [`kinect_planar`]: [`kinect_planar::PlanarKinect`], the same sensor on the ground
//!   plane (robot pose and human position, latency, dropouts), for the come-to-me world;
//!   its config shares [`kinect_camera`]'s extrinsics and limits.
//! - [`context_doc`]: JSON-LD SOSA observations checked into `ContextDocument`s.
//! - [`ingress`]: [`ingress::IngressServer`], the WebSocket intermediary (Kinect JSON and
//!   JSON-LD in, typed messages out, error frames and counters for bad input).
//!   `ingress_client`: one connection's handshake, token check, frames and replies.
//! - [`ingress_ack`]: the acknowledged form of the protocol (producer identities,
//!   sequence numbers, cumulative acknowledgements, duplicates, the state file).
//! - [`ingress_token`]: the optional shared token producers must present.
//! - [`throttle`]: [`throttle::TokenBucket`], the 1000 msg/s limiter (configurable, off).

pub mod body_frame;
pub mod body_model;
pub mod context_doc;
pub mod context_document;
pub mod human_motion;
pub mod ingress;
pub mod ingress_ack;
mod ingress_client;
mod ingress_outbox;
mod ingress_queue;
pub mod ingress_token;
pub mod joint_type;
pub mod kinect_camera;
pub mod kinect_json;
mod kinect_json_de;
pub mod kinect_planar;
pub mod kinect_sim;
pub mod robot_observation;
pub mod throttle;
