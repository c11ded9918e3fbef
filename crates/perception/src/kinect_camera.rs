//! The external Kinect v2 as a camera: where it stands in the map (extrinsics), what it
//! can see (0.5-4.5 m depth, 70 x 60 deg field of view), what hides what (capsule
//! occluders along the line of sight), and its measurement noise.

use ambit_geom::Frame3;
use ambit_geom::glam::DVec3;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Where the camera is in the map: position and viewing direction.
///
/// The Kinect's own frame has x to the camera's left, y up and z forward (along the
/// optical axis); the map has x forward, y left, z up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraExtrinsics {
    /// Optical centre in the map, m.
    pub position: [f64; 3],
    /// Viewing direction about map +z, rad (0 looks along map +x).
    #[serde(default)]
    pub yaw: f64,
    /// Tilt down, rad (positive looks down, as on the paper's stand, Fig. 6).
    #[serde(default)]
    pub pitch: f64,
}

impl CameraExtrinsics {
    /// The rigid transform taking Kinect-frame points into the map frame.
    pub fn map_from_camera(&self) -> Frame3 {
        // Kinect axes (x left, y up, z forward) in a forward-left-up body frame.
        let body_from_kinect = Frame3::from_axes(DVec3::Y, DVec3::Z, DVec3::X, DVec3::ZERO);
        let map_from_body = Frame3::new(
            Frame3::from_yaw_pitch_roll(self.yaw, self.pitch, 0.0).rotation,
            DVec3::from_array(self.position),
        );
        map_from_body.compose(&body_from_kinect)
    }
}

/// Why a point is or is not seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Visibility {
    /// Inside the range and the field of view.
    InView,
    /// Closer than the near limit or farther than the far limit.
    OutOfRange,
    /// Outside the horizontal or vertical field of view.
    OutOfView,
}

/// Sensor limits and noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KinectLimits {
    /// Nearest depth seen, m.
    pub near: f64,
    /// Farthest depth seen, m.
    pub far: f64,
    /// Horizontal field of view, rad.
    pub fov_h: f64,
    /// Vertical field of view, rad.
    pub fov_v: f64,
    /// Joint position noise, standard deviation per axis when tracked, m.
    pub joint_sigma: f64,
    /// Noise multiplier for inferred (occluded) joints.
    pub inferred_factor: f64,
}

impl Default for KinectLimits {
    fn default() -> Self {
        Self {
            near: 0.5,
            far: 4.5,
            fov_h: 70f64.to_radians(),
            fov_v: 60f64.to_radians(),
            joint_sigma: 0.01,
            inferred_factor: 3.0,
        }
    }
}

impl KinectLimits {
    /// Whether a Kinect-frame point (x left, y up, z forward) is seen.
    pub fn classify(&self, p: DVec3) -> Visibility {
        if p.z < self.near || p.z > self.far {
            return Visibility::OutOfRange;
        }
        if p.x.atan2(p.z).abs() > 0.5 * self.fov_h || p.y.atan2(p.z).abs() > 0.5 * self.fov_v {
            return Visibility::OutOfView;
        }
        Visibility::InView
    }
}

/// A body part that hides what is behind it: a segment with a radius, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    /// One end of the axis, m.
    pub a: DVec3,
    /// The other end, m.
    pub b: DVec3,
    /// Radius, m.
    pub radius: f64,
}

impl Capsule {
    /// Whether the capsule cuts the segment `from` -> `to` (the line of sight).
    pub fn blocks(&self, from: DVec3, to: DVec3) -> bool {
        segment_distance(from, to, self.a, self.b) < self.radius
    }
}

