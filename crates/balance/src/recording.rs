//! `BalanceRecording`: the balancer's closed loop without a bus (a target source ->
//! [`Balancer`] -> [`IdealServoBody`], NAO from its stand posture), recording every
//! period's input of the balancer and of its QP, so `ambit-lab bench qp`, `benches/qp.rs`
//! and the allocation test replay what `balance.qp` runs. The sources are the walk
//! ([`BalanceRecording::walk`]) and the hula-hoop ([`BalanceRecording::hula_hoop`]).

use nalgebra::Isometry3;

use super::balancer::{BalanceCommand, Balancer};
use super::body::{IdealServoBody, RobotBody};
use super::config::BalanceConfig;
use super::error::BalanceError;
use super::kinematics::Kinematics;
use super::model::RobotModel;
use super::plan_target::PlanTarget;
use super::qp::BalanceQp;
use super::stance::{base_in_robot_frame, nao_stand};
use super::target::BalanceTarget;

/// One period's input of the [`Balancer`] (what `balance.qp` hands it).
#[derive(Debug, Clone)]
pub struct RecordedPeriod {
    /// Measured joint positions, rad, one per model dof.
    pub q: Vec<f64>,
    /// The planner's target that arrived this period.
    pub target: Option<PlanTarget>,
}

impl RecordedPeriod {
    /// What the balancer follows this period.
    pub fn command(&self) -> BalanceCommand<'_> {
        BalanceCommand::Follow(self.target.as_ref())
    }
}

/// One period's input of the QP (what the [`Balancer`] handed [`BalanceQp::solve`]).
#[derive(Debug, Clone)]
pub struct RecordedStep {
    /// Base (torso) pose, balancer world.
    pub base: Isometry3<f64>,
    /// Joint positions, rad.
    pub q: Vec<f64>,
    /// Target handed to the QP.
    pub target: BalanceTarget,
}

/// A recorded closed-loop run: what is needed to rebuild the balancer (or its QP) and
/// replay its inputs.
#[derive(Debug, Clone)]
pub struct BalanceRecording {
    /// The robot.
    pub model: RobotModel,
    /// Balancer configuration (`dt_s` the control period).
    pub config: BalanceConfig,
    /// Base pose the QP was built at (the robot frame of the initial stance).
    pub base0: Isometry3<f64>,
    /// Initial joint positions (NAO's stand), rad.
    pub q0: Vec<f64>,
    /// The balancer's input, one per period.
    pub periods: Vec<RecordedPeriod>,
    /// The QP's input in the same periods.
    pub steps: Vec<RecordedStep>,
}

impl BalanceRecording {
    /// Runs `periods` control periods of `config.dt_s` s: period `k`'s target is
    /// `target(k)`; the balancer's joint velocities drive an [`IdealServoBody`] whose
    /// positions are the next period's measurement.
    pub fn closed_loop(
        config: BalanceConfig,
        periods: usize,
        mut target: impl FnMut(usize) -> Result<PlanTarget, BalanceError>,
    ) -> Result<Self, BalanceError> {
        let dt = config.dt_s;
        let model = RobotModel::nao_h25()?;
        let q0 = nao_stand(&model)?;
        let mut kin = Kinematics::new(&model);
        let (lsole, rsole) = (model.link_index("l_sole")?, model.link_index("r_sole")?);
        let base0 = base_in_robot_frame(&model, &mut kin, &q0, lsole, rsole)?;
        let mut body = IdealServoBody::new(&model, &q0)?;
        let mut balancer = Balancer::new(model.clone(), config.clone())?;
        let mut rec = Self {
            model,
            config,
            base0,
            q0,
            periods: Vec::with_capacity(periods),
            steps: Vec::with_capacity(periods),
        };
        for k in 0..periods {
            let period = RecordedPeriod {
                q: body.joint_positions().to_vec(),
                target: Some(target(k)?),
            };
            let out = balancer
                .step(&period.q, period.command(), dt)?
                .ok_or(BalanceError::NonFinite("closed-loop balancer input"))?;
            body.command(out.velocities, dt)?;
            rec.steps.push(RecordedStep {
                base: *balancer.base(),
                q: period.q.clone(),
                target: balancer.qp_target().clone(),
            });
            rec.periods.push(period);
        }
        Ok(rec)
    }

    /// A fresh balancer, as the recording's was before its first period.
    pub fn new_balancer(&self) -> Result<Balancer, BalanceError> {
        Balancer::new(self.model.clone(), self.config.clone())
    }

    /// A fresh QP in the recording's initial state (for replaying [`Self::steps`]).
    pub fn new_qp(&self) -> Result<BalanceQp, BalanceError> {
        BalanceQp::new(
            self.model.clone(),
            self.config.clone(),
            &self.base0,
            &self.q0,
        )
    }
}
