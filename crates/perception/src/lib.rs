//! # ambit-perception: the external Kinect v2 and the context that reaches Ambit from outside
//!
//! No bus, no clock (it speaks the wire types of ambit-schemas, which need no iceoryx2):
//! the bus bindings are `perception.kinect_sim`, `perception.replay` and
//! `perception.context_ingress` in ambit-actors.
//!
//! - [`body_model`]: human proportions and forward kinematics to Kinect's 25 joints.
//! - [`human_motion`]: what the demonstrator does (stand, walk to, beckon, hula-hoop).
//! - [`kinect_camera`]: extrinsics, range / field of view, occlusion, noise.
//! - [`kinect_json`]: the usual Kinect JSON shape, strictly parsed and written
//!   (`kinect_json_de`: the allocation-free serde visitors behind the parser).
//! - [`kinect_sim`]: [`kinect_sim::KinectSim`], the simulated sensor writing `Skeleton`s
//!   (its tests in `kinect_sim/tests.rs`).
//! - [`kinect_planar`]: [`kinect_planar::PlanarKinect`], the same sensor on the ground
//!   plane (robot pose and human position, latency, dropouts), for the come-to-me world;
//!   its config shares [`kinect_camera`]'s extrinsics and limits.
//! - [`context_doc`]: JSON-LD SOSA observations checked into `ContextEvent`s.
//! - [`ingress`]: [`ingress::IngressServer`], the WebSocket intermediary (Kinect JSON and
//!   JSON-LD in, typed messages out, error frames and counters for bad input).
//!   `ingress_client`: one connection's handshake, token check, frames and replies.
//! - [`ingress_token`]: the optional shared token producers must present.
//! - [`throttle`]: [`throttle::TokenBucket`], the 1000 msg/s limiter (configurable, off).

pub mod body_model;
pub mod context_doc;
pub mod human_motion;
pub mod ingress;
mod ingress_client;
pub mod ingress_token;
pub mod kinect_camera;
pub mod kinect_json;
mod kinect_json_de;
pub mod kinect_planar;
pub mod kinect_sim;
pub mod throttle;
