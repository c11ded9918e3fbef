//! What the whole-body balancer did this cycle: its QP solve and its outcome.

use crate::Header;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// One balancer cycle's solve telemetry (published by `balance.qp` beside its
/// `JointTargets`).
///
/// C layout (112 bytes, align 8):
/// ```c
/// struct ambit_BalanceTelemetry { ambit_Header header; uint64_t solve_ns;
///     double com_margin_m; double com_margin_next_m; double torso_error_m;
///     double torso_error_rad; double com_error_m; double swing_error_m;
///     double max_joint_speed_ratio; uint32_t status; uint32_t iterations;
///     uint32_t solves; uint32_t stance; uint32_t limit_rows; uint32_t safe_mode; };
/// ```
/// `solve_ns` ns of wall time for this cycle's QP (all its solves); `com_margin_m` m,
/// the CoM ground projection's signed distance inside the unshrunk support polygon now
/// (+ inside), `com_margin_next_m` the same predicted after the step; `torso_error_m` m
/// and `torso_error_rad` rad, the previous command's torso pose error against the
/// target due now (0 when no target was due or the torso has no position task);
/// `com_error_m` m, horizontal CoM error against the CoM target (0 without a CoM task);
/// `swing_error_m` m, the largest swing-sole error (0 in double support);
/// `max_joint_speed_ratio` the largest |qdot| / velocity limit commanded; `status` one of
/// [`BalanceTelemetry::TRACKING`] .. [`BalanceTelemetry::HOLD`]; `iterations` interior
/// point iterations of the last solve (0: no inequality was active, the unconstrained minimiser
/// was the optimum and clarabel was not called); `solves` QP solves this cycle (more than 1 when a
/// screened joint limit had to be added); `stance` bit i set when contact i was held
/// fixed (bit 0 left sole, bit 1 right sole on NAO); `limit_rows` joint-limit rows in
/// the QP; `safe_mode` 1 while the balancer holds its safe double-support stance.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::BalanceTelemetry")]
pub struct BalanceTelemetry {
    /// Common header.
    pub header: Header,
    /// Wall time of this cycle's QP, ns.
    pub solve_ns: u64,
    /// CoM ground projection's margin inside the support polygon now, m (+ inside).
    pub com_margin_m: f64,
    /// Predicted margin after the commanded step, m.
    pub com_margin_next_m: f64,
    /// Torso position error of the previous command, m.
    pub torso_error_m: f64,
    /// Torso orientation error of the previous command, rad.
    pub torso_error_rad: f64,
    /// Horizontal CoM error against the CoM target, m.
    pub com_error_m: f64,
    /// Largest swing-sole error, m.
    pub swing_error_m: f64,
    /// Largest commanded |joint speed| / its limit.
    pub max_joint_speed_ratio: f64,
    /// How the step was obtained: [`BalanceTelemetry::TRACKING`] .. [`BalanceTelemetry::HOLD`].
    pub status: u32,
    /// Interior-point iterations of the last solve (0: the unconstrained minimiser).
    pub iterations: u32,
    /// QP solves this cycle.
    pub solves: u32,
    /// Bit i set when contact i was held fixed.
    pub stance: u32,
    /// Joint-limit rows in the QP.
    pub limit_rows: u32,
    /// 1 in safe mode (the stable double-support stance), else 0.
    pub safe_mode: u32,
}

crate::impl_message!(BalanceTelemetry, "ambit::BalanceTelemetry");

impl BalanceTelemetry {
    /// `status`: optimal, no inequality bound the solution.
    pub const TRACKING: u32 = 0;
    /// `status`: optimal, but joint limits or the CoM constraint limited the task (the
    /// closest balanced motion).
    pub const TASK_LIMITED: u32 = 1;
    /// `status`: the feet's drift correction was dropped for balance this step.
    pub const FEET_RELAXED: u32 = 2;
    /// `status`: the solver failed; zero velocity was commanded.
    pub const HOLD: u32 = 3;

    /// The stable snake_case names of the statuses, indexed by `status` (the balancer's
    /// report keys too).
    pub const STATUS_NAMES: [&'static str; 4] =
        ["tracking", "task_limited", "feet_relaxed", "hold"];

    /// The stable snake_case name of `status` (`"tracking"`, ...), `None` when unknown.
    pub fn status_name(status: u32) -> Option<&'static str> {
        Self::STATUS_NAMES.get(status as usize).copied()
    }
}
