//! The [`Balancer`](super::Balancer)'s running statistics and their summary, the
//! `results.balance` of `balance.qp`.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::hula_run::SolveNs;
use crate::support::MAX_CONTACTS;
use crate::target::{BalanceStatus, BalanceStep};

/// Most solve times kept for the percentiles (preallocated; later solves are counted but
/// not timed into the summary).
pub const MAX_TIMED: usize = 1 << 17;

/// Running statistics of a balancer: counters, extremes and sums of squares.
#[derive(Debug, Clone)]
pub struct BalanceStats {
    /// Periods solved (one QP problem each).
    pub solves: u64,
    /// Periods whose last solve was the unconstrained minimiser (clarabel not called).
    pub unconstrained_solves: u64,
    /// Periods per status, indexed by [`BalanceStatus::code`].
    pub status_counts: [u64; 4],
    /// Wall time of each QP solve, ns (the first [`MAX_TIMED`]).
    pub solve_ns: Vec<u64>,
    /// Smallest CoM margin inside the support polygon of the soles the QP held, m
    /// (infinite before the first period).
    pub min_com_margin_m: f64,
    /// Commanded joint positions outside the model's limits (joints x periods).
    pub joint_limit_violations: u64,
    /// Largest `|qdot| / velocity limit`.
    pub max_joint_speed_ratio: f64,
    /// Sum of squared torso position errors, m^2, over `torso_samples` periods.
    pub torso_sq_error_m2: f64,
    /// Sum of squared torso orientation errors, rad^2.
    pub torso_sq_error_rad2: f64,
    /// Periods with a torso error (a target due, not in safe mode).
    pub torso_samples: u64,
    /// Periods the QP refused its input.
    pub solve_errors: u64,
    /// Refused inputs: non-finite measured postures and unreadable targets.
    pub refused_inputs: u64,
    /// Sum of squared swing-foot errors, m^2, over `swing_samples` periods.
    pub swing_sq_error_m2: f64,
    /// Periods with a foot swinging.
    pub swing_samples: u64,
    /// Largest swing-foot error, m.
    pub swing_max_error_m: f64,
    /// Largest stance-foot drift, m.
    pub stance_max_drift_m: f64,
    /// Sum of squared CoM errors, m^2, over `com_samples` periods (with a CoM task).
    pub com_sq_error_m2: f64,
    /// Periods with a CoM task.
    pub com_samples: u64,
    /// Periods the plan lifted a foot the balancer still held down.
    pub liftoff_held_ticks: u64,
    /// Feet set down (a contact going from swing to stance).
    pub touchdowns: u64,
    /// Periods with a foot swinging (the same count as `swing_samples`).
    pub single_support_ticks: u64,
    /// Periods in safe mode.
    pub safe_mode_ticks: u64,
    /// Contacts held fixed in the last period, one per configured contact.
    pub last_stance: [bool; MAX_CONTACTS],
    /// Midpoint and mean heading of the soles after the last period, `[x, y, yaw]` (m,
    /// rad, balancer world).
    pub feet_midpoint: [f64; 3],
    /// Horizontal distance of the CoM from the support polygon's centre in the last
    /// period, m.
    pub last_com_to_centre_m: f64,
    /// A foot was swinging when safe mode was entered.
    pub safe_entry_swinging: bool,
    /// Largest distance of a sole from its safe-stance pose in the last safe period, m.
    pub safe_stance_error_m: f64,
    /// Targets from a planner that restarted in a new frame (no secant across them).
    pub plan_frame_resets: u64,
}

