//! `RobotModel`: a kinematic tree with inertials, loaded from URDF (via `urdf-rs`).
//!
//! Links are stored in topological order (root first) so forward kinematics is one pass.
//! Each revolute/continuous joint that is not a `<mimic>` is one degree of freedom
//! (a "dof"); mimic joints follow their master with `multiplier * q + offset`.

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use super::error::BalanceError;

/// The NAO H25 V5.0 description authored for this project (`robots/nao_h25_v50.urdf`).
pub const NAO_H25_V50_URDF: &str = include_str!("../../../robots/nao_h25_v50.urdf");

/// How a link moves relative to its parent.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkJoint {
    /// Rigidly attached (URDF `fixed`), or the root.
    Fixed,
    /// Rotation about `axis` (in the joint frame) by `multiplier * q[dof] + offset` rad.
    Revolute {
        /// Unit rotation axis in the joint frame.
        axis: Unit<Vector3<f64>>,
        /// Index of the driving degree of freedom.
        dof: usize,
        /// 1 for an independent joint; the URDF mimic multiplier otherwise.
        multiplier: f64,
        /// 0 for an independent joint; the URDF mimic offset (rad) otherwise.
        offset: f64,
    },
}

/// One rigid body of the tree.
#[derive(Debug, Clone)]
pub struct Link {
    /// URDF link name.
    pub name: String,
    /// URDF name of the joint that attaches this link (None for the root).
    pub joint_name: Option<String>,
    /// Parent link index (None for the root).
    pub parent: Option<usize>,
    /// Joint frame relative to the parent link frame (URDF joint `<origin>`).
    pub origin: Isometry3<f64>,
    /// The joint between parent and this link.
    pub joint: LinkJoint,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the CoM in the inertial frame, kg m^2.
    pub inertia: Matrix3<f64>,
}

/// One independent degree of freedom (a non-mimic revolute joint) with its limits.
#[derive(Debug, Clone)]
pub struct Dof {
    /// URDF joint name.
    pub name: String,
    /// Link that this joint moves.
    pub link: usize,
    /// Lower position limit, rad (mimic followers' limits folded in).
    pub lower: f64,
    /// Upper position limit, rad.
    pub upper: f64,
    /// Velocity limit, rad/s (mimic followers' limits folded in).
    pub velocity: f64,
    /// Effort limit, N m.
    pub effort: f64,
}

/// A kinematic tree with masses: the robot the balancer controls.
#[derive(Debug, Clone)]
pub struct RobotModel {
    name: String,
    links: Vec<Link>,
    dofs: Vec<Dof>,
    total_mass: f64,
}

impl RobotModel {
    /// The project's NAO H25 V5.0 model (25 dof, 5.305 kg), from the embedded URDF.
    pub fn nao_h25() -> Result<Self, BalanceError> {
        Self::from_urdf_str(NAO_H25_V50_URDF, "robots/nao_h25_v50.urdf")
    }

    /// Loads a URDF file.
    pub fn from_urdf_file(path: &std::path::Path) -> Result<Self, BalanceError> {
        let text = std::fs::read_to_string(path).map_err(|e| BalanceError::UrdfParse {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_urdf_str(&text, &path.display().to_string())
    }

    /// Parses URDF text; `path` only names the source in error messages.
    pub fn from_urdf_str(text: &str, path: &str) -> Result<Self, BalanceError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| BalanceError::UrdfParse {
            path: path.to_string(),
            message: e.to_string(),
        })?;
        let invalid = |needle: &str, message: String, hint: &str| {
            let (line, column) = locate(text, needle);
            BalanceError::UrdfInvalid {
                path: path.to_string(),
                line,
                column,
                message,
                hint: hint.to_string(),
            }
        };

        // Find the root: the one link that is no joint's child.
        let is_child = |name: &str| robot.joints.iter().any(|j| j.child.link == name);
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !is_child(n))
            .collect();
        if roots.len() != 1 {
            return Err(invalid(
                "<robot",
                format!("expected exactly one root link, found {roots:?}"),
                "connect every link to one tree with joints",
            ));
        }
        for j in &robot.joints {
            for l in [&j.parent.link, &j.child.link] {
                if !robot.links.iter().any(|k| &k.name == l) {
                    return Err(invalid(
                        &format!("name=\"{}\"", j.name),
                        format!("joint `{}` refers to unknown link `{l}`", j.name),
                        "declare the link or fix the joint's parent/child",
                    ));
                }
            }
        }

