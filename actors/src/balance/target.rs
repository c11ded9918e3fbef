//! Inputs and outputs of one balancer step: `BalanceTarget`, `BalanceStep`, `BalanceStatus`.

use nalgebra::{DVector, Isometry3, Vector6};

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

/// What the balancer should do this step: the torso task and the optional frame tasks.
#[derive(Debug, Clone, PartialEq)]
pub struct BalanceTarget {
    /// Torso (root link) target.
    pub torso: FrameTarget,
    /// One target per configured `frame_tasks` entry, same order.
    pub frames: Vec<FrameTarget>,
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
    /// Stable snake_case name (report keys).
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
    /// clarabel interior-point iterations of the last solve.
    pub iterations: u32,
    /// Joint-limit rows in the QP this step.
    pub limit_rows: usize,
    /// CoM ground projection's distance inside the (unshrunk) support polygon now, m.
    pub com_margin_m: f64,
    /// Predicted margin after the step (linearised), m.
    pub com_margin_next_m: f64,
}

impl BalanceStep {
    /// Joint velocities (rad/s), one per model dof.
    pub fn joint_velocities(&self) -> &[f64] {
        &self.velocity.as_slice()[super::kinematics::BASE_DOF..]
    }
}