impl BalanceStats {
    /// Zeroed statistics, room for [`MAX_TIMED`] solve times allocated now.
    pub(super) fn new() -> Self {
        Self {
            solves: 0,
            unconstrained_solves: 0,
            status_counts: [0; 4],
            solve_ns: Vec::with_capacity(MAX_TIMED),
            min_com_margin_m: f64::INFINITY,
            joint_limit_violations: 0,
            max_joint_speed_ratio: 0.0,
            torso_sq_error_m2: 0.0,
            torso_sq_error_rad2: 0.0,
            torso_samples: 0,
            solve_errors: 0,
            refused_inputs: 0,
            swing_sq_error_m2: 0.0,
            swing_samples: 0,
            swing_max_error_m: 0.0,
            stance_max_drift_m: 0.0,
            com_sq_error_m2: 0.0,
            com_samples: 0,
            liftoff_held_ticks: 0,
            touchdowns: 0,
            single_support_ticks: 0,
            safe_mode_ticks: 0,
            last_stance: [false; MAX_CONTACTS],
            feet_midpoint: [0.0; 3],
            last_com_to_centre_m: 0.0,
            safe_entry_swinging: false,
            safe_stance_error_m: 0.0,
            plan_frame_resets: 0,
        }
    }

    /// The CoM at the measured posture: its margin in the support polygon and its
    /// distance from the polygon's centre, m.
    pub(super) fn record_com(&mut self, margin_m: f64, to_centre_m: f64) {
        self.min_com_margin_m = self.min_com_margin_m.min(margin_m);
        self.last_com_to_centre_m = to_centre_m;
    }

    /// The previous command's torso error `(m, rad)`.
    pub(super) fn record_torso_error(&mut self, (m, rad): (f64, f64)) {
        self.torso_sq_error_m2 += m * m;
        self.torso_sq_error_rad2 += rad * rad;
        self.torso_samples += 1;
    }

    /// A solved period: `step` of the QP, its solve time (ns), the configured contacts
    /// and whether the target has a CoM task.
    pub(super) fn record_step(&mut self, step: &BalanceStep, ns: u64, feet: usize, com: bool) {
        if self.solve_ns.len() < MAX_TIMED {
            self.solve_ns.push(ns);
        }
        self.solves += 1;
        self.unconstrained_solves += u64::from(step.unconstrained);
        self.status_counts[step.status.code() as usize] += 1;
        for (ci, &down) in step.stance[..feet].iter().enumerate() {
            if down && !self.last_stance[ci] && self.solves > 1 {
                self.touchdowns += 1;
            }
            self.last_stance[ci] = down;
        }
        if step.stance[..feet].iter().any(|d| !d) {
            self.single_support_ticks += 1;
            self.swing_sq_error_m2 += step.swing_error_m * step.swing_error_m;
            self.swing_samples += 1;
            self.swing_max_error_m = self.swing_max_error_m.max(step.swing_error_m);
        }
        self.stance_max_drift_m = self.stance_max_drift_m.max(step.stance_drift_m);
        if com {
            self.com_sq_error_m2 += step.com_error_m * step.com_error_m;
            self.com_samples += 1;
        }
        self.liftoff_held_ticks += u64::from(step.liftoff_held);
    }

    /// The summary: `torso_linear` whether the torso position is a task (a walking
    /// target puts it on the CoM: no torso position error then), `feet` the configured
    /// contacts, `lfd` the LfD metrics if recorded.
    pub(super) fn summary(
        &self,
        torso_linear: bool,
        feet: usize,
        lfd: Option<serde_json::Value>,
    ) -> BalanceSummary {
        let mut times = self.solve_ns.clone();
        let n = self.torso_samples.max(1) as f64;
        let rms = |se: f64, samples: u64| (se / samples.max(1) as f64).sqrt();
        BalanceSummary {
            solves: self.solves,
            unconstrained_solves: self.unconstrained_solves,
            status_counts: BalanceStatus::ALL
                .iter()
                .zip(self.status_counts)
                .map(|(st, c)| (st.as_str().to_string(), c))
                .collect(),
            solve_ns: SolveNs::from_samples(&mut times),
            min_com_margin_m: if self.min_com_margin_m.is_finite() {
                self.min_com_margin_m
            } else {
                0.0
            },
            joint_limit_violations: self.joint_limit_violations,
            max_joint_speed_ratio: self.max_joint_speed_ratio,
            torso_rms_error_m: torso_linear.then(|| (self.torso_sq_error_m2 / n).sqrt()),
            torso_rms_error_rad: (self.torso_sq_error_rad2 / n).sqrt(),
            refused_inputs: self.refused_inputs,
            solve_errors: self.solve_errors,
            com_rms_error_m: rms(self.com_sq_error_m2, self.com_samples),
            swing_rms_error_m: rms(self.swing_sq_error_m2, self.swing_samples),
            swing_max_error_m: self.swing_max_error_m,
            stance_max_drift_m: self.stance_max_drift_m,
            single_support_ticks: self.single_support_ticks,
            liftoff_held_ticks: self.liftoff_held_ticks,
            touchdowns: self.touchdowns,
            safe_mode_ticks: self.safe_mode_ticks,
            plan_frame_resets: self.plan_frame_resets,
            last_stance: self.last_stance[..feet].to_vec(),
            last_com_to_centre_m: self.last_com_to_centre_m,
            safe_entry_swinging: self.safe_entry_swinging,
            safe_stance_error_m: self.safe_stance_error_m,
            feet_midpoint: FeetMidpoint {
                x_m: self.feet_midpoint[0],
                y_m: self.feet_midpoint[1],
                yaw_rad: self.feet_midpoint[2],
            },
            lfd,
            closed_loop: None,
        }
    }
}