        // Breadth-first from the root gives a topological order.
        let mut links: Vec<Link> = Vec::with_capacity(robot.links.len());
        let mut joint_of_link: Vec<Option<&urdf_rs::Joint>> = Vec::new();
        let link_data = |name: &str| robot.links.iter().find(|l| l.name == name);
        let push_link =
            |links: &mut Vec<Link>, name: &str, parent, joint: Option<&urdf_rs::Joint>| {
                let data = link_data(name).expect("checked above");
                let i = &data.inertial;
                let origin = joint
                    .map(|j| pose_to_isometry(&j.origin))
                    .unwrap_or_else(Isometry3::identity);
                let inertial_frame = pose_to_isometry(&i.origin);
                links.push(Link {
                    name: name.to_string(),
                    joint_name: joint.map(|j| j.name.clone()),
                    parent,
                    origin,
                    joint: LinkJoint::Fixed,
                    mass: i.mass.value,
                    com: inertial_frame.translation.vector,
                    inertia: Matrix3::new(
                        i.inertia.ixx,
                        i.inertia.ixy,
                        i.inertia.ixz,
                        i.inertia.ixy,
                        i.inertia.iyy,
                        i.inertia.iyz,
                        i.inertia.ixz,
                        i.inertia.iyz,
                        i.inertia.izz,
                    ),
                });
            };
        push_link(&mut links, roots[0], None, None);
        joint_of_link.push(None);
        let mut head = 0;
        while head < links.len() {
            let parent_name = links[head].name.clone();
            for j in robot.joints.iter().filter(|j| j.parent.link == parent_name) {
                if links.iter().any(|l| l.name == j.child.link) {
                    return Err(invalid(
                        &format!("name=\"{}\"", j.name),
                        format!(
                            "link `{}` has two parents (joint `{}`)",
                            j.child.link, j.name
                        ),
                        "a URDF must be a tree: give each link one parent joint",
                    ));
                }
                push_link(&mut links, &j.child.link, Some(head), Some(j));
                joint_of_link.push(Some(j));
            }
            head += 1;
        }
        if links.len() != robot.links.len() {
            return Err(invalid(
                "<robot",
                "some links are not reachable from the root (a cycle?)".into(),
                "a URDF must be a tree",
            ));
        }

        // Independent dofs first, then resolve mimics against them.
        let mut dofs: Vec<Dof> = Vec::new();
        for (li, j) in joint_of_link.iter().enumerate() {
            let Some(j) = j else { continue };
            match j.joint_type {
                urdf_rs::JointType::Fixed => {}
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    if j.mimic.is_some() {
                        continue;
                    }
                    let continuous = j.joint_type == urdf_rs::JointType::Continuous;
                    let axis = unit_axis(&j.axis.xyz.0).ok_or_else(|| {
                        invalid(
                            &format!("name=\"{}\"", j.name),
                            format!("joint `{}` has a zero axis", j.name),
                            "give <axis xyz=\"..\"/> a non-zero direction",
                        )
                    })?;
                    if !continuous && j.limit.lower > j.limit.upper {
                        return Err(invalid(
                            &format!("name=\"{}\"", j.name),
                            format!("joint `{}` has lower limit > upper limit", j.name),
                            "swap <limit lower/upper>",
                        ));
                    }
                    if j.limit.velocity.is_nan() || j.limit.velocity <= 0.0 {
                        return Err(invalid(
                            &format!("name=\"{}\"", j.name),
                            format!("joint `{}` has no positive velocity limit", j.name),
                            "set <limit velocity=\"..\"/> in rad/s",
                        ));
                    }
                    links[li].joint = LinkJoint::Revolute {
                        axis,
                        dof: dofs.len(),
                        multiplier: 1.0,
                        offset: 0.0,
                    };
                    dofs.push(Dof {
                        name: j.name.clone(),
                        link: li,
                        lower: if continuous {
                            f64::NEG_INFINITY
                        } else {
                            j.limit.lower
                        },
                        upper: if continuous {
                            f64::INFINITY
                        } else {
                            j.limit.upper
                        },
                        velocity: j.limit.velocity,
                        effort: j.limit.effort,
                    });
                }
                ref other => {
                    return Err(invalid(
                        &format!("name=\"{}\"", j.name),
                        format!("joint `{}` has unsupported type {other:?}", j.name),
                        "the balancer supports revolute, continuous and fixed joints",
                    ));
                }
            }
        }
        for (li, j) in joint_of_link.iter().enumerate() {
            let Some(j) = j else { continue };
            let Some(m) = &j.mimic else { continue };
            if j.joint_type == urdf_rs::JointType::Fixed {
                continue;
            }
            let Some(dof) = dofs.iter().position(|d| d.name == m.joint) else {
                return Err(invalid(
                    &format!("name=\"{}\"", j.name),
                    format!(
                        "joint `{}` mimics `{}`, which is not an independent joint",
                        j.name, m.joint
                    ),
                    "mimic a revolute joint that has no <mimic> itself",
                ));
            };
            let axis = unit_axis(&j.axis.xyz.0).ok_or_else(|| {
                invalid(
                    &format!("name=\"{}\"", j.name),
                    format!("joint `{}` has a zero axis", j.name),
                    "give <axis xyz=\"..\"/> a non-zero direction",
                )
            })?;
            let multiplier = m.multiplier.unwrap_or(1.0);
            let offset = m.offset.unwrap_or(0.0);
            if multiplier == 0.0 {
                return Err(invalid(
                    &format!("name=\"{}\"", j.name),
                    format!("joint `{}` has mimic multiplier 0", j.name),
                    "use a fixed joint instead",
                ));
            }
            // Fold the follower's limits into the master's so a limit-respecting master
            // keeps the follower inside its own limits too.
            let d = &mut dofs[dof];
            if j.joint_type == urdf_rs::JointType::Revolute {
                let (a, b) = (
                    (j.limit.lower - offset) / multiplier,
                    (j.limit.upper - offset) / multiplier,
                );
                d.lower = d.lower.max(a.min(b));
                d.upper = d.upper.min(a.max(b));
            }
            if j.limit.velocity > 0.0 {
                d.velocity = d.velocity.min(j.limit.velocity / multiplier.abs());
            }
            links[li].joint = LinkJoint::Revolute {
                axis,
                dof,
                multiplier,
                offset,
            };
        }
        let total_mass = links.iter().map(|l| l.mass).sum();
        Ok(Self {
            name: robot.name,
            links,
            dofs,
            total_mass,
        })
    }

    /// Robot name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Links in topological order (index 0 is the root).
    pub fn links(&self) -> &[Link] {
        &self.links
    }
    /// Independent degrees of freedom, in `q` order.
    pub fn dofs(&self) -> &[Dof] {
        &self.dofs
    }
    /// Number of independent degrees of freedom.
    pub fn dof_count(&self) -> usize {
        self.dofs.len()
    }
    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }
    /// Index of a link (frame) by name.
    pub fn link_index(&self, name: &str) -> Result<usize, BalanceError> {
        self.links
            .iter()
            .position(|l| l.name == name)
            .ok_or_else(|| BalanceError::UnknownFrame(name.to_string()))
    }
    /// Index of an independent joint by name.
    pub fn dof_index(&self, name: &str) -> Result<usize, BalanceError> {
        self.dofs
            .iter()
            .position(|d| d.name == name)
            .ok_or_else(|| BalanceError::UnknownJoint(name.to_string()))
    }
    /// True when `ancestor` is `link` or lies on its path to the root.
    pub fn is_ancestor(&self, ancestor: usize, link: usize) -> bool {
        let mut l = Some(link);
        while let Some(i) = l {
            if i == ancestor {
                return true;
            }
            l = self.links[i].parent;
        }
        false
    }
}

