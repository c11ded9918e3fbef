//! `Kinematics`: forward kinematics, frame and CoM Jacobians for a `RobotModel`.
//!
//! Generalised velocity convention (used everywhere in the balancer):
//! `nu = [v_base (3, m/s, world), omega_base (3, rad/s, world), qdot (dof, rad/s)]`,
//! where `v_base` is the velocity of the root-link origin. A frame Jacobian maps `nu` to
//! `[v_point; omega]` of a frame origin, both in the world frame.

use nalgebra::{DMatrix, Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::error::BalanceError;
use super::model::{LinkJoint, RobotModel};

/// Number of floating-base velocity coordinates.
pub const BASE_DOF: usize = 6;

/// Kinematic state of a model at one configuration; buffers are allocated once in `new`.
#[derive(Debug, Clone)]
pub struct Kinematics {
    base: Isometry3<f64>,
    link_pose: Vec<Isometry3<f64>>,
    /// World joint axis per link (zero for fixed joints).
    axis_world: Vec<Vector3<f64>>,
    /// Mass of each link's subtree, kg.
    subtree_mass: Vec<f64>,
    /// Mass-weighted CoM sum of each link's subtree, kg m.
    subtree_moment: Vec<Vector3<f64>>,
    com: Vector3<f64>,
}

impl Kinematics {
    /// Allocates the buffers for `model`.
    pub fn new(model: &RobotModel) -> Self {
        let n = model.links().len();
        Self {
            base: Isometry3::identity(),
            link_pose: vec![Isometry3::identity(); n],
            axis_world: vec![Vector3::zeros(); n],
            subtree_mass: vec![0.0; n],
            subtree_moment: vec![Vector3::zeros(); n],
            com: Vector3::zeros(),
        }
    }

    /// Forward kinematics and CoM for base pose `base` (world) and joint positions `q` (rad).
    pub fn update(
        &mut self,
        model: &RobotModel,
        base: &Isometry3<f64>,
        q: &[f64],
    ) -> Result<(), BalanceError> {
        if q.len() != model.dof_count() {
            return Err(BalanceError::Dimension {
                what: "joint positions",
                expected: model.dof_count(),
                got: q.len(),
            });
        }
        if q.iter().any(|v| !v.is_finite()) {
            return Err(BalanceError::NonFinite("joint positions"));
        }
        self.base = *base;
        let links = model.links();
        for (i, link) in links.iter().enumerate() {
            let parent = link.parent.map_or(*base, |p| self.link_pose[p]);
            let joint_frame = parent * link.origin;
            match &link.joint {
                LinkJoint::Fixed => {
                    self.link_pose[i] = joint_frame;
                    self.axis_world[i] = Vector3::zeros();
                }
                LinkJoint::Revolute {
                    axis,
                    dof,
                    multiplier,
                    offset,
                } => {
                    let angle = multiplier * q[*dof] + offset;
                    let rot = UnitQuaternion::from_axis_angle(axis, angle);
                    self.link_pose[i] =
                        joint_frame * Isometry3::from_parts(Translation3::identity(), rot);
                    self.axis_world[i] = joint_frame.rotation * axis.into_inner();
                }
            }
        }
        // Subtree sums, leaves first (links are topologically ordered).
        for (i, link) in links.iter().enumerate() {
            self.subtree_mass[i] = link.mass;
            self.subtree_moment[i] =
                (self.link_pose[i] * Point3::from(link.com)).coords * link.mass;
        }
        for i in (1..links.len()).rev() {
            if let Some(p) = links[i].parent {
                let (m, c) = (self.subtree_mass[i], self.subtree_moment[i]);
                self.subtree_mass[p] += m;
                self.subtree_moment[p] += c;
            }
        }
        self.com = self.subtree_moment[0] / self.subtree_mass[0].max(f64::MIN_POSITIVE);
        Ok(())
    }

    /// Base (root link) pose in the world.
    pub fn base(&self) -> &Isometry3<f64> {
        &self.base
    }

    /// World pose of link `link`.
    pub fn pose(&self, link: usize) -> &Isometry3<f64> {
        &self.link_pose[link]
    }

    /// Whole-body centre of mass in the world, m.
    pub fn com(&self) -> Vector3<f64> {
        self.com
    }

    /// Frame Jacobian of `link`'s origin, written into `out` (6 x (6 + dof)).
    /// Rows: linear velocity of the origin (m/s), then angular velocity (rad/s), world frame.
    pub fn frame_jacobian(&self, model: &RobotModel, link: usize, out: &mut DMatrix<f64>) {
        debug_assert_eq!(out.shape(), (6, BASE_DOF + model.dof_count()));
        out.fill(0.0);
        let p = self.link_pose[link].translation.vector;
        let r = p - self.base.translation.vector;
        for k in 0..3 {
            out[(k, k)] = 1.0;
            out[(3 + k, 3 + k)] = 1.0;
        }
        // v = v_b + omega x r = v_b - [r]x omega
        out[(0, 4)] = r.z;
        out[(0, 5)] = -r.y;
        out[(1, 3)] = -r.z;
        out[(1, 5)] = r.x;
        out[(2, 3)] = r.y;
        out[(2, 4)] = -r.x;
        let links = model.links();
        let mut cur = Some(link);
        while let Some(i) = cur {
            if let LinkJoint::Revolute {
                dof, multiplier, ..
            } = &links[i].joint
            {
                let a = self.axis_world[i];
                let o = self.link_pose[i].translation.vector;
                let lin = a.cross(&(p - o)) * *multiplier;
                let col = BASE_DOF + dof;
                for k in 0..3 {
                    out[(k, col)] += lin[k];
                    out[(3 + k, col)] += a[k] * multiplier;
                }
            }
            cur = links[i].parent;
        }
    }

    /// CoM Jacobian (3 x (6 + dof), m/s per unit of `nu`) written into `out`.
    pub fn com_jacobian(&self, model: &RobotModel, out: &mut DMatrix<f64>) {
        debug_assert_eq!(out.shape(), (3, BASE_DOF + model.dof_count()));
        out.fill(0.0);
        let r = self.com - self.base.translation.vector;
        for k in 0..3 {
            out[(k, k)] = 1.0;
        }
        out[(0, 4)] = r.z;
        out[(0, 5)] = -r.y;
        out[(1, 3)] = -r.z;
        out[(1, 5)] = r.x;
        out[(2, 3)] = r.y;
        out[(2, 4)] = -r.x;
        let total = self.subtree_mass[0];
        for (i, link) in model.links().iter().enumerate() {
            if let LinkJoint::Revolute {
                dof, multiplier, ..
            } = &link.joint
            {
                let m = self.subtree_mass[i];
                if m <= 0.0 {
                    continue;
                }
                let c_sub = self.subtree_moment[i] / m;
                let o = self.link_pose[i].translation.vector;
                let lin = self.axis_world[i].cross(&(c_sub - o)) * (m / total * multiplier);
                for k in 0..3 {
                    out[(k, BASE_DOF + dof)] += lin[k];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nao() -> RobotModel {
        RobotModel::nao_h25().unwrap()
    }

    #[test]
    fn zero_pose_sole_and_com_match_hand_computation() {
        let m = nao();
        let mut k = Kinematics::new(&m);
        k.update(&m, &Isometry3::identity(), &vec![0.0; m.dof_count()])
            .unwrap();
        let ls = k.pose(m.link_index("l_sole").unwrap()).translation.vector;
        // hip z -0.085, thigh 0.100, tibia 0.1029, ankle-to-sole 0.04511
        assert!(
            (ls - Vector3::new(0.0, 0.05, -0.33301)).norm() < 1e-12,
            "{ls}"
        );
        let com_h = k.com().z - ls.z;
        assert!((com_h - 0.2975).abs() < 5e-4, "CoM height {com_h}");
    }
}