/// Midpoint and mean heading of the soles (balancer world).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct FeetMidpoint {
    /// m.
    pub x_m: f64,
    /// m.
    pub y_m: f64,
    /// rad.
    pub yaw_rad: f64,
}

/// A balancer run summarised (`results.balance` of `balance.qp`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BalanceSummary {
    /// Periods solved.
    pub solves: u64,
    /// Periods solved by the unconstrained minimiser (clarabel not called).
    pub unconstrained_solves: u64,
    /// Periods per status (`tracking`, `task_limited`, `feet_relaxed`, `hold`).
    pub status_counts: BTreeMap<String, u64>,
    /// Wall time of the QP solves, ns.
    pub solve_ns: SolveNs,
    /// Smallest CoM margin inside the support polygon, m (0 without a period).
    pub min_com_margin_m: f64,
    /// Commanded joint positions outside the model's limits.
    pub joint_limit_violations: u64,
    /// Largest `|qdot| / velocity limit`.
    pub max_joint_speed_ratio: f64,
    /// RMS torso position error, m; `None` when the torso position is not a task.
    pub torso_rms_error_m: Option<f64>,
    /// RMS torso orientation error, rad.
    pub torso_rms_error_rad: f64,
    /// Refused inputs (non-finite postures, unreadable targets).
    pub refused_inputs: u64,
    /// Periods the QP refused its input.
    pub solve_errors: u64,
    /// RMS CoM error, m (0 without a CoM task).
    pub com_rms_error_m: f64,
    /// RMS swing-foot error, m.
    pub swing_rms_error_m: f64,
    /// Largest swing-foot error, m.
    pub swing_max_error_m: f64,
    /// Largest stance-foot drift, m.
    pub stance_max_drift_m: f64,
    /// Periods with a foot swinging.
    pub single_support_ticks: u64,
    /// Periods the plan lifted a foot the balancer still held down.
    pub liftoff_held_ticks: u64,
    /// Feet set down.
    pub touchdowns: u64,
    /// Periods in safe mode.
    pub safe_mode_ticks: u64,
    /// Targets from a planner that restarted in a new frame.
    pub plan_frame_resets: u64,
    /// Contacts held fixed in the last period.
    pub last_stance: Vec<bool>,
    /// CoM distance from the support polygon's centre in the last period, m.
    pub last_com_to_centre_m: f64,
    /// A foot was swinging when safe mode was entered.
    pub safe_entry_swinging: bool,
    /// Largest sole distance from its safe-stance pose in the last safe period, m.
    pub safe_stance_error_m: f64,
    /// Midpoint and mean heading of the soles after the last period.
    pub feet_midpoint: FeetMidpoint,
    /// LfD metrics of the torso path (paper eq. 7-9, 11), when recorded (4 periods or
    /// more); `{"error": ...}` when they cannot be computed.
    pub lfd: Option<serde_json::Value>,
    /// What the closed loop did (`qp.closed_loop` configured only; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_loop: Option<super::ClosedLoopSummary>,
}
