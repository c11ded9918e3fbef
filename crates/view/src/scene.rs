//! Wire types to Foxglove's well-known schemas: poses, people and the Kinect skeleton.
//! Pure conversions (no bus, no server), so each is tested on its own numbers.

use ambit_perception::kinect_camera::CameraExtrinsics;
use ambit_schemas::skeleton::{JOINT_COUNT, KINECT_JOINT_NAMES};
use ambit_schemas::{HumanState, Pose, Skeleton};
use foxglove::messages::{
    Color, FrameTransform, LinePrimitive, Point3, PoseInFrame, Quaternion, SceneEntity,
    SceneUpdate, SpherePrimitive, Timestamp, Vector3, line_primitive,
};

/// The map frame's id in the view (x forward, y left, z up, m).
pub const MAP_FRAME: &str = "map";

/// The external Kinect's frame id (Kinect convention: x left, y up, z forward, m).
pub const KINECT_FRAME: &str = "kinect";

/// A run-clock time in ns as a Foxglove timestamp (seconds and nanoseconds).
pub fn timestamp(ns: u64) -> Timestamp {
    let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
    Timestamp::new(sec, (ns % 1_000_000_000) as u32)
}

/// Lines of `kind` drawn in their entity's frame (identity pose), `thickness_m` wide.
pub fn line(
    kind: line_primitive::Type,
    thickness_m: f64,
    color: Color,
    points: Vec<Point3>,
) -> LinePrimitive {
    LinePrimitive {
        r#type: kind as i32,
        pose: Some(pose([0.0; 3], [0.0, 0.0, 0.0, 1.0])),
        thickness: thickness_m,
        color: Some(color),
        points,
        ..Default::default()
    }
}

/// A Foxglove pose from a position (m) and a unit quaternion (scalar last).
pub fn pose(p: [f64; 3], q: [f64; 4]) -> foxglove::messages::Pose {
    foxglove::messages::Pose {
        position: Some(Vector3 {
            x: p[0],
            y: p[1],
            z: p[2],
        }),
        orientation: Some(Quaternion {
            x: q[0],
            y: q[1],
            z: q[2],
            w: q[3],
        }),
    }
}

/// The unit quaternion of a rotation by `yaw` rad about +z.
pub fn yaw_quat(yaw: f64) -> [f64; 4] {
    let h = 0.5 * yaw;
    [0.0, 0.0, h.sin(), h.cos()]
}

/// A frame transform `parent -> child`: `child`'s origin (m) and axes in `parent`.
pub fn transform(
    parent: &str,
    child: &str,
    stamp_ns: u64,
    p: [f64; 3],
    q: [f64; 4],
) -> FrameTransform {
    let fp = pose(p, q);
    FrameTransform {
        timestamp: Some(timestamp(stamp_ns)),
        parent_frame_id: parent.to_string(),
        child_frame_id: child.to_string(),
        translation: fp.position,
        rotation: fp.orientation,
    }
}

/// An Ambit pose (in the map) as a Foxglove pose in the map frame.
pub fn pose_in_map(p: &Pose) -> PoseInFrame {
    let (o, q) = (p.position, p.orientation);
    PoseInFrame {
        timestamp: Some(timestamp(p.header.stamp_ns)),
        frame_id: MAP_FRAME.to_string(),
        pose: Some(pose([o.x, o.y, o.z], [q.x, q.y, q.z, q.w])),
    }
}

/// The frame transform `map -> child` that an Ambit pose in the map is.
pub fn pose_transform(p: &Pose, child: &str) -> FrameTransform {
    let (o, q) = (p.position, p.orientation);
    transform(
        MAP_FRAME,
        child,
        p.header.stamp_ns,
        [o.x, o.y, o.z],
        [q.x, q.y, q.z, q.w],
    )
}

/// A person in the map: the position (m) on the ground, facing `heading` (rad about +z).
pub fn human_in_map(h: &HumanState) -> PoseInFrame {
    let o = h.position;
    PoseInFrame {
        timestamp: Some(timestamp(h.header.stamp_ns)),
        frame_id: MAP_FRAME.to_string(),
        pose: Some(pose([o.x, o.y, o.z], yaw_quat(h.heading))),
    }
}

/// The Kinect's place in the map (`map -> kinect`) from its extrinsics.
pub fn kinect_transform(camera: &CameraExtrinsics, stamp_ns: u64) -> FrameTransform {
    let f = camera.map_from_camera();
    let (t, r) = (f.translation, f.rotation);
    transform(
        MAP_FRAME,
        KINECT_FRAME,
        stamp_ns,
        [t.x, t.y, t.z],
        [r.x, r.y, r.z, r.w],
    )
}

/// The Kinect v2 skeleton's 24 bones, as pairs of `JointType` indices.
pub const KINECT_BONES: [(usize, usize); 24] = [
    (0, 1),  // SpineBase - SpineMid
    (1, 20), // SpineMid - SpineShoulder
    (20, 2), // SpineShoulder - Neck
    (2, 3),  // Neck - Head
    (20, 4), // left arm
    (4, 5),
    (5, 6),
    (6, 7),
    (7, 21),
    (6, 22),
    (20, 8), // right arm
    (8, 9),
    (9, 10),
    (10, 11),
    (11, 23),
    (10, 24),
    (0, 12), // left leg
    (12, 13),
    (13, 14),
    (14, 15),
    (0, 16), // right leg
    (16, 17),
    (17, 18),
    (18, 19),
];

/// Sphere diameter of a skeleton joint, m.
pub const JOINT_SPHERE_M: f64 = 0.05;

const TRACKED: Color = Color {
    r: 0.1,
    g: 0.8,
    b: 0.2,
    a: 1.0,
};
const INFERRED: Color = Color {
    r: 1.0,
    g: 0.6,
    b: 0.0,
    a: 1.0,
};

