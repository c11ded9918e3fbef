//! Inputs and outputs of one balancer step: `BalanceTarget`, `BalanceStep`, `BalanceStatus`.

use nalgebra::{DVector, Isometry3, Vector3, Vector6};

/// Desired pose and feed-forward twist of one frame (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTarget {
    /// Desired pose in the world.
    pub pose: Isometry3<f64>,
    /// Feed-forward `[v (m/s); omega (rad/s)]` in the world frame.
    pub twist: Vector6<f64>,
}

impl FrameTarget {
    /// Stay at `pose`.
    pub fn hold(pose: Isometry3<f64>) -> Self {
        Self {
            pose,
            twist: Vector6::zeros(),
        }
    }
}

/// Desired centre of mass and its feed-forward velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComTarget {
    /// Desired CoM position, m.
    pub position: Vector3<f64>,
    /// Feed-forward CoM velocity, m/s.
    pub velocity: Vector3<f64>,
}

/// One configured contact sole: does the plan put it on the ground, and where should it
/// be (its sole frame, not the sole-box centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootTarget {
    /// True when the plan has this foot bearing weight (stance), false while it swings.
    pub contact: bool,
    /// Planned sole-frame pose and feed-forward twist. For a stance foot the pose is where
    /// the plan believes it stands (used to re-express the targets, see
    /// [`BalanceTarget`]); for a swing foot it is the pose to track.
    pub sole: FrameTarget,
}

/// What the balancer should do this step.
///
/// Frames: when `feet` is given, every pose here is in the planner's frame (e.g. odom)
/// and the balancer re-expresses the whole target through its reference stance foot
/// (the pose the plan gives that foot is mapped onto where that foot really stands), so
/// odometry drift between the plan and the body never reaches the QP. When `feet` is
/// empty, poses are in the balancer's world frame and every configured contact stands.
#[derive(Debug, Clone, PartialEq)]
pub struct BalanceTarget {
    /// Torso (root link) target (weights `torso_weight_linear` / `_angular`).
    pub torso: FrameTarget,
    /// CoM target (weight `com_weight`); `None` = no CoM task (the CoM rows still hold).
    pub com: Option<ComTarget>,
    /// One per configured `contacts` entry, same order; empty = all stand.
    pub feet: Vec<FootTarget>,
    /// One target per configured `frame_tasks` entry, same order.
    pub frames: Vec<FrameTarget>,
}

impl BalanceTarget {
    /// A torso-only target: no CoM task, every contact stands, no frame tasks.
    pub fn torso_only(torso: FrameTarget) -> Self {
        Self {
            torso,
            com: None,
            feet: Vec::new(),
            frames: Vec::new(),
        }
    }
}

/// How the step was obtained, from best to most degraded. The order of sacrifice is
/// task first, then the feet's drift correction; balance is never given up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BalanceStatus {
    /// Optimal, no inequality bound the solution.
    Tracking,
    /// Optimal, but joint limits or the CoM constraint limited the task: the closest
    /// balanced motion.
    TaskLimited,
    /// The feet's drift correction conflicted with balance and was dropped this step
    /// (feet still held to first order).
    FeetRelaxed,
    /// The solver failed; zero velocity is commanded (always balanced).
    Hold,
}

impl BalanceStatus {
    /// All statuses, in order.
    pub const ALL: [BalanceStatus; 4] = [
        BalanceStatus::Tracking,
        BalanceStatus::TaskLimited,
        BalanceStatus::FeetRelaxed,
        BalanceStatus::Hold,
    ];
    /// Stable status code: the index in [`BalanceStatus::ALL`] (0 tracking ... 3 hold),
    /// also the balancer telemetry's `status` on the bus.
    pub fn code(self) -> u32 {
        match self {
            BalanceStatus::Tracking => 0,
            BalanceStatus::TaskLimited => 1,
            BalanceStatus::FeetRelaxed => 2,
            BalanceStatus::Hold => 3,
        }
    }

    /// Stable snake_case name (report keys; the telemetry's status names too).
    pub fn as_str(self) -> &'static str {
        match self {
            BalanceStatus::Tracking => "tracking",
            BalanceStatus::TaskLimited => "task_limited",
            BalanceStatus::FeetRelaxed => "feet_relaxed",
            BalanceStatus::Hold => "hold",
        }
    }
}

/// Result of one balancer step.
#[derive(Debug, Clone)]
pub struct BalanceStep {
    /// How it was obtained.
    pub status: BalanceStatus,
    /// Generalised velocity `[v_base; omega_base; qdot]` (m/s, rad/s), length 6 + dof.
    /// Excluded joints get 0.
    pub velocity: DVector<f64>,
    /// QP solves this step (more than 1 when a screened joint limit had to be added).
    pub solves: u32,
    /// clarabel interior-point iterations of the last solve (0 when it was not needed).
    pub iterations: u32,
    /// The last solve was the unconstrained minimiser (no row binds; clarabel skipped).
    pub unconstrained: bool,
    /// Joint-limit rows in the QP this step.
    pub limit_rows: usize,
    /// CoM ground projection's distance inside the (unshrunk) support polygon now, m.
    pub com_margin_m: f64,
    /// Predicted margin after the step (linearised), m.
    pub com_margin_next_m: f64,
    /// Contacts held fixed this step (one per configured contact; the rest swing).
    pub stance: [bool; super::support::MAX_CONTACTS],
    /// Largest distance of a swing sole from the pose due now (the previous command's
    /// outcome), m; 0 when no foot swings.
    pub swing_error_m: f64,
    /// Largest distance of a stance sole from where it stands, m.
    pub stance_drift_m: f64,
    /// Horizontal distance of the CoM from the CoM target due now (after the target was
    /// moved inside the support), m; 0 without a CoM task.
    pub com_error_m: f64,
    /// The plan lifts a foot the balancer still holds down (the CoM is not yet over the
    /// other foot): balance before the plan's timing.
    pub liftoff_held: bool,
}

impl BalanceStep {
    /// Joint velocities (rad/s), one per model dof.
    pub fn joint_velocities(&self) -> &[f64] {
        &self.velocity.as_slice()[super::kinematics::BASE_DOF..]
    }
}

#[cfg(test)]
mod tests {
    use super::BalanceStatus;

    /// Codes index `ALL`; names are distinct.
    #[test]
    fn status_codes_index_all() {
        for (i, s) in BalanceStatus::ALL.iter().enumerate() {
            assert_eq!(s.code(), i as u32);
            for t in &BalanceStatus::ALL[i + 1..] {
                assert_ne!(s.as_str(), t.as_str());
            }
        }
    }
}
