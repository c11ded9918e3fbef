//! `balance.qp`: binds [`BalanceQp`] to the bus. `BalanceTarget` (torso pose to reach by
//! the end of this period) and `JointState` in, `JointTargets` out; solve telemetry in
//! the run report's `results.balance`.

use std::time::Instant;

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{BalanceTarget as TargetMsg, JointState, JointTargets, NAO_JOINT_COUNT};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector2};
use serde::Deserialize;

use super::hula_run::SolveNs;
use super::joint_map::JointMap;
use super::kinematics::{BASE_DOF, Kinematics};
use super::qp::pose_error;
use super::stance::{base_from_sole, sole_in_robot_frame};
use super::{BalanceConfig, BalanceQp, BalanceStatus, BalanceTarget, FrameTarget, RobotModel};

/// Most solve times kept for the percentiles (preallocated; later solves are counted
/// but not timed into the report).
const MAX_TIMED: usize = 1 << 17;

/// Config of `balance.qp`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct BalanceActorConfig {
    /// QP weights, limits, contacts (`dt_s` is taken from the actor's period).
    pub qp: BalanceConfig,
    /// URDF file of the robot; empty = the embedded NAO H25 V5.0.
    pub urdf: String,
    /// Motor stiffness written into `JointTargets` (0..1); 0 means 1.
    pub stiffness: f64,
}

/// The balancer actor. Built on the first `JointState` (that posture is the posture
/// reference and the soles' poses the fixed contacts).
pub struct BalanceActor {
    target_in: Sub<TargetMsg>,
    state_in: Sub<JointState>,
    joints_out: Pub<JointTargets>,
    model: RobotModel,
    map: JointMap,
    config: BalanceConfig,
    stiffness: f64,
    kin: Kinematics,
    lsole: usize,
    rsole: usize,
    sole_world: Isometry3<f64>,
    qp: Option<BalanceQp>,
    q: Vec<f64>,
    q_next: Vec<f64>,
    target: BalanceTarget,
    /// The pose the previous target asked for by now (tracking error reference).
    due: Option<Isometry3<f64>>,
    stats: Stats,
}

#[derive(Debug, Default)]
struct Stats {
    solves: u64,
    counts: [u64; 4],
    times: Vec<u64>,
    min_margin: f64,
    violations: u64,
    speed_ratio: f64,
    se_m: f64,
    se_rad: f64,
    error_samples: u64,
    errors: u64,
    rejected: u64,
}

fn iso(p: &ambit_schemas::Vec3, q: &ambit_schemas::Quat) -> Option<Isometry3<f64>> {
    let quat = Quaternion::new(q.w, q.x, q.y, q.z);
    let ok = [p.x, p.y, p.z, q.w, q.x, q.y, q.z]
        .iter()
        .all(|v| v.is_finite())
        && (quat.norm() - 1.0).abs() < 1e-3;
    ok.then(|| {
        Isometry3::from_parts(
            Translation3::new(p.x, p.y, p.z),
            UnitQuaternion::from_quaternion(quat),
        )
    })
}

impl Actor for BalanceActor {
    const KIND: &'static str = "balance.qp";
    type Config = BalanceActorConfig;

