//! `BalanceConfig`: weights, limits and solver settings of the balancer QP (serde/TOML).

use serde::Deserialize;

use super::balancer::ClosedLoopConfig;
use super::error::BalanceError;
use super::support::SoleRect;

/// One sole in contact: the frame that stays fixed and its rectangle (sole frame, m).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactConfig {
    /// Link name of the sole frame (z up, on the ground), e.g. `l_sole`.
    pub frame: String,
    /// Rear edge x, m.
    pub x_min: f64,
    /// Toe edge x, m.
    pub x_max: f64,
    /// Right edge y, m.
    pub y_min: f64,
    /// Left edge y, m.
    pub y_max: f64,
}

impl ContactConfig {
    /// The sole rectangle.
    pub fn rect(&self) -> SoleRect {
        SoleRect {
            x_min: self.x_min,
            x_max: self.x_max,
            y_min: self.y_min,
            y_max: self.y_max,
        }
    }
    fn nao(frame: &str, r: SoleRect) -> Self {
        Self {
            frame: frame.into(),
            x_min: r.x_min,
            x_max: r.x_max,
            y_min: r.y_min,
            y_max: r.y_max,
        }
    }
}

/// An optional Cartesian task on another frame (hands, head).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FrameTaskConfig {
    /// Link name, e.g. `l_gripper` or `gaze`.
    pub frame: String,
    /// Weight on the linear velocity error, per (m/s)^2.
    pub weight_linear: f64,
    /// Weight on the angular velocity error, per (rad/s)^2.
    pub weight_angular: f64,
}

/// Everything that shapes the balancer QP. Defaults are the NAO H25 hula-hoop setup.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct BalanceConfig {
    /// Control period, s (20 ms in the paper).
    pub dt_s: f64,
    /// Joints the balancer does not move (velocity 0), e.g. the hands.
    pub excluded_joints: Vec<String>,
    /// Soles in contact (fixed in the world).
    pub contacts: Vec<ContactConfig>,
    /// Support polygon shrink for the CoM constraint, m.
    pub com_margin_m: f64,
    /// When the CoM is outside the shrunk polygon (e.g. just after a contact change), it
    /// must move back in at least this fast, m/s (dropped if that is infeasible).
    pub com_recovery_m_s: f64,
    /// Torso linear task weight, per (m/s)^2.
    pub torso_weight_linear: f64,
    /// Torso angular task weight, per (rad/s)^2. With both soles fixed NAO's torso has
    /// 5 dof (the shared hip yaw-pitch cannot yaw the torso), so a 6D torso path leaves a
    /// residual (mostly yaw, forced at second order by pitch x lateral lean); this weight
    /// splits it between position and orientation (0.4: ~1.6 mm / ~0.49 deg RMS on the
    /// hula-hoop; with orientation exact-as-possible the yaw floor is ~0.55 deg).
    pub torso_weight_angular: f64,
    /// CoM task weight, per (m/s)^2; 0 = no CoM task (the hula-hoop tracks the torso).
    /// Walking targets put the position task on the CoM: e.g. 1.0 with
    /// `torso_weight_linear = 0`.
    pub com_weight: f64,
    /// The CoM target is moved this far inside the shrunk support polygon of the feet the
    /// plan and the body agree are down, so the CoM settles strictly inside, m.
    pub com_target_inset_m: f64,
    /// A swing foot the plan puts down becomes a stance foot once its sole is this close
    /// to the ground, m (until then it keeps tracking its planned pose).
    pub touchdown_height_m: f64,
    /// Pose-error feedback gain of Cartesian tasks, 1/s.
    pub task_gain_per_s: f64,
    /// Cap on a task's desired linear speed (feed-forward + feedback), m/s.
    pub max_task_linear_m_s: f64,
    /// Cap on a task's desired angular speed, rad/s.
    pub max_task_angular_rad_s: f64,
    /// Posture regulariser weight, per (rad/s)^2.
    pub posture_weight: f64,
    /// Posture pull towards the reference posture, 1/s.
    pub posture_gain_per_s: f64,
    /// Damping weight on joint velocities, per (rad/s)^2.
    pub damping_weight: f64,
    /// Fraction of each foot's drift corrected per step (0..1).
    pub foot_correction: f64,
    /// Fraction of the URDF velocity limit the balancer may use (0..1].
    pub velocity_fraction: f64,
    /// Distance kept from joint position limits, rad.
    pub joint_limit_margin_rad: f64,
    /// Joint-limit rows enter the QP when their bound is within this speed of the
    /// joint's last velocity, rad/s (others are checked after the solve).
    pub limit_screen_rad_s: f64,
    /// Rows reserved for joint limits that can bind this step.
    pub limit_slots: usize,
    /// Optional extra Cartesian tasks (hands, head).
    pub frame_tasks: Vec<FrameTaskConfig>,
    /// clarabel gap and feasibility tolerance (absolute and relative).
    pub tolerance: f64,
    /// clarabel iteration cap.
    pub max_iterations: u32,
    /// Try the unconstrained minimiser first and call clarabel only when it violates a
    /// row (exact: a feasible unconstrained minimiser is the optimum; see
    /// `qp::solution`). `false` calls clarabel on every step (the bench's baseline).
    pub unconstrained_first: bool,
    /// The closed loop on a body whose joints lag and sag (a NAO, the MuJoCo NAO): see
    /// [`crate::balancer::closed_loop`]. Absent: the measured joints are taken as the
    /// commanded ones (the ideal servo body).
    pub closed_loop: Option<ClosedLoopConfig>,
}

