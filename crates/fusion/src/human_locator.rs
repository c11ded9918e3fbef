//! Where the demonstrator is in the map, and as the robot sees them: SpineBase moved
//! from the Kinect frame into the map, facing from the shoulder line, then distance and
//! bearing from the fused robot pose.

use super::human_estimate::HumanEstimate;
use ambit_geom::glam::DVec3;
use ambit_geom::{Frame3, wrap_angle};
use ambit_perception::body_frame::{BodyFrame, TrackedBody};
use ambit_perception::joint_type::{JointType as J, TrackingState};
use nalgebra::Vector3;

/// Finds and locates one person in successive skeletons, following their tracking id.
#[derive(Debug, Clone)]
pub struct HumanLocator {
    map_from_camera: Frame3,
    joint_sigma: f64,
    inferred_factor: f64,
    tracking_id: Option<u64>,
}

impl HumanLocator {
    /// A locator for a camera at `map_from_camera` whose joints have noise `joint_sigma`
    /// m (inflated by `inferred_factor` for inferred joints).
    pub fn new(map_from_camera: Frame3, joint_sigma: f64, inferred_factor: f64) -> Self {
        Self {
            map_from_camera,
            joint_sigma,
            inferred_factor,
            tracking_id: None,
        }
    }

    /// The person followed, if any.
    pub fn tracking_id(&self) -> Option<u64> {
        self.tracking_id
    }

    /// Picks the body to follow: the one followed so far if still tracked, else the
    /// tracked body nearest the camera (the demonstrator stands in front).
    fn choose<'a>(&mut self, s: &'a BodyFrame) -> Option<&'a TrackedBody> {
        let usable = |b: &&TrackedBody| b.tracked && seen(b, J::SpineBase).is_some();
        let same = self.tracking_id.and_then(|id| {
            s.bodies()
                .iter()
                .filter(usable)
                .find(|b| b.tracking_id == id)
        });
        let body = same.or_else(|| {
            s.bodies().iter().filter(usable).min_by(|a, b| {
                let d = |x: &TrackedBody| f64::from(x.joint(J::SpineBase).position.z);
                d(a).total_cmp(&d(b))
            })
        })?;
        self.tracking_id = Some(body.tracking_id);
        Some(body)
    }

    /// Locates the person in `s` relative to the robot at `robot = (x, y, yaw)` in the
    /// map (position covariance: the camera's, in the map frame, independent of the
    /// robot's), writing `out`. When nobody usable is in the frame, `out.visible`
    /// becomes false and the last position is kept. Returns whether the person was
    /// seen. Allocates nothing.
    pub fn locate(&mut self, s: &BodyFrame, robot: &Vector3<f64>, out: &mut HumanEstimate) -> bool {
        let Some(body) = self.choose(s) else {
            out.visible = false;
            self.relate(robot, out);
            return false;
        };
        let (base, base_state) = seen(body, J::SpineBase).expect("chosen bodies have a SpineBase");
        let p = self.map_from_camera.transform_point(base);
        let sigma = self.joint_sigma
            * if base_state == TrackingState::Inferred {
                self.inferred_factor
            } else {
                1.0
            };
        out.tracking_id = body.tracking_id;
        out.position = p;
        out.position_covariance = [0.0; 9];
        for i in 0..3 {
            out.position_covariance[i * 4] = sigma * sigma;
        }
        // Facing: the shoulder line's normal, from the right shoulder to the left one
        // turned -90 deg (a person's left is +90 deg from their front).
        if let (Some((l, _)), Some((r, _))) =
            (seen(body, J::ShoulderLeft), seen(body, J::ShoulderRight))
        {
            let left =
                self.map_from_camera.transform_point(l) - self.map_from_camera.transform_point(r);
            let width = left.x.hypot(left.y);
            if width > 0.05 {
                out.heading = left.y.atan2(left.x) - core::f64::consts::FRAC_PI_2;
                out.heading = wrap_angle(out.heading);
                // Two independent joints of sigma each, across the shoulder width.
                out.heading_variance = 2.0 * (self.joint_sigma / width).powi(2);
            }
        }
        out.visible = true;
        self.relate(robot, out);
        true
    }

    /// Distance and bearing of `out.position` from the robot.
    fn relate(&self, robot: &Vector3<f64>, out: &mut HumanEstimate) {
        let (dx, dy) = (out.position.x - robot.x, out.position.y - robot.y);
        out.distance = dx.hypot(dy);
        out.bearing = wrap_angle(dy.atan2(dx) - robot.z);
    }
}