    fn new(c: BalanceActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let cfg = |e: super::BalanceError| ActorError::Config(e.to_string());
        let model = if c.urdf.is_empty() {
            RobotModel::nao_h25()
        } else {
            RobotModel::from_urdf_file(std::path::Path::new(&c.urdf))
        }
        .map_err(cfg)?;
        c.qp.validate().map_err(cfg)?;
        if !(0.0..=1.0).contains(&c.stiffness) {
            return Err(ActorError::Config(format!(
                "stiffness = {} must be in [0, 1]",
                c.stiffness
            )));
        }
        let map = JointMap::new(&model).map_err(cfg)?;
        let lsole = model.link_index("l_sole").map_err(cfg)?;
        let rsole = model.link_index("r_sole").map_err(cfg)?;
        let n = model.dof_count();
        Ok(Self {
            target_in: ports.subscribe("target")?,
            state_in: ports.subscribe("state")?,
            joints_out: ports.publish("joints")?,
            kin: Kinematics::new(&model),
            map,
            config: c.qp,
            stiffness: if c.stiffness == 0.0 { 1.0 } else { c.stiffness },
            lsole,
            rsole,
            sole_world: Isometry3::identity(),
            qp: None,
            q: vec![0.0; n],
            q_next: vec![0.0; n],
            target: BalanceTarget {
                torso: FrameTarget::hold(Isometry3::identity()),
                frames: Vec::new(),
            },
            due: None,
            stats: Stats {
                times: Vec::with_capacity(MAX_TIMED),
                min_margin: f64::INFINITY,
                ..Stats::default()
            },
            model,
        })
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let Some(state) = self.state_in.latest()? else {
            return Ok(()); // no robot yet
        };
        self.map.slots_to_dofs(&state.position, &mut self.q);
        if self.q.iter().any(|v| !v.is_finite()) {
            self.stats.rejected += 1;
            return Ok(());
        }
        let dt = ctx.period_s();
        if self.qp.is_none() {
            // One-off setup on the first state (allocates; later ticks do not).
            self.sole_world =
                sole_in_robot_frame(&self.model, &mut self.kin, &self.q, self.lsole, self.rsole)
                    .map_err(|e| ActorError::other(e.to_string()))?;
            let base = base_from_sole(
                &self.model,
                &mut self.kin,
                &self.q,
                self.lsole,
                &self.sole_world,
            )
            .map_err(|e| ActorError::other(e.to_string()))?;
            let mut config = self.config.clone();
            config.dt_s = dt;
            self.qp = Some(
                BalanceQp::new(self.model.clone(), config, &base, &self.q)
                    .map_err(|e| ActorError::Config(e.to_string()))?,
            );
        }
        let base = base_from_sole(
            &self.model,
            &mut self.kin,
            &self.q,
            self.lsole,
            &self.sole_world,
        )
        .map_err(|e| ActorError::other(e.to_string()))?;

        // Outcome of the previous command: CoM margin and torso error against the pose
        // the previous target asked for by now.
        let qp = self.qp.as_mut().expect("built above");
        let c = self.kin.com();
        let margin = qp.support_polygon().margin(Vector2::new(c.x, c.y));
        self.stats.min_margin = self.stats.min_margin.min(margin);
        if let Some(due) = self.due {
            let e = pose_error(&base, &due);
            self.stats.se_m += e.fixed_rows::<3>(0).norm_squared();
            self.stats.se_rad += e.fixed_rows::<3>(3).norm_squared();
            self.stats.error_samples += 1;
        }

        // Target: reach `goal` by the end of this period. Feed-forward is the secant from
        // the pose due now; with no previous target, from where the torso is.
        let goal = match self.target_in.latest()? {
            Some(t) => match iso(&t.torso_position, &t.torso_orientation) {
                Some(g) => Some(g),
                None => {
                    self.stats.rejected += 1;
                    None
                }
            },
            None => None,
        };
        let from = self.due.unwrap_or(base);
        let goal = goal.or(self.due).unwrap_or(base);
        self.target.torso = FrameTarget {
            pose: from,
            twist: pose_error(&from, &goal) / dt,
        };

        let start = Instant::now();
        let step = match qp.solve(&base, &self.q, &self.target) {
            Ok(s) => s,
            Err(e) => {
                self.stats.errors += 1;
                tracing::warn!(error = %e, "balance solve refused its input; holding");
                return Ok(());
            }
        };
        let ns = start.elapsed().as_nanos() as u64;
        if self.stats.times.len() < MAX_TIMED {
            self.stats.times.push(ns);
        }
        self.stats.solves += 1;
        let si = BalanceStatus::ALL
            .iter()
            .position(|s| *s == step.status)
            .unwrap_or(3);
        self.stats.counts[si] += 1;
        self.due = Some(goal);

        let qdot = step.joint_velocities();
        for (d, dof) in self.model.dofs().iter().enumerate() {
            self.q_next[d] = self.q[d] + qdot[d] * dt;
            if self.q_next[d] < dof.lower - 1e-9 || self.q_next[d] > dof.upper + 1e-9 {
                self.stats.violations += 1;
            }
            self.stats.speed_ratio = self.stats.speed_ratio.max(qdot[d].abs() / dof.velocity);
        }
        let (map, q_next, stiffness) = (&self.map, &self.q_next, self.stiffness);
        let velocity = &step.velocity.as_slice()[BASE_DOF..];
        self.joints_out.publish_with(|m| {
            map.dofs_to_slots(q_next, &mut m.position);
            map.dofs_to_slots(velocity, &mut m.velocity);
            m.stiffness = [stiffness; NAO_JOINT_COUNT];
        })
    }

    fn results(&self) -> Option<serde_json::Value> {
        let s = &self.stats;
        let mut times = s.times.clone();
        let n = s.error_samples.max(1) as f64;
        let counts: serde_json::Map<String, serde_json::Value> = BalanceStatus::ALL
            .iter()
            .zip(s.counts)
            .map(|(st, c)| (st.as_str().to_string(), c.into()))
            .collect();
        Some(serde_json::json!({ "balance": {
            "solves": s.solves,
            "status_counts": counts,
            "solve_ns": SolveNs::from_samples(&mut times),
            "min_com_margin_m": if s.min_margin.is_finite() { s.min_margin } else { 0.0 },
            "joint_limit_violations": s.violations,
            "max_joint_speed_ratio": s.speed_ratio,
            "torso_rms_error_m": (s.se_m / n).sqrt(),
            "torso_rms_error_rad": (s.se_rad / n).sqrt(),
            "refused_inputs": s.rejected,
            "solve_errors": s.errors,
        }}))
    }
}
