//! The closed-loop hula-hoop run without a bus: SE(3) interpolation -> `BalanceQp` ->
//! `IdealServoBody` at a fixed rate, and the `results.balance` metrics of the run; and
//! [`BalanceRecording::hula_hoop`], the hula-hoop as the bus graph runs it (hula targets
//! -> `Balancer` -> body), recorded for replay.

use std::collections::BTreeMap;
use std::time::Instant;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::body::{IdealServoBody, RobotBody};
use super::config::BalanceConfig;
use super::error::BalanceError;
use super::hula_hoop::{HulaHoop, HulaTargets};
use super::kinematics::{BASE_DOF, Kinematics};
use super::model::RobotModel;
use super::qp::BalanceQp;
use super::recording::{BalanceRecording, RecordedStep};
use super::stance::{base_from_sole, nao_left_sole_world, nao_stand};
use super::target::{BalanceStatus, BalanceTarget, FrameTarget};

/// Settings of a hula-hoop run.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct HulaRunConfig {
    /// Balancer settings.
    pub balance: BalanceConfig,
    /// Motion settings.
    pub hula: HulaHoop,
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// Extra time at the end holding the start pose, s.
    pub settle_s: f64,
}

impl Default for HulaRunConfig {
    fn default() -> Self {
        Self {
            balance: BalanceConfig::default(),
            hula: HulaHoop::default(),
            rate_hz: 50.0,
            settle_s: 0.0,
        }
    }
}

/// Solve-time percentiles, ns.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct SolveNs {
    /// Median.
    pub p50: u64,
    /// 99th percentile.
    pub p99: u64,
    /// Worst.
    pub max: u64,
}

impl SolveNs {
    /// Percentiles of `samples` (sorted in place; nearest-rank).
    pub fn from_samples(samples: &mut [u64]) -> Self {
        if samples.is_empty() {
            return Self::default();
        }
        samples.sort_unstable();
        let rank = |p: f64| {
            samples[((p * samples.len() as f64).ceil() as usize).clamp(1, samples.len()) - 1]
        };
        Self {
            p50: rank(0.50),
            p99: rank(0.99),
            max: samples[samples.len() - 1],
        }
    }
}

/// `results.balance` of a hula-hoop run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BalanceResults {
    /// Balancer steps (one QP problem each; re-solves are counted in `status_counts`' steps).
    pub solves: u64,
    /// Steps per status (`tracking`, `task_limited`, `feet_relaxed`, `hold`).
    pub status_counts: BTreeMap<String, u64>,
    /// Wall time of `BalanceQp::solve` (kinematics + assembly + clarabel), ns.
    pub solve_ns: SolveNs,
    /// Smallest distance of the CoM ground projection inside the support polygon, m.
    pub min_com_margin_m: f64,
    /// Commanded joint positions outside the URDF limits.
    pub joint_limit_violations: u64,
    /// Largest `|qdot| / velocity limit`.
    pub max_joint_speed_ratio: f64,
    /// RMS torso position error against the interpolated path, m.
    pub torso_rms_error_m: f64,
    /// RMS torso orientation error (angle), rad.
    pub torso_rms_error_rad: f64,
    /// Largest drift of the right sole from its contact pose, m.
    pub max_foot_drift_m: f64,
}

impl BalanceRecording {
    /// The hula-hoop of `cfg` as `balance.hula_hoop` -> `balance.qp` -> `balance.sim_body`
    /// run it, without the bus: the torso targets of [`HulaTargets`] (each the pose to
    /// reach by the end of its period) through the balancer, every input recorded.
    pub fn hula_hoop(cfg: &HulaRunConfig) -> Result<Self, BalanceError> {
        if !(cfg.rate_hz > 0.0 && cfg.settle_s >= 0.0) {
            return Err(BalanceError::Config(
                "rate_hz must be > 0 and settle_s >= 0".into(),
            ));
        }
        let dt = 1.0 / cfg.rate_hz;
        let mut config = cfg.balance.clone();
        config.dt_s = dt;
        let model = RobotModel::nao_h25()?;
        let mut kin = Kinematics::new(&model);
        let targets = HulaTargets::start(&cfg.hula, &model, &mut kin, &nao_stand(&model)?)?;
        let n = ((targets.duration() + cfg.settle_s) * cfg.rate_hz).round() as usize;
        BalanceRecording::closed_loop(config, n, |k| Ok(targets.target_at(k as f64 * dt + dt)))
    }
}