fn unit_axis(xyz: &[f64; 3]) -> Option<Unit<Vector3<f64>>> {
    let v = Vector3::new(xyz[0], xyz[1], xyz[2]);
    (v.norm() > 1e-9).then(|| Unit::new_normalize(v))
}

fn pose_to_isometry(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    // URDF rpy: fixed-axis roll about X, then pitch about Y, then yaw about Z.
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

/// 1-based (line, column) of the first occurrence of `needle`, (0, 0) if absent.
fn locate(text: &str, needle: &str) -> (usize, usize) {
    match text.find(needle) {
        Some(off) => {
            let before = &text[..off];
            let line = before.matches('\n').count() + 1;
            let column = off - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            (line, column)
        }
        None => (0, 0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nao_has_25_dofs_and_5305_grams() {
        let m = RobotModel::nao_h25().unwrap();
        assert_eq!(m.dof_count(), 25);
        assert!(
            (m.total_mass() - 5.30535).abs() < 1e-4,
            "{}",
            m.total_mass()
        );
        let r = m.link_index("RPelvis").unwrap();
        match &m.links()[r].joint {
            LinkJoint::Revolute {
                dof, multiplier, ..
            } => {
                assert_eq!(m.dofs()[*dof].name, "LHipYawPitch");
                assert_eq!(*multiplier, 1.0);
            }
            j => panic!("RHipYawPitch should mimic, got {j:?}"),
        }
    }

    #[test]
    fn bad_urdf_names_line_and_hint() {
        let text = "<robot name=\"r\">\n  <link name=\"a\"/>\n  <link name=\"b\"/>\n  <joint name=\"j\" type=\"prismatic\">\n    <parent link=\"a\"/><child link=\"b\"/>\n    <limit lower=\"0\" upper=\"1\" effort=\"1\" velocity=\"1\"/>\n  </joint>\n</robot>\n";
        let e = RobotModel::from_urdf_str(text, "x.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("x.urdf:4:10:"), "{e}");
        assert!(e.contains("Prismatic") && e.contains("hint"), "{e}");
    }
}