/// The bodies the Kinect tracks as scene entities in the Kinect frame: one sphere per
/// joint it sees (green tracked, orange inferred; not-tracked joints are left out) and a
/// line list of the bones whose two ends it sees. Each update replaces all entities
/// (`skeleton/<slot>`), and deletes the slots without a tracked body.
pub fn skeleton_scene(s: &Skeleton) -> SceneUpdate {
    use foxglove::messages::{SceneEntityDeletion, scene_entity_deletion};
    let stamp = timestamp(s.header.stamp_ns);
    let mut update = SceneUpdate::default();
    for (slot, body) in s.bodies.iter().enumerate() {
        let id = format!("skeleton/{slot}");
        let shown = (slot as u32) < s.body_count && body.tracked != 0;
        if !shown {
            update.deletions.push(SceneEntityDeletion {
                timestamp: Some(stamp),
                r#type: scene_entity_deletion::Type::MatchingId as i32,
                id,
            });
            continue;
        }
        let seen = |j: usize| body.joints[j].tracking != 0;
        let point = |j: usize| {
            let p = body.joints[j].position;
            Point3 {
                x: f64::from(p.x),
                y: f64::from(p.y),
                z: f64::from(p.z),
            }
        };
        let mut entity = SceneEntity {
            timestamp: Some(stamp),
            frame_id: KINECT_FRAME.to_string(),
            id,
            ..Default::default()
        };
        for j in (0..JOINT_COUNT).filter(|&j| seen(j)) {
            let p = point(j);
            entity.spheres.push(SpherePrimitive {
                pose: Some(pose([p.x, p.y, p.z], [0.0, 0.0, 0.0, 1.0])),
                size: Some(Vector3 {
                    x: JOINT_SPHERE_M,
                    y: JOINT_SPHERE_M,
                    z: JOINT_SPHERE_M,
                }),
                color: Some(if body.joints[j].tracking >= 2 {
                    TRACKED
                } else {
                    INFERRED
                }),
            });
        }
        let mut bones = line(line_primitive::Type::LineList, 0.02, TRACKED, Vec::new());
        for &(a, b) in KINECT_BONES.iter().filter(|&&(a, b)| seen(a) && seen(b)) {
            bones.points.push(point(a));
            bones.points.push(point(b));
        }
        entity.lines.push(bones);
        entity.metadata.push(foxglove::messages::KeyValuePair {
            key: "tracking_id".into(),
            value: body.tracking_id.to_string(),
        });
        update.entities.push(entity);
    }
    update
}

/// The name of Kinect joint `j` (for tests and tooltips).
pub fn joint_name(j: usize) -> &'static str {
    KINECT_JOINT_NAMES.get(j).copied().unwrap_or("?")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_split_into_seconds_and_nanoseconds() {
        let t = timestamp(12_345_678_901);
        assert_eq!((t.sec(), t.nsec()), (12, 345_678_901));
    }

    #[test]
    fn the_bones_join_the_named_joints() {
        let names: Vec<_> = KINECT_BONES[..4]
            .iter()
            .map(|&(a, b)| (joint_name(a), joint_name(b)))
            .collect();
        assert_eq!(
            names,
            [
                ("SpineBase", "SpineMid"),
                ("SpineMid", "SpineShoulder"),
                ("SpineShoulder", "Neck"),
                ("Neck", "Head")
            ]
        );
        // Every joint but the spine base ends exactly one bone: a tree over 25 joints.
        let mut ends = [0; JOINT_COUNT];
        for &(_, b) in &KINECT_BONES {
            ends[b] += 1;
        }
        assert_eq!(ends[0], 0);
        assert!(ends[1..].iter().all(|&n| n == 1), "{ends:?}");
    }

    #[test]
    fn a_skeleton_becomes_spheres_and_bones_of_the_joints_seen() {
        let mut s = Skeleton::default();
        s.header.stamp_ns = 2_000_000_000;
        s.body_count = 1;
        s.bodies[0].tracked = 1;
        s.bodies[0].tracking_id = 7;
        for (j, joint) in s.bodies[0].joints.iter_mut().enumerate() {
            joint.position.x = j as f32;
            joint.tracking = 2;
        }
        s.bodies[0].joints[3].tracking = 0; // the head is not seen
        let u = skeleton_scene(&s);
        assert_eq!(u.entities.len(), 1);
        assert_eq!(u.deletions.len(), 5); // the five empty slots
        let e = &u.entities[0];
        assert_eq!(
            (e.frame_id.as_str(), e.id.as_str()),
            ("kinect", "skeleton/0")
        );
        assert_eq!(e.spheres.len(), 24);
        // 23 bones (Neck-Head is gone), two points each.
        assert_eq!(e.lines[0].points.len(), 46);
        assert_eq!(e.lines[0].points[0].x, 0.0);
        assert_eq!(e.lines[0].points[1].x, 1.0);
    }

    #[test]
    fn the_kinect_looks_along_map_x_from_its_stand() {
        let cam = CameraExtrinsics {
            position: [0.0, 0.0, 0.9],
            yaw: 0.0,
            pitch: 0.0,
        };
        let t = kinect_transform(&cam, 0);
        let v = t.translation.unwrap();
        assert_eq!((v.x, v.y, v.z), (0.0, 0.0, 0.9));
        // Kinect z (forward) is map x: rotating (0,0,1) by the quaternion gives (1,0,0).
        let q = t.rotation.unwrap();
        let q = ambit_geom::glam::DQuat::from_xyzw(q.x, q.y, q.z, q.w);
        let z = q * ambit_geom::glam::DVec3::Z;
        assert!((z - ambit_geom::glam::DVec3::X).length() < 1e-12, "{z}");
    }
}