/// Shortest distance between segments `p1 p2` and `q1 q2` (Ericson, Real-Time
/// Collision Detection, 5.1.9), m.
pub fn segment_distance(p1: DVec3, p2: DVec3, q1: DVec3, q2: DVec3) -> f64 {
    let d1 = p2 - p1;
    let d2 = q2 - q1;
    let r = p1 - q1;
    let (a, e, f) = (d1.dot(d1), d2.dot(d2), d2.dot(r));
    let eps = 1e-12;
    let (s, t) = if a <= eps && e <= eps {
        (0.0, 0.0)
    } else if a <= eps {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(r);
        if e <= eps {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s = if denom > eps {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p1 + d1 * s) - (q1 + d2 * t)).length()
}

/// One standard-normal sample (Box-Muller; rand 0.9 ships no normal distribution and
/// this is all the sensor needs).
pub fn gaussian<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (core::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrinsics_map_kinect_axes() {
        // Camera at (0, 0, 1) looking along map +x, level.
        let cam = CameraExtrinsics {
            position: [0.0, 0.0, 1.0],
            yaw: 0.0,
            pitch: 0.0,
        }
        .map_from_camera();
        // 2 m ahead of the camera (Kinect z) is map (2, 0, 1).
        assert!(
            (cam.transform_point(DVec3::new(0.0, 0.0, 2.0)) - DVec3::new(2.0, 0.0, 1.0)).length()
                < 1e-12
        );
        // Kinect x is the camera's left = map +y; Kinect y is up = map +z.
        assert!(
            (cam.transform_point(DVec3::new(1.0, 0.0, 0.0)) - DVec3::new(0.0, 1.0, 1.0)).length()
                < 1e-12
        );
        assert!(
            (cam.transform_point(DVec3::new(0.0, 1.0, 0.0)) - DVec3::new(0.0, 0.0, 2.0)).length()
                < 1e-12
        );
        // Turned to look along map +y and tilted down 30 deg: the axis hits the floor at
        // 1 / tan(30 deg) = 1.7321 m along +y.
        let cam = CameraExtrinsics {
            position: [0.0, 0.0, 1.0],
            yaw: core::f64::consts::FRAC_PI_2,
            pitch: 30f64.to_radians(),
        }
        .map_from_camera();
        let on_floor = cam.transform_point(DVec3::new(0.0, 0.0, 2.0));
        assert!(
            (on_floor - DVec3::new(0.0, 3f64.sqrt(), 0.0)).length() < 1e-12,
            "{on_floor}"
        );
    }

    #[test]
    fn range_and_field_of_view() {
        let l = KinectLimits::default();
        assert_eq!(
            l.classify(DVec3::new(0.0, 0.0, 0.4)),
            Visibility::OutOfRange
        );
        assert_eq!(
            l.classify(DVec3::new(0.0, 0.0, 4.6)),
            Visibility::OutOfRange
        );
        assert_eq!(l.classify(DVec3::new(0.0, 0.0, 2.0)), Visibility::InView);
        // 35 deg is the horizontal edge: tan(34 deg) * 2 inside, tan(36 deg) * 2 outside.
        assert_eq!(
            l.classify(DVec3::new(2.0 * 34f64.to_radians().tan(), 0.0, 2.0)),
            Visibility::InView
        );
        assert_eq!(
            l.classify(DVec3::new(-2.0 * 36f64.to_radians().tan(), 0.0, 2.0)),
            Visibility::OutOfView
        );
        assert_eq!(
            l.classify(DVec3::new(0.0, 2.0 * 31f64.to_radians().tan(), 2.0)),
            Visibility::OutOfView
        );
        assert_eq!(
            l.classify(DVec3::new(0.0, 2.0 * 29f64.to_radians().tan(), 2.0)),
            Visibility::InView
        );
    }

    #[test]
    fn segment_distance_hand_cases() {
        let p = DVec3::new;
        // Crossing skew lines 1 m apart.
        assert!(
            (segment_distance(p(-1., 0., 0.), p(1., 0., 0.), p(0., -1., 1.), p(0., 1., 1.)) - 1.0)
                .abs()
                < 1e-12
        );
        // Parallel, offset 0.5, overlapping.
        assert!(
            (segment_distance(p(0., 0., 0.), p(2., 0., 0.), p(1., 0.5, 0.), p(3., 0.5, 0.)) - 0.5)
                .abs()
                < 1e-12
        );
        // End to end: (1,0,0) to (2,1,0) = sqrt 2.
        assert!(
            (segment_distance(p(0., 0., 0.), p(1., 0., 0.), p(2., 1., 0.), p(3., 1., 0.))
                - 2f64.sqrt())
            .abs()
                < 1e-12
        );
        // Degenerate: point to segment.
        assert!(
            (segment_distance(p(0., 3., 0.), p(0., 3., 0.), p(-1., 0., 0.), p(1., 0., 0.)) - 3.0)
                .abs()
                < 1e-12
        );
    }

    #[test]
    fn gaussian_has_unit_variance() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| gaussian(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard errors: mean 1/sqrt(n) = 0.007, variance sqrt(2/n) = 0.01.
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.04,
            "{mean} {var}"
        );
    }
}
