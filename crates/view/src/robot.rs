//! The NAO in the view: its links' frame transforms from the measured joint state
//! through the URDF kinematics (`ambit_balance`), and a stick figure of its links.
//!
//! The robot stands on the ground plane of its footprint frame: the torso (the URDF's
//! root) is lifted so that the lower sole is at z = 0; the footprint frame is the
//! ground projection of the robot's map pose (x, y, yaw).

use ambit_balance::kinematics::Kinematics;
use ambit_balance::model::RobotModel;
use ambit_balance::{JointMap, nao_joints};
use ambit_schemas::{JointState, Pose};
use foxglove::messages::{
    Color, FrameTransform, FrameTransforms, Point3, SceneEntity, SceneUpdate, Vector3,
    line_primitive,
};
use nalgebra::{Isometry3, Translation3};

use crate::ViewError;
use crate::scene::{self, MAP_FRAME, timestamp, transform, yaw_quat};

/// The frame id of the robot's footprint, the parent of its root link.
pub const FOOTPRINT_FRAME: &str = "robot/footprint";

/// The NAO's model and forward kinematics, and its two messages (the links' frame
/// transforms and the stick figure), built once and updated in place.
pub struct RobotFrames {
    model: RobotModel,
    kin: Kinematics,
    map: JointMap,
    dofs: Vec<f64>,
    soles: [usize; 2],
    /// Height the torso is lifted by so the lower sole touches the ground, m.
    lift: f64,
    /// Whether `kin` holds a joint state.
    ready: bool,
    stamp_ns: u64,
    tf: FrameTransforms,
    figure: SceneUpdate,
}

impl RobotFrames {
    /// The project's NAO H25 model (the balancer's URDF).
    pub fn nao() -> Result<Self, ViewError> {
        let model = RobotModel::nao_h25().map_err(|e| ViewError::Robot(e.to_string()))?;
        let map = JointMap::new(&model).map_err(|e| ViewError::Robot(e.to_string()))?;
        let sole = |n: &str| {
            model
                .link_index(n)
                .map_err(|e| ViewError::Robot(e.to_string()))
        };
        let soles = [sole("l_sole")?, sole("r_sole")?];
        let links = model.links();
        let tf = FrameTransforms {
            transforms: links
                .iter()
                .map(|l| {
                    let parent = l.parent.map_or(FOOTPRINT_FRAME, |p| links[p].name.as_str());
                    transform(parent, &l.name, 0, [0.0; 3], [0.0, 0.0, 0.0, 1.0])
                })
                .collect(),
        };
        let bones = links.iter().filter(|l| l.parent.is_some()).count();
        let figure = stick_figure_message(2 * bones);
        Ok(Self {
            kin: Kinematics::new(&model),
            dofs: vec![0.0; model.dof_count()],
            model,
            map,
            soles,
            lift: 0.0,
            ready: false,
            stamp_ns: 0,
            tf,
            figure,
        })
    }

    /// Forward kinematics of joint state `js` (rad), the torso lifted so the lower
    /// sole touches the ground, and both messages updated. A non-finite state is
    /// refused and the last one kept.
    pub fn update(&mut self, js: &JointState) -> Result<(), ViewError> {
        self.map.slots_to_dofs(&js.position, &mut self.dofs);
        self.kin
            .update(&self.model, &Isometry3::identity(), &self.dofs)
            .map_err(|e| ViewError::Robot(e.to_string()))?;
        let lowest = self
            .soles
            .iter()
            .map(|&s| self.kin.pose(s).translation.z)
            .fold(f64::INFINITY, f64::min);
        self.lift = -lowest;
        self.ready = true;
        self.stamp_ns = js.header.stamp_ns;
        let stamp = timestamp(self.stamp_ns);
        let links = self.model.links();
        for (i, (link, t)) in links.iter().zip(self.tf.transforms.iter_mut()).enumerate() {
            let rel = match link.parent {
                Some(p) => self.kin.pose(p).inverse() * self.kin.pose(i),
                None => Translation3::new(0.0, 0.0, self.lift) * *self.kin.pose(i),
            };
            let (v, q) = (rel.translation, rel.rotation.quaternion());
            t.timestamp = Some(stamp);
            t.translation = Some(Vector3 {
                x: v.x,
                y: v.y,
                z: v.z,
            });
            t.rotation = Some(foxglove::messages::Quaternion {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            });
        }
        let lift = self.lift;
        let point = |i: usize| {
            let t = self.kin.pose(i).translation;
            Point3 {
                x: t.x,
                y: t.y,
                z: t.z + lift,
            }
        };
        let e = &mut self.figure.entities[0];
        e.timestamp = Some(stamp);
        let pts = &mut e.lines[0].points;
        let mut k = 0;
        for (i, link) in links.iter().enumerate() {
            if let Some(p) = link.parent {
                pts[k] = point(p);
                pts[k + 1] = point(i);
                k += 2;
            }
        }
        let c = self.kin.com();
        e.spheres[0].pose = Some(scene::pose([c.x, c.y, c.z + lift], [0.0, 0.0, 0.0, 1.0]));
        Ok(())
    }

