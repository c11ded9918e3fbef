//! `balance.qp`: binds [`BalanceQp`] to the bus. `BalanceTarget` (odom frame: torso, CoM,
//! feet with contact flags, each to reach by the end of this period) and `JointState` in,
//! `JointTargets` out, and each cycle's `BalanceTelemetry` (status, solve time, CoM margin,
//! tracking errors) on the `telemetry` port; their summary in the run report's
//! `results.balance`.
//! In safe mode the balancer holds a double-support stance and ignores new targets.

use std::time::Instant;

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{
    BalanceTarget as TargetMsg, BalanceTelemetry, JointState, JointTargets, NAO_JOINT_COUNT,
};
use nalgebra::{Isometry3, Vector2};
use serde::Deserialize;

use ambit_balance::goal::{Goal, MsgFoot};
use ambit_balance::hula_run::SolveNs;
use ambit_balance::joint_map::JointMap;
use ambit_balance::kinematics::{BASE_DOF, Kinematics};
use ambit_balance::lfd_report::TorsoPaths;
use ambit_balance::qp::pose_error;
use ambit_balance::stance::{base_from_sole, sole_in_robot_frame};
use ambit_balance::target::{FootTarget, FrameTarget};
use ambit_balance::{BalanceConfig, BalanceQp, BalanceStatus, BalanceTarget, RobotModel};

/// Most solve times kept for the percentiles (preallocated; later solves are counted
/// but not timed into the report).
const MAX_TIMED: usize = 1 << 17;

/// Config of `balance.qp`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct BalanceActorConfig {
    /// QP weights, limits, contacts (`dt_s` is taken from the actor's period).
    pub qp: BalanceConfig,
    /// URDF file of the robot (relative to the manifest's directory); empty = the
    /// embedded NAO H25 V5.0.
    pub urdf: String,
    /// Motor stiffness written into `JointTargets` (0..1); 0 means 1.
    pub stiffness: f64,
    /// Ticks of torso path (reached vs asked for) to keep for the LfD metrics in
    /// `results.balance.lfd` (0: none; the hula-hoop manifest keeps its whole path).
    pub lfd_samples: usize,
}

/// The balancer actor. Built on the first `JointState` (that posture is the posture
/// reference and the soles' poses the fixed contacts).
pub struct BalanceActor {
    target_in: Sub<TargetMsg>,
    state_in: Sub<JointState>,
    joints_out: Pub<JointTargets>,
    telemetry_out: Pub<BalanceTelemetry>,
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
    /// Message foot read by each configured contact.
    feet: Vec<MsgFoot>,
    target: BalanceTarget,
    /// The goal the previous target asked for by now (planner frame).
    due: Option<Goal>,
    /// The stance held in safe mode (balancer world), built on entry.
    safe: Option<Goal>,
    stats: Stats,
    /// Torso paths for the LfD metrics, when configured.
    lfd: Option<TorsoPaths>,
    /// Tick period, s.
    dt_s: f64,
}

#[derive(Debug, Default)]
struct Stats {
    solves: u64,
    /// Steps whose last solve was the unconstrained minimiser (clarabel not called).
    unconstrained: u64,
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
    swing_se: f64,
    swing_samples: u64,
    swing_max: f64,
    stance_max: f64,
    com_se: f64,
    com_samples: u64,
    liftoff_held: u64,
    touchdowns: u64,
    single_support: u64,
    safe_ticks: u64,
    stance: [bool; ambit_balance::support::MAX_CONTACTS],
    walked: [f64; 3],
    centre_distance: f64,
    safe_entry_swinging: bool,
    safe_stance_error: f64,
    frame_resets: u64,
}

impl Actor for BalanceActor {
    const KIND: &'static str = "balance.qp";
    type Config = BalanceActorConfig;

