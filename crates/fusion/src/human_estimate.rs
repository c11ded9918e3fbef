//! Where fusion places the demonstrator: in the map, and as the robot sees them.

use ambit_geom::glam::DVec3;

/// The human (Kinect SpineBase, facing from the shoulders) in the map frame, and their
/// distance and bearing from the robot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HumanEstimate {
    /// Kinect tracking id of the person (0 before anyone was seen).
    pub tracking_id: u64,
    /// Position in the map frame, m.
    pub position: DVec3,
    /// Facing direction, rad about +z from map +x.
    pub heading: f64,
    /// Ground-plane distance from the robot's torso, m.
    pub distance: f64,
    /// Direction in the robot's frame, rad in (-pi, pi] (0 ahead, + left).
    pub bearing: f64,
    /// Position covariance, row-major 3x3, m^2.
    pub position_covariance: [f64; 9],
    /// Heading variance, rad^2.
    pub heading_variance: f64,
    /// Whether the latest body frame showed the person (else the position is the last
    /// one seen).
    pub visible: bool,
}