/// Runs the hula-hoop on NAO from its stand posture. `observe` sees the balancer right
/// after each solve (tests check KKT there) together with that step's input.
pub fn run_hula_hoop(
    cfg: &HulaRunConfig,
    mut observe: impl FnMut(&BalanceQp, &RecordedStep),
) -> Result<BalanceResults, BalanceError> {
    if !(cfg.rate_hz > 0.0 && cfg.settle_s >= 0.0) {
        return Err(BalanceError::Config(
            "rate_hz must be > 0 and settle_s >= 0".into(),
        ));
    }
    let dt = 1.0 / cfg.rate_hz;
    let mut balance = cfg.balance.clone();
    balance.dt_s = dt;
    let model = RobotModel::nao_h25()?;
    let q0 = nao_stand(&model)?;
    let mut kin = Kinematics::new(&model);
    let lsole = model.link_index("l_sole")?;
    let rsole = model.link_index("r_sole")?;
    let sole_world = nao_left_sole_world();
    let base0 = base_from_sole(&model, &mut kin, &q0, lsole, &sole_world)?;
    let r_ref = *kin.pose(rsole);
    let spline = cfg.hula.spline(&base0)?;
    let mut body = IdealServoBody::new(&model, &q0)?;
    let mut qp = BalanceQp::new(model.clone(), balance, &base0, &q0)?;
    let polygon = *qp.support_polygon();

    let steps = ((spline.duration() + cfg.settle_s) * cfg.rate_hz).round() as usize;
    let mut times = Vec::with_capacity(steps);
    let mut counts: BTreeMap<BalanceStatus, u64> = BTreeMap::new();
    let mut res = BalanceResults {
        solves: 0,
        status_counts: BTreeMap::new(),
        solve_ns: SolveNs::default(),
        min_com_margin_m: f64::INFINITY,
        joint_limit_violations: 0,
        max_joint_speed_ratio: 0.0,
        torso_rms_error_m: 0.0,
        torso_rms_error_rad: 0.0,
        max_foot_drift_m: 0.0,
    };
    let (mut se_m, mut se_rad) = (0.0, 0.0);
    let mut rec = RecordedStep {
        base: base0,
        q: q0.clone(),
        target: BalanceTarget {
            torso: FrameTarget::hold(base0),
            com: None,
            feet: Vec::new(),
            frames: Vec::new(),
        },
    };
    let mut qdot = vec![0.0; model.dof_count()];
    for k in 0..steps {
        let t = k as f64 * dt;
        let (pose, _) = spline.sample(t);
        let (next, _) = spline.sample(t + dt);
        // Feed-forward: the secant twist that reaches the next sample in one period.
        let e = super::qp::pose_error(&pose, &next) / dt;
        rec.target.torso = FrameTarget { pose, twist: e };
        rec.q.copy_from_slice(body.joint_positions());
        rec.base = base_from_sole(&model, &mut kin, &rec.q, lsole, &sole_world)?;

        let start = Instant::now();
        let step = qp.solve(&rec.base, &rec.q, &rec.target)?;
        times.push(start.elapsed().as_nanos() as u64);
        *counts.entry(step.status).or_default() += 1;
        qdot.copy_from_slice(&step.velocity.as_slice()[BASE_DOF..]);
        observe(&qp, &rec);
        let r = body.command(&qdot, dt)?;
        res.joint_limit_violations += u64::from(r.limit_violations);
        res.max_joint_speed_ratio = res.max_joint_speed_ratio.max(r.max_speed_ratio);

        // Outcome after the step, against the path at t + dt.
        let base = base_from_sole(&model, &mut kin, body.joint_positions(), lsole, &sole_world)?;
        let c = kin.com();
        res.min_com_margin_m = res
            .min_com_margin_m
            .min(polygon.margin(Vector2::new(c.x, c.y)));
        let err = super::qp::pose_error(&base, &next);
        se_m += err.fixed_rows::<3>(0).norm_squared();
        se_rad += err.fixed_rows::<3>(3).norm_squared();
        let drift = (kin.pose(rsole).translation.vector - r_ref.translation.vector).norm();
        res.max_foot_drift_m = res.max_foot_drift_m.max(drift);
    }
    res.solves = steps as u64;
    res.torso_rms_error_m = (se_m / steps.max(1) as f64).sqrt();
    res.torso_rms_error_rad = (se_rad / steps.max(1) as f64).sqrt();
    res.solve_ns = SolveNs::from_samples(&mut times);
    res.status_counts = BalanceStatus::ALL
        .iter()
        .map(|s| (s.as_str().to_string(), counts.get(s).copied().unwrap_or(0)))
        .collect();
    Ok(res)
}