    fn new(c: BalanceActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let cfg = |e: ambit_balance::BalanceError| ActorError::Config(e.to_string());
        let model = if c.urdf.is_empty() {
            RobotModel::nao_h25()
        } else {
            RobotModel::from_urdf_file(&ports.resolve(&c.urdf))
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
        let feet =
            c.qp.contacts
                .iter()
                .map(|k| {
                    MsgFoot::for_frame(&k.frame).ok_or_else(|| {
                    ActorError::Config(format!(
                        "qp.contacts: frame `{}` has no foot in BalanceTarget; balance.qp reads \
                         left_foot for `l_sole` and right_foot for `r_sole`",
                        k.frame
                    ))
                })
                })
                .collect::<Result<Vec<_>, _>>()?;
        let n = model.dof_count();
        let mut target = BalanceTarget::torso_only(FrameTarget::hold(Isometry3::identity()));
        target.feet = vec![
            FootTarget {
                contact: true,
                sole: FrameTarget::hold(Isometry3::identity()),
            };
            feet.len()
        ];
        Ok(Self {
            target_in: ports.subscribe("target")?,
            state_in: ports.subscribe("state")?,
            joints_out: ports.publish("joints")?,
            telemetry_out: ports.publish("telemetry")?,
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
            feet,
            target,
            due: None,
            safe: None,
            stats: Stats {
                times: Vec::with_capacity(MAX_TIMED),
                min_margin: f64::INFINITY,
                ..Stats::default()
            },
            lfd: (c.lfd_samples > 0).then(|| TorsoPaths::with_capacity(c.lfd_samples)),
            dt_s: 0.0,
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
            self.dt_s = dt;
            self.qp = Some(
                BalanceQp::new(self.model.clone(), config, &base, &self.q)
                    .map_err(|e| ActorError::Config(e.to_string()))?,
            );
        }
        let qp = self.qp.as_mut().expect("built above");
        let base = qp
            .base_from_stance(&mut self.kin, &self.q)
            .map_err(|e| ActorError::other(e.to_string()))?;

        // Outcome of the previous command: CoM margin (against the soles the QP held) and
        // torso error against the pose the previous target asked for by now.
        let c = Vector2::new(self.kin.com().x, self.kin.com().y);
        let polygon = qp.support_polygon();
        self.stats.min_margin = self.stats.min_margin.min(polygon.margin(c));
        let v = polygon.vertices();
        let centre = v.iter().fold(Vector2::zeros(), |a, p| a + p) / v.len().max(1) as f64;
        self.stats.centre_distance = (c - centre).norm();
        let mut torso_error = (0.0, 0.0);
        if let Some(due) = &self.due
            && self.safe.is_none()
        {
            let wanted = qp.frame_map() * due.torso;
            let e = pose_error(&base, &wanted);
            if let Some(l) = self.lfd.as_mut() {
                let (r, w) = (base.translation.vector, wanted.translation.vector);
                l.push([r.x, r.y, r.z], [w.x, w.y, w.z]);
            }
            torso_error = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
            self.stats.se_m += torso_error.0 * torso_error.0;
            self.stats.se_rad += torso_error.1 * torso_error.1;
            self.stats.error_samples += 1;
        }

        // Target: reach the goal by the end of this period, feed-forward the secant from
        // the goal due now. Safe mode: the stance built on entry, new targets ignored.
        let with_com = self.config.com_weight > 0.0;
        if ctx.safe_mode() {
            self.stats.safe_ticks += 1;
            if self.safe.is_none() {
                self.stats.safe_entry_swinging = qp.stance().iter().any(|d| !d);
            }
            let safe = *self.safe.get_or_insert_with(|| {
                let ground = qp.foot_references()[qp.reference_foot()].translation.z;
                let links = &qp.layout().contact_links;
                Goal::safe_stance(&self.kin, links, &self.config.contacts, ground)
            });
            self.due = None;
            Goal::secant(&safe, &safe, dt, with_com, &mut self.target);
        } else {
            self.safe = None;
            let fresh = match self.target_in.latest()? {
                Some(m) => {
                    let g = Goal::from_msg(m, &self.config.contacts, &self.feet);
                    if g.is_none() {
                        self.stats.rejected += 1;
                    }
                    g
                }
                None => None,
            };
            match fresh.or(self.due) {
                Some(goal) => {
                    // A planner that restarted in a new frame: no secant across frames.
                    let n = self.feet.len();
                    let from = match self.due {
                        Some(d) if d.same_frame(&goal, n) => d,
                        Some(_) => {
                            self.stats.frame_resets += 1;
                            goal
                        }
                        None => goal,
                    };
                    Goal::secant(&from, &goal, dt, with_com, &mut self.target);
                    self.due = Some(goal);
                }
                None => {
                    // No target yet: hold where we stand (balancer world).
                    self.target.torso = FrameTarget::hold(base);
                    self.target.com = None;
                    for (f, p) in self.target.feet.iter_mut().zip(qp.foot_references()) {
                        *f = FootTarget {
                            contact: true,
                            sole: FrameTarget::hold(*p),
                        };
                    }
                }
            }
        }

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
        self.stats.unconstrained += u64::from(step.unconstrained);
        self.stats.counts[step.status.code() as usize] += 1;
        let st = &mut self.stats;
        for (ci, &down) in step.stance[..self.feet.len()].iter().enumerate() {
            if down && !st.stance[ci] && st.solves > 1 {
                st.touchdowns += 1;
            }
            st.stance[ci] = down;
        }
        if step.stance[..self.feet.len()].iter().any(|d| !d) {
            st.single_support += 1;
            st.swing_se += step.swing_error_m * step.swing_error_m;
            st.swing_samples += 1;
            st.swing_max = st.swing_max.max(step.swing_error_m);
        }
        st.stance_max = st.stance_max.max(step.stance_drift_m);
        if with_com {
            st.com_se += step.com_error_m * step.com_error_m;
            st.com_samples += 1;
        }
        st.liftoff_held += u64::from(step.liftoff_held);

        let qdot = step.joint_velocities();
        let mut speed_ratio = 0.0_f64;
        for (d, dof) in self.model.dofs().iter().enumerate() {
            self.q_next[d] = self.q[d] + qdot[d] * dt;
            if self.q_next[d] < dof.lower - 1e-9 || self.q_next[d] > dof.upper + 1e-9 {
                self.stats.violations += 1;
            }
            speed_ratio = speed_ratio.max(qdot[d].abs() / dof.velocity);
        }
        self.stats.speed_ratio = self.stats.speed_ratio.max(speed_ratio);
        let (map, q_next, stiffness) = (&self.map, &self.q_next, self.stiffness);
        let velocity = &step.velocity.as_slice()[BASE_DOF..];
        self.joints_out.publish_with(|m| {
            map.dofs_to_slots(q_next, &mut m.position);
            map.dofs_to_slots(velocity, &mut m.velocity);
            m.stiffness = [stiffness; NAO_JOINT_COUNT];
        })?;
        let stance = step.stance[..self.feet.len()]
            .iter()
            .enumerate()
            .fold(0u32, |bits, (i, &down)| bits | (u32::from(down) << i));
        let safe_mode = u32::from(self.safe.is_some());
        self.telemetry_out.publish_with(|m| {
            m.solve_ns = ns;
            m.com_margin_m = step.com_margin_m;
            m.com_margin_next_m = step.com_margin_next_m;
            (m.torso_error_m, m.torso_error_rad) = torso_error;
            m.com_error_m = step.com_error_m;
            m.swing_error_m = step.swing_error_m;
            m.max_joint_speed_ratio = speed_ratio;
            m.status = step.status.code();
            m.iterations = step.iterations;
            m.solves = step.solves;
            m.stance = stance;
            m.limit_rows = step.limit_rows as u32;
            m.safe_mode = safe_mode;
        })?;
        if let Some(qp) = &self.qp {
            self.stats.walked = Goal::feet_midpoint(qp.foot_references());
            if let Some(safe) = &self.safe {
                self.stats.safe_stance_error = qp
                    .foot_references()
                    .iter()
                    .zip(&safe.feet)
                    .map(|(a, b)| (a.translation.vector - b.translation.vector).norm())
                    .fold(0.0, f64::max);
            }
        }
        Ok(())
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
            "unconstrained_solves": s.unconstrained,
            "status_counts": counts,
            "solve_ns": SolveNs::from_samples(&mut times),
            "min_com_margin_m": if s.min_margin.is_finite() { s.min_margin } else { 0.0 },
            "joint_limit_violations": s.violations,
            "max_joint_speed_ratio": s.speed_ratio,
            // Walking targets put the position task on the CoM: no torso position error.
            "torso_rms_error_m": (self.config.torso_weight_linear > 0.0).then(|| (s.se_m / n).sqrt()),
            "torso_rms_error_rad": (s.se_rad / n).sqrt(),
            "refused_inputs": s.rejected,
            "solve_errors": s.errors,
            "com_rms_error_m": (s.com_se / s.com_samples.max(1) as f64).sqrt(),
            "swing_rms_error_m": (s.swing_se / s.swing_samples.max(1) as f64).sqrt(),
            "swing_max_error_m": s.swing_max,
            "stance_max_drift_m": s.stance_max,
            "single_support_ticks": s.single_support,
            "liftoff_held_ticks": s.liftoff_held,
            "touchdowns": s.touchdowns,
            "safe_mode_ticks": s.safe_ticks,
            "plan_frame_resets": s.frame_resets,
            "last_stance": &s.stance[..self.feet.len()],
            "last_com_to_centre_m": s.centre_distance,
            "safe_entry_swinging": s.safe_entry_swinging,
            "safe_stance_error_m": s.safe_stance_error,
            "feet_midpoint": { "x_m": s.walked[0], "y_m": s.walked[1], "yaw_rad": s.walked[2] },
            "lfd": self.lfd.as_ref().filter(|l| l.len() >= 4).map(|l| match l.report(self.dt_s) {
                Ok(v) => v,
                Err(e) => serde_json::json!({ "error": e.to_string() }),
            }),
        }}))
    }
}
