//! # ambit-fusion: the robot and the human in one map frame
//!
//! No bus, no clock, no wire types: the bus binding `fusion.pose` in ambit-actors (and
//! the come-to-me crate's `fusion.sim_robot`, a simulated robot for graphs without the
//! learner) converts messages to and from the values here. Inputs: odometry as an
//! [`ambit_geom::Pose2`], the Kinect's view of the robot as perception's
//! `RobotObservation`, body frames as perception's `BodyFrame`, landmark sightings as
//! [`landmarks::LandmarkObservation`]s. Frames are ambit-geom's `Frame3` (glam);
//! nalgebra is kept for the filters' linear algebra.
//!
//! - [`pose_fusion`]: [`pose_fusion::PoseFusion`], the EKF of the robot's `(x, y, yaw)`
//!   from odometry (prediction) and the external Kinect's view of the robot (update,
//!   Mahalanobis-gated).
//! - [`landmarks`]: EKF-SLAM on the same filter: landmarks the robot's own camera sees
//!   (range/bearing, by id) mapped and used to correct the robot.
//! - [`landmarks_camera`]: the simulated robot camera that sights mapped landmarks
//!   (field of view, range, noise; an iterator of observations) for `fusion.sim_robot`.
//! - [`human_locator`]: [`human_locator::HumanLocator`], the demonstrator in the map
//!   (SpineBase, facing from the shoulders) and their distance and bearing from the
//!   robot, as a [`human_estimate::HumanEstimate`].

pub mod human_estimate;
pub mod human_locator;
pub mod landmarks;
pub mod landmarks_camera;
pub mod pose_fusion;
