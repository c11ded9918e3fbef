//! Fusion: the robot and the human in one map frame.
//!
//! On the bus: [`actor`] (`fusion.pose`) and [`sim_robot_actor`] (`fusion.sim_robot`,
//! a simulated NAO's truth and drifting odometry for graphs without the learner).
//!
//! Pure science (no bus, no clock):
//! - [`pose_fusion`]: [`pose_fusion::PoseFusion`], the EKF of the robot's `(x, y, yaw)`
//!   from odometry (prediction) and the external Kinect's view of the robot (update,
//!   Mahalanobis-gated).
//! - [`landmarks`]: EKF-SLAM on the same filter: landmarks the robot's own camera sees
//!   (range/bearing, by id) mapped and used to correct the robot.
//! - [`landmarks_camera`]: the simulated robot camera that sights mapped landmarks
//!   (field of view, range, noise) for `fusion.sim_robot`.
//! - [`human_locator`]: [`human_locator::HumanLocator`], the demonstrator in the map
//!   (SpineBase, facing from the shoulders) and their distance and bearing from the
//!   robot, as a `HumanState`.

pub mod human_locator;
pub mod landmarks;
pub mod landmarks_camera;
pub mod pose_fusion;