impl Default for BalanceConfig {
    fn default() -> Self {
        Self {
            dt_s: 0.02,
            excluded_joints: vec!["LHand".into(), "RHand".into()],
            contacts: vec![
                ContactConfig::nao("l_sole", SoleRect::NAO_LEFT),
                ContactConfig::nao("r_sole", SoleRect::NAO_RIGHT),
            ],
            com_margin_m: 0.01,
            com_recovery_m_s: 0.05,
            torso_weight_linear: 1.0,
            torso_weight_angular: 0.4,
            com_weight: 0.0,
            com_target_inset_m: 0.003,
            touchdown_height_m: 0.003,
            task_gain_per_s: 25.0,
            max_task_linear_m_s: 0.5,
            max_task_angular_rad_s: 2.0,
            posture_weight: 1e-4,
            posture_gain_per_s: 1.0,
            damping_weight: 1e-4,
            foot_correction: 0.5,
            velocity_fraction: 0.98,
            joint_limit_margin_rad: 1e-3,
            limit_screen_rad_s: 1.0,
            limit_slots: 6,
            frame_tasks: Vec::new(),
            tolerance: 1e-8,
            max_iterations: 50,
            unconstrained_first: true,
            closed_loop: None,
        }
    }
}

impl BalanceConfig {
    /// The setup for walking targets (`walk.lipm`): the position task on the CoM
    /// (`com_weight = 1`, no torso position task), torso orientation as for the hula-hoop,
    /// and a 5 mm CoM margin (the walk's planned CoM passes within a few mm of the stance
    /// sole's edges near lift-off and touchdown).
    pub fn walking() -> Self {
        Self {
            com_weight: 1.0,
            torso_weight_linear: 0.0,
            com_margin_m: 0.005,
            ..Self::default()
        }
    }

    /// Rejects values the QP cannot work with, naming the field and the fix.
    pub fn validate(&self) -> Result<(), BalanceError> {
        let bad = |m: &str| Err(BalanceError::Config(m.to_string()));
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        if !pos(self.dt_s) {
            return bad("dt_s must be > 0 s (e.g. 0.02)");
        }
        if self.contacts.is_empty() || self.contacts.len() > super::support::MAX_CONTACTS {
            return bad("contacts: give 1 or 2 soles (e.g. l_sole and r_sole)");
        }
        if !nonneg(self.com_margin_m) {
            return bad("com_margin_m must be >= 0 m");
        }
        if !nonneg(self.com_recovery_m_s) {
            return bad("com_recovery_m_s must be >= 0 m/s");
        }
        if !nonneg(self.torso_weight_linear) || !nonneg(self.torso_weight_angular) {
            return bad("torso weights must be >= 0");
        }
        if !nonneg(self.posture_weight) || !pos(self.damping_weight) {
            return bad(
                "posture_weight must be >= 0 and damping_weight > 0 (it keeps the QP strictly convex)",
            );
        }
        if !nonneg(self.com_weight) {
            return bad("com_weight must be >= 0 (0 = no CoM task)");
        }
        if !nonneg(self.com_target_inset_m) || !pos(self.touchdown_height_m) {
            return bad(
                "com_target_inset_m must be >= 0 m and touchdown_height_m > 0 m (e.g. 0.003)",
            );
        }
        if !pos(self.max_task_linear_m_s) || !pos(self.max_task_angular_rad_s) {
            return bad("max_task_linear_m_s and max_task_angular_rad_s must be > 0");
        }
        if !nonneg(self.task_gain_per_s) || !nonneg(self.posture_gain_per_s) {
            return bad("gains must be >= 0 1/s");
        }
        if !(0.0..=1.0).contains(&self.foot_correction) {
            return bad("foot_correction must be in [0, 1]");
        }
        if !(self.velocity_fraction > 0.0 && self.velocity_fraction <= 1.0) {
            return bad("velocity_fraction must be in (0, 1]");
        }
        if !nonneg(self.joint_limit_margin_rad) || !nonneg(self.limit_screen_rad_s) {
            return bad("joint_limit_margin_rad and limit_screen_rad_s must be >= 0");
        }
        if !pos(self.tolerance) || self.max_iterations == 0 {
            return bad("tolerance must be > 0 and max_iterations >= 1");
        }
        if let Some(c) = &self.closed_loop {
            c.validate()?;
        }
        for t in &self.frame_tasks {
            if !nonneg(t.weight_linear) || !nonneg(t.weight_angular) {
                return bad("frame_tasks weights must be >= 0");
            }
        }
        Ok(())
    }
}
