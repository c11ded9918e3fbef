//! `Goal`: one [`PlanTarget`] read into the balancer's terms (sole frames, not sole-box
//! centres), the secant target between two goals, and the safe-mode stance.

use ambit_walk::Foot;
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector2, Vector3};

use super::config::ContactConfig;
use super::kinematics::Kinematics;
use super::plan_target::PlanTarget;
use super::qp::pose_error;
use super::support::{MAX_CONTACTS, SoleRect, SupportPolygon};
use super::target::{BalanceTarget, ComTarget, FootTarget, FrameTarget};

/// The foot of a [`PlanTarget`] that a contact frame reads (`l_sole` the left, `r_sole`
/// the right), `None` for any other frame.
pub fn plan_foot_of_frame(frame: &str) -> Option<Foot> {
    match frame {
        "l_sole" => Some(Foot::Left),
        "r_sole" => Some(Foot::Right),
        _ => None,
    }
}

/// A target as poses in the planner's frame (m, unit quaternions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    /// Torso (root link) pose.
    pub torso: Isometry3<f64>,
    /// Centre of mass, m.
    pub com: Vector3<f64>,
    /// Sole-frame pose per configured contact (same order).
    pub feet: [Isometry3<f64>; MAX_CONTACTS],
    /// Contact flag per configured contact.
    pub contact: [bool; MAX_CONTACTS],
}

fn iso(p: &Vector3<f64>, q: &Quaternion<f64>) -> Option<Isometry3<f64>> {
    let ok = [p.x, p.y, p.z, q.w, q.i, q.j, q.k]
        .iter()
        .all(|v| v.is_finite())
        && (q.norm() - 1.0).abs() < 1e-3;
    ok.then(|| {
        Isometry3::from_parts(
            Translation3::new(p.x, p.y, p.z),
            UnitQuaternion::from_quaternion(*q),
        )
    })
}

/// Sole-box centre of `rect` in its sole frame, m.
fn centre(rect: &SoleRect) -> Vector3<f64> {
    Vector3::new(
        0.5 * (rect.x_min + rect.x_max),
        0.5 * (rect.y_min + rect.y_max),
        0.0,
    )
}

impl Goal {
    /// Reads a plan: a foot's `position` is its sole-box centre, moved here to the sole
    /// frame with each contact's rectangle; `feet` is the plan's foot each contact reads.
    /// `None` for a non-finite or non-unit field, or no foot in contact.
    pub fn from_plan(m: &PlanTarget, contacts: &[ContactConfig], feet: &[Foot]) -> Option<Self> {
        let torso = iso(&m.torso_position, &m.torso_orientation)?;
        let com = m.com;
        if !com.iter().all(|v| v.is_finite()) {
            return None;
        }
        let mut goal = Goal {
            torso,
            com,
            feet: [Isometry3::identity(); MAX_CONTACTS],
            contact: [false; MAX_CONTACTS],
        };
        for (ci, (c, &which)) in contacts.iter().zip(feet).enumerate() {
            let f = m.foot(which);
            let centre_pose = iso(&f.position, &f.orientation)?;
            goal.feet[ci] = centre_pose * Translation3::from(-centre(&c.rect()));
            goal.contact[ci] = f.contact;
        }
        goal.contact[..contacts.len()]
            .iter()
            .any(|&c| c)
            .then_some(goal)
    }

    /// True when no foot that both goals have down moved between them (more than 1 mm or
    /// 0.01 rad): a planner keeps its stance feet still, so a jump means it restarted in
    /// a new frame (e.g. the walk's reset at an episode start) and no secant across the
    /// two frames means anything.
    pub fn same_frame(&self, other: &Goal, contacts: usize) -> bool {
        (0..contacts.min(MAX_CONTACTS))
            .filter(|&ci| self.contact[ci] && other.contact[ci])
            .all(|ci| {
                let e = pose_error(&self.feet[ci], &other.feet[ci]);
                e.fixed_rows::<3>(0).norm() <= 1e-3 && e.fixed_rows::<3>(3).norm() <= 0.01
            })
    }

    /// The double-support stance of safe mode, in the balancer's world: every sole on the
    /// ground below where it is (height of `ground_z`), the CoM over the centre of their
    /// polygon at its current height, the torso where it is. `kin` at the current state.
    pub fn safe_stance(
        kin: &Kinematics,
        contact_links: &[usize],
        contacts: &[ContactConfig],
        ground_z: f64,
    ) -> Self {
        let mut goal = Goal {
            torso: *kin.base(),
            com: kin.com(),
            feet: [Isometry3::identity(); MAX_CONTACTS],
            contact: [false; MAX_CONTACTS],
        };
        let mut soles = [(Isometry3::identity(), SoleRect::NAO_LEFT); MAX_CONTACTS];
        for (ci, (&link, c)) in contact_links.iter().zip(contacts).enumerate() {
            goal.feet[ci] = super::qp::ground_projection(kin.pose(link), ground_z);
            goal.contact[ci] = true;
            soles[ci] = (goal.feet[ci], c.rect());
        }
        let polygon = SupportPolygon::from_soles(&soles[..contacts.len()]);
        let v = polygon.vertices();
        let mid = v.iter().fold(Vector2::zeros(), |a, p| a + p) / v.len().max(1) as f64;
        goal.com.x = mid.x;
        goal.com.y = mid.y;
        goal
    }

