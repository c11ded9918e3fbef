//! `balance.sim_body`: an [`IdealServoBody`] on the bus. `JointTargets` in (their
//! velocities are integrated over the period within the limits), `JointState` out,
//! starting from NAO's stand posture.

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{JointState, JointTargets};
use serde::Deserialize;

use ambit_balance::RobotModel;
use ambit_balance::body::{IdealServoBody, RobotBody};
use ambit_balance::joint_map::JointMap;
use ambit_balance::stance::nao_stand;

/// Config of `balance.sim_body` (no settings yet; the table must be empty).
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct BodyActorConfig {}

/// The simulated robot.
pub struct SimBodyActor {
    targets_in: Sub<JointTargets>,
    state_out: Pub<JointState>,
    map: JointMap,
    body: IdealServoBody,
    qdot: Vec<f64>,
    violations: u64,
    speed_ratio: f64,
    refused: u64,
}

impl Actor for SimBodyActor {
    const KIND: &'static str = "balance.sim_body";
    type Config = BodyActorConfig;

    fn new(_c: BodyActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let cfg = |e: ambit_balance::BalanceError| ActorError::Config(e.to_string());
        let model = RobotModel::nao_h25().map_err(cfg)?;
        let map = JointMap::new(&model).map_err(cfg)?;
        let body = IdealServoBody::new(&model, &nao_stand(&model).map_err(cfg)?).map_err(cfg)?;
        Ok(Self {
            targets_in: ports.subscribe("targets")?,
            state_out: ports.publish("state")?,
            map,
            body,
            qdot: vec![0.0; model.dof_count()],
            violations: 0,
            speed_ratio: 0.0,
            refused: 0,
        })
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        if let Some(t) = self.targets_in.latest()? {
            self.map.slots_to_dofs(&t.velocity, &mut self.qdot);
            match self.body.command(&self.qdot, ctx.period_s()) {
                Ok(r) => {
                    self.violations += u64::from(r.limit_violations);
                    self.speed_ratio = self.speed_ratio.max(r.max_speed_ratio);
                }
                Err(e) => {
                    self.refused += 1;
                    tracing::warn!(error = %e, "sim body refused a command");
                }
            }
        }
        let (map, q) = (&self.map, self.body.joint_positions());
        self.state_out
            .publish_with(|m| map.dofs_to_slots(q, &mut m.position))
    }

    fn results(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "sim_body": {
            "limit_violations": self.violations,
            "max_speed_ratio": self.speed_ratio,
            "refused_commands": self.refused,
        }}))
    }
}
