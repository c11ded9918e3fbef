//! The sensors' fields of view as scene lines: the external Kinect's frustum (its
//! range and its horizontal and vertical field of view, `ambit_perception`'s
//! [`KinectLimits`]) and the robot's head camera's wedge on the ground (the task's
//! planar model: a horizontal field of view and a range, `ambit_come_to_me`'s
//! [`HeadCameraConfig`]). Both are fixed in their frames, so they are sent with the
//! Kinect's transform, once a second.

use ambit_come_to_me::head_camera::HeadCameraConfig;
use ambit_perception::kinect_camera::KinectLimits;
use foxglove::messages::{Color, LinePrimitive, Point3, SceneEntity, SceneUpdate, line_primitive};

use crate::scene::{KINECT_FRAME, line, timestamp};

/// The entity id of the Kinect's frustum.
pub const KINECT_FOV_ID: &str = "fov/kinect";
/// The entity id of the head camera's wedge.
pub const HEAD_CAMERA_FOV_ID: &str = "fov/head_camera";
/// Segments of the head camera's range arcs.
pub const ARC_SEGMENTS: usize = 16;
/// Height of the head camera's wedge above the ground, m (drawn just above the floor).
pub const WEDGE_Z_M: f64 = 0.01;

const KINECT_COLOR: Color = Color {
    r: 0.6,
    g: 0.2,
    b: 0.9,
    a: 0.8,
};
const HEAD_COLOR: Color = Color {
    r: 0.0,
    g: 0.7,
    b: 0.9,
    a: 0.8,
};

fn lines(kind: line_primitive::Type, color: Color, points: Vec<Point3>) -> LinePrimitive {
    line(kind, 0.01, color, points)
}

/// The corners of the Kinect's view at depth `d` m, in its frame (x left, y up, z
/// forward): left-top, right-top, right-bottom, left-bottom.
pub fn kinect_corners(limits: &KinectLimits, d: f64) -> [Point3; 4] {
    let (x, y) = (
        d * (0.5 * limits.fov_h).tan(),
        d * (0.5 * limits.fov_v).tan(),
    );
    let p = |x, y| Point3 { x, y, z: d };
    [p(x, y), p(-x, y), p(-x, -y), p(x, -y)]
}

/// The Kinect's frustum in the `kinect` frame: the near and far rectangles, their four
/// joining edges, and the rays from the optical centre to the near corners (a line list).
pub fn kinect_fov(limits: &KinectLimits, stamp_ns: u64) -> SceneEntity {
    let (near, far) = (
        kinect_corners(limits, limits.near),
        kinect_corners(limits, limits.far),
    );
    let origin = Point3 {
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };
    let mut pts = Vec::with_capacity(40);
    for i in 0..4 {
        let j = (i + 1) % 4;
        pts.extend([
            near[i], near[j], far[i], far[j], near[i], far[i], origin, near[i],
        ]);
    }
    SceneEntity {
        timestamp: Some(timestamp(stamp_ns)),
        frame_id: KINECT_FRAME.to_string(),
        id: KINECT_FOV_ID.into(),
        lines: vec![lines(line_primitive::Type::LineList, KINECT_COLOR, pts)],
        ..Default::default()
    }
}

/// The head camera's field of view in the robot's frame `frame` (x ahead, y left): a
/// closed wedge on the ground from the nearest to the farthest detection range, half
/// the horizontal field of view to each side of the heading (a line strip).
pub fn head_camera_fov(c: &HeadCameraConfig, frame: &str, stamp_ns: u64) -> SceneEntity {
    let half = 0.5 * c.hfov_rad;
    let at = |r: f64, a: f64| Point3 {
        x: r * a.cos(),
        y: r * a.sin(),
        z: WEDGE_Z_M,
    };
    let arc = |r: f64| {
        (0..=ARC_SEGMENTS).map(move |k| at(r, -half + c.hfov_rad * k as f64 / ARC_SEGMENTS as f64))
    };
    // Out along the right edge, the far arc right to left, back along the left edge
    // and the near arc left to right (a point at the centre when the near range is 0).
    let mut pts: Vec<Point3> = arc(c.max_range_m).collect();
    let near: Vec<Point3> = arc(c.min_range_m).collect();
    pts.extend(near.iter().rev().copied());
    pts.push(pts[0]);
    SceneEntity {
        timestamp: Some(timestamp(stamp_ns)),
        frame_id: frame.to_string(),
        id: HEAD_CAMERA_FOV_ID.into(),
        lines: vec![lines(line_primitive::Type::LineStrip, HEAD_COLOR, pts)],
        ..Default::default()
    }
}

/// The fields of view of a run as one scene update (the sensors the manifest has).
pub fn fov_scene(
    kinect: Option<&KinectLimits>,
    head: Option<(&HeadCameraConfig, &str)>,
    stamp_ns: u64,
) -> SceneUpdate {
    let mut u = SceneUpdate::default();
    u.entities.extend(kinect.map(|l| kinect_fov(l, stamp_ns)));
    u.entities
        .extend(head.map(|(c, frame)| head_camera_fov(c, frame, stamp_ns)));
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kinect_frustum_spans_its_range_and_field_of_view() {
        let l = KinectLimits::default();
        let e = kinect_fov(&l, 0);
        let pts = &e.lines[0].points;
        assert_eq!(pts.len(), 32); // 16 segments
        let zs: Vec<f64> = pts.iter().map(|p| p.z).collect();
        assert!(zs.iter().all(|&z| z == 0.0 || z == l.near || z == l.far));
        // The far plane's half widths: 4.5 m x tan(35 deg) and x tan(30 deg).
        let far = kinect_corners(&l, l.far);
        assert!((far[0].x - 4.5 * 35f64.to_radians().tan()).abs() < 1e-12);
        assert!((far[0].y - 4.5 * 30f64.to_radians().tan()).abs() < 1e-12);
        // The far corners are on the edge of what `classify` sees: a hair inside is
        // seen, a hair outside is not.
        use ambit_perception::kinect_camera::Visibility;
        for p in far {
            let v = |k: f64| ambit_geom::glam::DVec3::new(p.x * k, p.y * k, p.z * 0.999);
            assert_eq!(l.classify(v(0.99)), Visibility::InView);
            assert_eq!(l.classify(v(1.01)), Visibility::OutOfView);
        }
    }

    #[test]
    fn the_head_camera_wedge_is_what_in_view_accepts() {
        let c = HeadCameraConfig {
            min_range_m: 0.5,
            ..Default::default()
        };
        let e = head_camera_fov(&c, "robot/truth", 0);
        assert_eq!(e.frame_id, "robot/truth");
        let pts = &e.lines[0].points;
        assert_eq!(pts.len(), 2 * (ARC_SEGMENTS + 1) + 1);
        assert_eq!(pts.first(), pts.last()); // closed
        let robot = ambit_geom::Pose2::new(0.0, 0.0, 0.0);
        for p in pts {
            // Pulled a hair inside, every corner of the wedge is in view.
            let r = p.x.hypot(p.y);
            let a = p.y.atan2(p.x) * 0.999;
            let r = r.clamp(c.min_range_m + 1e-6, c.max_range_m - 1e-6);
            assert!(c.in_view(&robot, [r * a.cos(), r * a.sin()]), "{p:?}");
        }
        let far = pts.iter().map(|p| p.x.hypot(p.y)).fold(0.0, f64::max);
        assert!((far - c.max_range_m).abs() < 1e-12);
    }
}