    /// The step target from the goal due now (`from`) to the goal at the end of the period
    /// (`to`): poses of `from`, secant twists, contacts of `to`. Writes into `out` (its
    /// `feet` must already hold one entry per contact; no allocation).
    pub fn secant(from: &Goal, to: &Goal, dt: f64, with_com: bool, out: &mut BalanceTarget) {
        out.torso = FrameTarget {
            pose: from.torso,
            twist: pose_error(&from.torso, &to.torso) / dt,
        };
        out.com = with_com.then(|| ComTarget {
            position: from.com,
            velocity: (to.com - from.com) / dt,
        });
        for (ci, f) in out.feet.iter_mut().enumerate() {
            *f = FootTarget {
                contact: to.contact[ci],
                sole: FrameTarget {
                    pose: from.feet[ci],
                    twist: pose_error(&from.feet[ci], &to.feet[ci]) / dt,
                },
            };
        }
    }

    /// Midpoint and mean heading of the soles, `[x, y, yaw]` (m, rad).
    pub fn feet_midpoint(feet: &[Isometry3<f64>]) -> [f64; 3] {
        let n = feet.len().max(1) as f64;
        let p = feet
            .iter()
            .fold(Point3::origin(), |a, f| a + f.translation.vector / n);
        let (s, c) = feet.iter().fold((0.0, 0.0), |(s, c), f| {
            let h = f.rotation * Vector3::x();
            let yaw = h.y.atan2(h.x);
            (s + yaw.sin(), c + yaw.cos())
        });
        [p.x, p.y, f64::atan2(s, c)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan_target::PlanFoot;

    #[test]
    fn sole_centre_moves_to_the_sole_frame() {
        let contacts = crate::BalanceConfig::default().contacts;
        let yaw = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let level = Quaternion::identity();
        let foot = |position, orientation, contact| PlanFoot {
            position,
            orientation,
            contact,
        };
        // Left sole centre (0.0315, 0.006) in its frame; turned by 90 deg it is at
        // (-0.006, 0.0315) from the sole frame.
        let mut m = PlanTarget {
            torso_position: Vector3::zeros(),
            torso_orientation: level,
            com: Vector3::zeros(),
            left_foot: foot(
                Vector3::new(1.0 - 0.006, 2.0 + 0.0315, 0.0),
                *yaw.quaternion(),
                true,
            ),
            right_foot: foot(Vector3::zeros(), level, false),
        };
        let sides = [Foot::Left, Foot::Right];
        let g = Goal::from_plan(&m, &contacts, &sides).unwrap();
        assert!((g.feet[0].translation.vector - Vector3::new(1.0, 2.0, 0.0)).norm() < 1e-12);
        assert_eq!(g.contact[..2], [true, false]);
        m.left_foot.contact = false;
        assert!(Goal::from_plan(&m, &contacts, &sides).is_none());
        m.left_foot.contact = true;
        m.torso_orientation = Quaternion::new(0.5, 0.0, 0.0, 0.0);
        assert!(
            Goal::from_plan(&m, &contacts, &sides).is_none(),
            "not a unit quaternion"
        );
    }

    #[test]
    fn a_stance_foot_that_jumps_means_a_new_frame() {
        let g = Goal {
            torso: Isometry3::identity(),
            com: Vector3::zeros(),
            feet: [
                Isometry3::translation(0.0, 0.05, 0.0),
                Isometry3::translation(0.0, -0.05, 0.0),
            ],
            contact: [true, false],
        };
        let mut h = g;
        // The swing foot and the torso may move freely.
        h.feet[1] = Isometry3::translation(0.04, -0.05, 0.01);
        h.torso = Isometry3::translation(0.01, 0.0, 0.0);
        assert!(g.same_frame(&h, 2));
        // The stance foot 2 mm away: the planner restarted.
        h.feet[0] = Isometry3::translation(0.002, 0.05, 0.0);
        assert!(!g.same_frame(&h, 2));
        // ... unless it is not down in both.
        h.contact[0] = false;
        h.contact[1] = true;
        assert!(g.same_frame(&h, 2));
    }
}