/// A joint's Kinect-frame position if the sensor saw or inferred it.
fn seen(b: &TrackedBody, j: J) -> Option<(DVec3, TrackingState)> {
    let joint = b.joint(j);
    match joint.tracking {
        TrackingState::NotTracked => None,
        state => Some((joint.position.as_dvec3(), state)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ambit_geom::glam::Vec3;
    use ambit_perception::kinect_camera::CameraExtrinsics;
    use core::f64::consts::{FRAC_PI_2, PI};

    /// A person at map (2.5, 0.3) facing the level camera at (0, 0, 1) (heading pi).
    fn skeleton() -> BodyFrame {
        let mut s = BodyFrame {
            body_count: 1,
            ..Default::default()
        };
        let b = &mut s.bodies[0];
        b.tracked = true;
        b.tracking_id = 9;
        let mut put = |j: J, kx: f32, ky: f32, kz: f32| {
            b.joints[j as usize].position = Vec3::new(kx, ky, kz);
            b.joints[j as usize].tracking = TrackingState::Tracked;
        };
        // Kinect x = map y, y = map z - 1, z = map x.
        put(J::SpineBase, 0.3, -0.04, 2.5);
        // Facing the camera, the person's left is the camera's right: map -y.
        put(J::ShoulderLeft, 0.3 - 0.226, 0.45, 2.5);
        put(J::ShoulderRight, 0.3 + 0.226, 0.45, 2.5);
        s
    }

    fn locator() -> HumanLocator {
        let cam = CameraExtrinsics {
            position: [0.0, 0.0, 1.0],
            yaw: 0.0,
            pitch: 0.0,
        };
        HumanLocator::new(cam.map_from_camera(), 0.01, 3.0)
    }

    #[test]
    fn locates_position_heading_distance_and_bearing() {
        let mut h = HumanEstimate::default();
        let mut l = locator();
        // Robot at (1, 0.3) facing +x: the person is 1.5 m straight ahead.
        assert!(l.locate(&skeleton(), &Vector3::new(1.0, 0.3, 0.0), &mut h));
        assert!(
            (h.position.x - 2.5).abs() < 1e-6
                && (h.position.y - 0.3).abs() < 1e-6
                && (h.position.z - 0.96).abs() < 1e-6
        );
        assert!((h.heading.abs() - PI).abs() < 1e-6, "{}", h.heading);
        assert!((h.distance - 1.5).abs() < 1e-6 && h.bearing.abs() < 1e-6);
        assert_eq!((h.visible, h.tracking_id), (true, 9));
        // heading variance 2 (0.01 / 0.452)^2 = 9.79e-4 rad^2.
        assert!((h.heading_variance - 2.0 * (0.01f64 / 0.452).powi(2)).abs() < 1e-6);
        // Robot at (1, 0.3) facing +y: the person is to its right, bearing -pi/2.
        l.locate(&skeleton(), &Vector3::new(1.0, 0.3, FRAC_PI_2), &mut h);
        assert!((h.bearing + FRAC_PI_2).abs() < 1e-6, "{}", h.bearing);
        // Robot at (2.5, -1.2) facing +y: 1.5 m straight ahead again.
        l.locate(&skeleton(), &Vector3::new(2.5, -1.2, FRAC_PI_2), &mut h);
        assert!((h.distance - 1.5).abs() < 1e-6 && h.bearing.abs() < 1e-6);
        assert!(h.position.is_finite() && h.position_covariance.iter().all(|c| c.is_finite()));
    }

    #[test]
    fn nobody_seen_keeps_the_last_position_and_says_so() {
        let mut h = HumanEstimate::default();
        let mut l = locator();
        l.locate(&skeleton(), &Vector3::zeros(), &mut h);
        let mut gone = skeleton();
        gone.bodies[0].tracked = false;
        assert!(!l.locate(&gone, &Vector3::new(2.5, 0.0, 0.0), &mut h));
        assert!(!h.visible);
        assert!((h.position.x - 2.5).abs() < 1e-6 && (h.distance - 0.3).abs() < 1e-6);
    }

    #[test]
    fn follows_the_same_person() {
        let mut s = skeleton();
        s.body_count = 2;
        s.bodies[1] = s.bodies[0];
        s.bodies[1].tracking_id = 4;
        s.bodies[1].joints[J::SpineBase as usize].position.z = 1.5; // nearer
        let mut l = locator();
        let mut h = HumanEstimate::default();
        l.locate(&s, &Vector3::zeros(), &mut h);
        assert_eq!(h.tracking_id, 4, "nearest first");
        s.bodies[1].joints[J::SpineBase as usize].position.z = 3.0; // now farther
        l.locate(&s, &Vector3::zeros(), &mut h);
        assert_eq!(h.tracking_id, 4, "kept while tracked");
    }
}
