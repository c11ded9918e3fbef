//! # ambit-geom: the shared geometry vocabulary (no bus, no clock)
//!
//! - [`pose2`]: [`Pose2`], a pose on the ground plane (m, rad): robot, human, foot and
//!   walk frames alike; [`wrap_angle`], the one wrap to (-pi, pi] (exact in range).
//! - [`frame3`]: [`Frame3`], a rigid 3-D frame (`parent_from_child`: a unit `DQuat` and
//!   a `DVec3` translation, m) on glam's `f64` types: axis and yaw-pitch-roll rotations,
//!   compose, inverse, points and vectors. glam is re-exported as [`glam`], so that users
//!   name the same types.
//! - [`noise`]: seeded normal and uniform samples (Box-Muller on a ChaCha8 stream).
//! - [`delay_line`]: [`DelayLine`], a fixed-capacity line that releases samples after a
//!   latency (s), for sensors such as the Kinect's 50 ms.
//!
//! Every science crate depends on this one and on nothing above it.

pub mod delay_line;
pub mod frame3;
pub mod noise;
pub mod pose2;

pub use delay_line::DelayLine;
pub use frame3::{Frame3, quat_yaw};
pub use glam;
pub use pose2::{Pose2, distance, point_segment_distance, wrap_angle};
