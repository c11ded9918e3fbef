//! The robot's own head camera: NAO's narrow field of view, a range limit, noise.

use super::error::{TaskError, check_range};
use ambit_geom::Pose2;
use ambit_geom::noise::normal;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The head camera (NAO V5 top camera, head yaw held at 0 so it looks along the torso).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeadCameraConfig {
    /// Horizontal field of view, rad (NAO V5: 60.97 deg).
    pub hfov_rad: f64,
    /// Nearest distance at which the person is detected, m.
    pub min_range_m: f64,
    /// Farthest distance at which the person is detected, m.
    pub max_range_m: f64,
    /// SD of the bearing measurement, rad.
    pub bearing_sd_rad: f64,
    /// SD of the distance measurement as a fraction of the distance (monocular
    /// distance from apparent size), unitless.
    pub range_sd_frac: f64,
    /// Probability that a person in view is detected in a frame.
    pub detection_prob: f64,
}

impl Default for HeadCameraConfig {
    fn default() -> Self {
        Self {
            hfov_rad: 60.97_f64.to_radians(),
            min_range_m: 0.0,
            max_range_m: 5.0,
            bearing_sd_rad: 0.02,
            range_sd_frac: 0.05,
            detection_prob: 0.97,
        }
    }
}

/// A range-bearing sighting in the robot frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sighting {
    /// Ground distance, m.
    pub distance: f64,
    /// Bearing, rad (0 ahead, + left).
    pub bearing: f64,
}

impl HeadCameraConfig {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), TaskError> {
        check_range(
            "head_camera.hfov_rad",
            self.hfov_rad,
            0.01,
            std::f64::consts::TAU,
            "rad",
        )?;
        check_range(
            "head_camera.min_range_m",
            self.min_range_m,
            0.0,
            self.max_range_m,
            "m",
        )?;
        check_range("head_camera.max_range_m", self.max_range_m, 0.1, 100.0, "m")?;
        check_range(
            "head_camera.bearing_sd_rad",
            self.bearing_sd_rad,
            0.0,
            1.0,
            "rad",
        )?;
        check_range(
            "head_camera.range_sd_frac",
            self.range_sd_frac,
            0.0,
            1.0,
            "",
        )?;
        check_range(
            "head_camera.detection_prob",
            self.detection_prob,
            0.0,
            1.0,
            "",
        )
    }

    /// Whether a map point is inside the camera's view from the robot's true pose: within
    /// the range limits and within half the FOV of the heading (boundary included).
    pub fn in_view(&self, robot: &Pose2, point: [f64; 2]) -> bool {
        let (d, b) = robot.range_bearing(point);
        d >= self.min_range_m && d <= self.max_range_m && b.abs() <= 0.5 * self.hfov_rad
    }

    /// One frame: a noisy sighting if the person is in view and detected. Always draws
    /// the same number of random numbers, so the noise stream does not depend on what
    /// the robot did.
    pub fn measure(
        &self,
        robot: &Pose2,
        person: [f64; 2],
        rng: &mut ChaCha8Rng,
    ) -> Option<Sighting> {
        let detect = rng.random::<f64>() < self.detection_prob;
        let nb = normal(rng, self.bearing_sd_rad);
        let nr = normal(rng, self.range_sd_frac);
        if !detect || !self.in_view(robot, person) {
            return None;
        }
        let (d, b) = robot.range_bearing(person);
        Some(Sighting {
            distance: (d * (1.0 + nr)).max(0.0),
            bearing: ambit_geom::wrap_angle(b + nb),
        })
    }
}