    fn link_pose_of(&self, i: usize) -> Isometry3<f64> {
        Translation3::new(0.0, 0.0, self.lift) * *self.kin.pose(i)
    }

    /// Whether a joint state has been through [`RobotFrames::update`].
    pub fn ready(&self) -> bool {
        self.ready
    }

    /// World (footprint-frame) pose of link `i`.
    pub fn link_pose(&self, i: usize) -> Isometry3<f64> {
        self.link_pose_of(i)
    }

    /// The model (link names and tree).
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// One transform per link: footprint -> root, then each parent link -> link, at
    /// the joint state's stamp.
    pub fn transforms(&self) -> &FrameTransforms {
        &self.tf
    }

    /// [`RobotFrames::transforms`], to append other frames to for one message (truncate
    /// back to the links after logging it).
    pub fn transforms_mut(&mut self) -> &mut FrameTransforms {
        &mut self.tf
    }

    /// The links as a stick figure in the footprint frame: a line from each link's
    /// origin to its parent's, and the CoM as a sphere.
    pub fn stick_figure(&self) -> &SceneUpdate {
        &self.figure
    }
}

/// The stick figure's message with `points` line points, all at the origin.
fn stick_figure_message(points: usize) -> SceneUpdate {
    let origin = Point3 {
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };
    let lines = scene::line(
        line_primitive::Type::LineList,
        0.015,
        Color {
            r: 0.2,
            g: 0.4,
            b: 1.0,
            a: 1.0,
        },
        vec![origin; points],
    );
    let com = foxglove::messages::SpherePrimitive {
        pose: Some(scene::pose([0.0; 3], [0.0, 0.0, 0.0, 1.0])),
        size: Some(Vector3 {
            x: 0.03,
            y: 0.03,
            z: 0.03,
        }),
        color: Some(Color {
            r: 1.0,
            g: 0.1,
            b: 0.1,
            a: 1.0,
        }),
    };
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(timestamp(0)),
            frame_id: FOOTPRINT_FRAME.to_string(),
            id: "robot".into(),
            lines: vec![lines],
            spheres: vec![com],
            ..Default::default()
        }],
    }
}

/// The yaw (rad about +z) of a scalar-last unit quaternion.
pub fn yaw_of(q: [f64; 4]) -> f64 {
    let [x, y, z, w] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// `map -> robot/footprint`: the ground projection (x, y, yaw) of the robot's map pose.
pub fn footprint_transform(p: &Pose) -> FrameTransform {
    let (o, q) = (p.position, p.orientation);
    let yaw = yaw_of([q.x, q.y, q.z, q.w]);
    transform(
        MAP_FRAME,
        FOOTPRINT_FRAME,
        p.header.stamp_ns,
        [o.x, o.y, 0.0],
        yaw_quat(yaw),
    )
}

/// The number of the NAO's wire joint slots, for sizing checks.
pub const SLOTS: usize = nao_joints::NAO_JOINT_COUNT;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standing_nao_has_a_transform_per_link_and_its_soles_on_the_ground() {
        let mut r = RobotFrames::nao().unwrap();
        let mut js = JointState::default();
        js.header.stamp_ns = 40_000_000;
        r.update(&js).unwrap();
        let tf = r.transforms();
        assert_eq!(tf.transforms.len(), r.model().links().len());
        assert_eq!(tf.transforms[0].parent_frame_id, FOOTPRINT_FRAME);
        assert_eq!(tf.transforms[0].child_frame_id, r.model().links()[0].name);
        // With straight legs both soles are on z = 0 and the torso is above them by the
        // leg's length (NAO H25: thigh 0.100 + tibia 0.1029 + foot 0.04519 + hip 0.085).
        let z = |n: &str| r.link_pose(r.model().link_index(n).unwrap()).translation.z;
        assert!(z("l_sole").abs() < 1e-12 && z("r_sole").abs() < 1e-12);
        let torso = r.link_pose(0).translation.z;
        assert!((torso - 0.333).abs() < 0.01, "torso at {torso} m");
        // Each child frame's parent is a frame that the list itself (or the footprint) defines.
        for t in &tf.transforms[1..] {
            assert!(
                tf.transforms
                    .iter()
                    .any(|u| u.child_frame_id == t.parent_frame_id),
                "{} has no parent in the tree",
                t.child_frame_id
            );
        }
        let fig = r.stick_figure();
        assert_eq!(
            fig.entities[0].lines[0].points.len(),
            2 * (r.model().links().len() - 1)
        );
    }

    #[test]
    fn the_footprint_is_the_ground_projection_of_the_pose() {
        let q = yaw_quat(0.5);
        let p = Pose {
            position: ambit_schemas::Vec3 {
                x: 1.0,
                y: 2.0,
                z: 0.3,
            },
            orientation: ambit_schemas::Quat {
                x: q[0],
                y: q[1],
                z: q[2],
                w: q[3],
            },
            ..Default::default()
        };
        let t = footprint_transform(&p);
        let v = t.translation.unwrap();
        assert_eq!((v.x, v.y, v.z), (1.0, 2.0, 0.0));
        let r = t.rotation.unwrap();
        assert!((yaw_of([r.x, r.y, r.z, r.w]) - 0.5).abs() < 1e-12);
    }
}
