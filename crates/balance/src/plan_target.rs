//! `PlanTarget`: what a planner (the walk, the hula-hoop) asks the balancer to reach by
//! the end of a period, in the planner's frame (odom): torso pose, CoM and both feet at
//! their sole-box centres with their contact flags. Values are as the planner gave them;
//! the balancer checks them when it reads one ([`Goal::from_plan`]).
//!
//! [`Goal::from_plan`]: super::goal::Goal::from_plan

use ambit_walk::Foot;
use nalgebra::{Quaternion, Vector3};

/// One foot of a [`PlanTarget`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanFoot {
    /// Sole-box centre, m.
    pub position: Vector3<f64>,
    /// Sole orientation, a unit quaternion (as given: the norm is checked on reading).
    pub orientation: Quaternion<f64>,
    /// True when the foot bears weight (stance: the QP holds it), false while it swings.
    pub contact: bool,
}

/// A planner's target for one period (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanTarget {
    /// Torso (root link) position, m.
    pub torso_position: Vector3<f64>,
    /// Torso orientation, a unit quaternion (as given).
    pub torso_orientation: Quaternion<f64>,
    /// Desired centre of mass, m.
    pub com: Vector3<f64>,
    /// Left foot.
    pub left_foot: PlanFoot,
    /// Right foot.
    pub right_foot: PlanFoot,
}

impl PlanTarget {
    /// The target's `foot`.
    pub fn foot(&self, foot: Foot) -> &PlanFoot {
        match foot {
            Foot::Left => &self.left_foot,
            Foot::Right => &self.right_foot,
        }
    }
}
