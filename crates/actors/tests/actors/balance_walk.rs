//! The walking balancer on the bus, sim clock: `walk.lipm -> balance.qp ->
//! balance.sim_body` in process for a straight, a lateral and a turning walk, and safe
//! mode (the balancer stops following targets and holds a double-support stance).
//!
//! Numbers from outside: NAO's sole box (nao_description's URDF: x in [-0.047, 0.11] m, y in
//! [-0.038, 0.050] m for the left foot) bounds the CoM margin through the balancer's
//! support polygon; the walk command and the gait's step timing bound the distance.

use ambit_balance::{BalanceRecording, BalanceStatus, FrameTarget, WalkRunConfig};
use ambit_runtime::launcher::RunOptions;
use ambit_runtime::{Actor, ActorError, ClockKind, Context, Ports, Pub, Registry, Sub};
use ambit_schemas::{BalanceTarget, WalkCommand};
use nalgebra::{Isometry3, Point3, Vector3};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct CmdConfig {
    vx: f64,
    vy: f64,
    vtheta: f64,
    /// Command zero from this time on (s).
    stop_at_s: f64,
    /// Enter safe mode at this time (s); 0 = never.
    #[serde(default)]
    safe_at_s: f64,
}

/// A constant walk command; optionally enters safe mode at `safe_at_s`.
pub(crate) struct Command {
    out: Pub<WalkCommand>,
    cfg: CmdConfig,
}

impl Actor for Command {
    const KIND: &'static str = "test.walk_command";
    type Config = CmdConfig;
    fn new(cfg: CmdConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            out: ports.publish("out")?,
            cfg,
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let t = ctx.now_ns() as f64 * 1e-9;
        if self.cfg.safe_at_s > 0.0 && t >= self.cfg.safe_at_s {
            ctx.enter_safe_mode();
        }
        let c = &self.cfg;
        let on = if t < c.stop_at_s { 1.0 } else { 0.0 };
        self.out.publish_with(|m| {
            m.vx = on * c.vx;
            m.vy = on * c.vy;
            m.vtheta = on * c.vtheta;
            m.step_frequency = 1.0;
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Nothing {}

/// Records the plan: the feet midpoint of the last target and the ticks with a foot up.
struct PlanProbe {
    input: Sub<BalanceTarget>,
    last: Option<BalanceTarget>,
    swing_ticks: u64,
}

impl Actor for PlanProbe {
    const KIND: &'static str = "test.plan_probe";
    type Config = Nothing;
    fn new(_: Nothing, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            input: ports.subscribe("input")?,
            last: None,
            swing_ticks: 0,
        })
    }
    fn tick(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        if let Some(t) = self.input.latest()? {
            if !(t.left_foot.in_contact() && t.right_foot.in_contact()) {
                self.swing_ticks += 1;
            }
            self.last = Some(*t);
        }
        Ok(())
    }
    fn results(&self) -> Option<serde_json::Value> {
        let t = self.last?;
        let yaw = |q: &ambit_schemas::Quat| 2.0 * q.z.atan2(q.w);
        let (l, r) = (&t.left_foot, &t.right_foot);
        let (yl, yr) = (yaw(&l.orientation), yaw(&r.orientation));
        let mean_yaw = (yl.sin() + yr.sin()).atan2(yl.cos() + yr.cos());
        // The schema's feet are sole-box centres; the midpoint of the two centres is the
        // midpoint of the sole frames (the centre offsets mirror in y) plus 0.0315 m
        // along the mean heading when both headings agree.
        Some(serde_json::json!({ "plan": {
            "x_m": 0.5 * (l.position.x + r.position.x) - 0.0315 * mean_yaw.cos(),
            "y_m": 0.5 * (l.position.y + r.position.y) - 0.0315 * mean_yaw.sin(),
            "yaw_rad": mean_yaw,
            "swing_ticks": self.swing_ticks,
        }}))
    }
}

fn manifest(
    vx: f64,
    vy: f64,
    vtheta: f64,
    stop_at_s: f64,
    safe_at_s: f64,
    duration_s: f64,
) -> String {
    format!(
        "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"{duration_s}s\"\nseed = 1\n\
         [[actor]]\nname = \"cmd\"\nkind = \"test.walk_command\"\nrate_hz = 50\n\
         publish = {{ out = \"walk/command\" }}\n\
         config = {{ vx = {vx}, vy = {vy}, vtheta = {vtheta}, stop_at_s = {stop_at_s}, safe_at_s = {safe_at_s} }}\n\
         [[actor]]\nname = \"walk\"\nkind = \"walk.lipm\"\nrate_hz = 50\n\
         subscribe = {{ command = \"walk/command\" }}\npublish = {{ target = \"balance/target\" }}\n\
         [[actor]]\nname = \"probe\"\nkind = \"test.plan_probe\"\nrate_hz = 50\n\
         subscribe = {{ input = \"balance/target\" }}\n\
         [[actor]]\nname = \"balancer\"\nkind = \"balance.qp\"\nrate_hz = 50\n\
         subscribe = {{ target = \"balance/target\", state = {{ topic = \"robot/joint_state\", feedback = true }} }}\n\
         publish = {{ joints = \"robot/joint_targets\" }}\n\
         config = {{ qp = {{ com_weight = 1.0, torso_weight_linear = 0.0, com_margin_m = 0.005 }} }}\n\
         [[actor]]\nname = \"body\"\nkind = \"balance.sim_body\"\nrate_hz = 50\n\
         subscribe = {{ targets = \"robot/joint_targets\" }}\npublish = {{ state = \"robot/joint_state\" }}\n"
    )
}

fn run(text: &str) -> serde_json::Map<String, serde_json::Value> {
    let mut reg: Registry = ambit_actors::registry();
    reg.register::<Command>();
    reg.register::<PlanProbe>();
    let opts = RunOptions {
        clock: Some(ClockKind::Sim),
        ..RunOptions::default()
    };
    ambit_testkit::run_manifest("walk.toml", text, &reg, &opts)
        .unwrap()
        .results
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Walks `cmd` for 3 s, stops, settles to 4.5 s; returns (balance, plan, body) results.
fn walk(vx: f64, vy: f64, vtheta: f64) -> [serde_json::Value; 3] {
    let r = run(&manifest(vx, vy, vtheta, WALK_S, 0.0, 4.5));
    [
        r["balance"].clone(),
        r["plan"].clone(),
        r["sim_body"].clone(),
    ]
}

const WALK_S: f64 = 3.0;
/// NAO's largest step (the paper's Table I defaults): MaxStepX 0.04 m, MaxStepTheta 0.349
/// rad. The walk moves the feet in steps and closes the stance after the stop, so the
/// feet midpoint may differ from the continuous `v * t` by up to one such step.
const MAX_STEP_M: f64 = 0.04;
const MAX_STEP_RAD: f64 = 0.349;
/// Where the balancer's feet may end against the plan's: each touchdown fixes a foot within
/// `touchdown_height_m` (3 mm) of the ground after tracking its planned pose to ~1 mm, and
/// every swing target is re-expressed relative to the current stance foot, so landing
/// errors do not add up over the steps.
const PLAN_TOL_M: f64 = 0.005;
const PLAN_TOL_RAD: f64 = 0.01;

/// Balance, limits, statuses and foot tracking every walk must meet.
fn check_walk(b: &serde_json::Value, plan: &serde_json::Value, body: &serde_json::Value) {
    // Never outside the support polygon (NAO's sole boxes); the QP holds 5 mm inside.
    assert!(f(&b["min_com_margin_m"]) >= 0.0, "{b}");
    assert_eq!(b["joint_limit_violations"], 0, "{b}");
    assert_eq!(body["limit_violations"], 0, "{body}");
    assert!(f(&b["max_joint_speed_ratio"]) <= 1.0);
    let solves = b["solves"].as_u64().unwrap();
    let c = &b["status_counts"];
    assert_eq!(c["hold"], 0, "{b}");
    assert_eq!(c["feet_relaxed"], 0, "{b}");
    assert_eq!(
        c["tracking"].as_u64().unwrap() + c["task_limited"].as_u64().unwrap(),
        solves
    );
    assert_eq!(b["solve_errors"], 0);
    assert_eq!(b["refused_inputs"], 0);
    assert_eq!(b["plan_frame_resets"], 0, "the walk never restarts here");
    // Stance soles stay put (first-order exact, drift corrected): under 1 mm.
    assert!(f(&b["stance_max_drift_m"]) <= 0.001, "{b}");
    // Swing soles follow the plan (StepHeight 0.02 m apex): within 1 cm, 2 mm RMS.
    assert!(f(&b["swing_max_error_m"]) <= 0.01, "{b}");
    assert!(f(&b["swing_rms_error_m"]) <= 0.002, "{b}");
    assert!(f(&b["com_rms_error_m"]) <= 0.01, "{b}");
    // It really walked: about one step per MinStepPeriod 0.42 s while commanded, each
    // single support really lifted a foot, and lift-offs were held only briefly.
    let touchdowns = b["touchdowns"].as_u64().unwrap();
    assert!(touchdowns as f64 >= (WALK_S / 0.42).floor() - 1.0, "{b}");
    let ss = b["single_support_ticks"].as_u64().unwrap() as f64;
    let plan_ss = plan["swing_ticks"].as_u64().unwrap() as f64;
    assert!(
        ss >= 0.8 * plan_ss && ss <= plan_ss,
        "{ss} vs plan {plan_ss}"
    );
    assert_eq!(b["last_stance"], serde_json::json!([true, true]));
    // Ends where the plan ends.
    let m = &b["feet_midpoint"];
    let dx = f(&m["x_m"]) - f(&plan["x_m"]);
    let dy = f(&m["y_m"]) - f(&plan["y_m"]);
    assert!(dx.hypot(dy) <= PLAN_TOL_M, "balancer {m} vs plan {plan}");
    assert!((f(&m["yaw_rad"]) - f(&plan["yaw_rad"])).abs() <= PLAN_TOL_RAD);
}

#[test]
fn straight_walk_tracks_the_plan_in_balance() {
    let [b, plan, body] = walk(0.08, 0.0, 0.0);
    check_walk(&b, &plan, &body);
    let m = &b["feet_midpoint"];
    assert!(
        (f(&m["x_m"]) - 0.08 * WALK_S).abs() <= MAX_STEP_M + PLAN_TOL_M,
        "{m}"
    );
    assert!(f(&m["y_m"]).abs() <= PLAN_TOL_M && f(&m["yaw_rad"]).abs() <= PLAN_TOL_RAD);
}

#[test]
fn lateral_walk_tracks_the_plan_in_balance() {
    let [b, plan, body] = walk(0.0, 0.05, 0.0);
    check_walk(&b, &plan, &body);
    let m = &b["feet_midpoint"];
    assert!(
        (f(&m["y_m"]) - 0.05 * WALK_S).abs() <= MAX_STEP_M + PLAN_TOL_M,
        "{m}"
    );
    assert!(f(&m["x_m"]).abs() <= PLAN_TOL_M && f(&m["yaw_rad"]).abs() <= PLAN_TOL_RAD);
}

#[test]
fn turn_in_place_tracks_the_plan_in_balance() {
    let [b, plan, body] = walk(0.0, 0.0, 0.3);
    check_walk(&b, &plan, &body);
    let m = &b["feet_midpoint"];
    assert!(
        (f(&m["yaw_rad"]) - 0.3 * WALK_S).abs() <= MAX_STEP_RAD + PLAN_TOL_RAD,
        "{m}"
    );
    assert!(f(&m["x_m"]).hypot(f(&m["y_m"])) <= PLAN_TOL_M);
}

#[test]
fn safe_mode_lowers_the_swing_foot_and_holds_double_support() {
    // Safe mode at 1.3 s, while the first step's foot is in the air.
    let r = run(&manifest(0.08, 0.0, 0.0, 3.0, 1.3, 3.0));
    let (b, plan) = (&r["balance"], &r["plan"]);
    assert_eq!(b["safe_entry_swinging"], true, "{b}");
    assert_eq!(b["safe_mode_ticks"], 150 - 65, "{b}");
    assert!(f(&b["min_com_margin_m"]) >= 0.0);
    assert_eq!(b["status_counts"]["hold"], 0);
    assert_eq!(b["joint_limit_violations"], 0);
    // Both feet down, the swinging one right below where it was (within the touchdown
    // height), the CoM over the centre of the double-support polygon.
    assert_eq!(b["last_stance"], serde_json::json!([true, true]));
    assert!(f(&b["safe_stance_error_m"]) <= 0.0035, "{b}");
    assert!(f(&b["last_com_to_centre_m"]) <= 0.002, "{b}");
    // The walk finished its steps; the balancer did not follow (new targets ignored).
    let walked = f(&b["feet_midpoint"]["x_m"]);
    assert!(f(&plan["x_m"]) - walked > 2.0 * MAX_STEP_M, "{b} {plan}");
}

/// `t` seen from a planner frame that drifted by `d` (planner = d * balancer plan).
fn drifted(d: &Isometry3<f64>, t: &FrameTarget) -> FrameTarget {
    let mut twist = t.twist;
    let v = d.rotation * t.twist.fixed_rows::<3>(0).into_owned();
    let w = d.rotation * t.twist.fixed_rows::<3>(3).into_owned();
    twist.fixed_rows_mut::<3>(0).copy_from(&v);
    twist.fixed_rows_mut::<3>(3).copy_from(&w);
    FrameTarget {
        pose: d * t.pose,
        twist,
    }
}

#[test]
fn walking_solves_are_kkt_optimal_and_blind_to_odometry_drift() {
    let rec = BalanceRecording::walk(&WalkRunConfig {
        seconds: 2.0,
        ..WalkRunConfig::default()
    })
    .unwrap();
    // Odometry drift: the same plan in a frame 0.3 m / -0.2 m / 0.5 rad away.
    let d = Isometry3::new(Vector3::new(0.3, -0.2, 0.0), Vector3::new(0.0, 0.0, 0.5));
    let mut plain = rec.new_qp().unwrap();
    let mut moved = rec.new_qp().unwrap();
    let mut swing_steps = 0;
    for s in &rec.steps {
        let a = plain.solve(&s.base, &s.q, &s.target).unwrap().clone();
        assert!(matches!(
            a.status,
            BalanceStatus::Tracking | BalanceStatus::TaskLimited
        ));
        let kkt = plain.last_kkt();
        assert!(kkt.worst() < 1e-6, "{kkt:?}");
        let check = plain.check_last_step();
        // Stance soles fixed and the swing sole on its planned twist (the equalities).
        assert!(check.feet_residual < 1e-6, "{check:?}");
        assert!(check.bound_violation <= 1e-9, "{check:?}");
        swing_steps += usize::from(plain.stance().iter().any(|d| !d));

        let mut t = s.target.clone();
        t.torso = drifted(&d, &t.torso);
        for f in &mut t.feet {
            f.sole = drifted(&d, &f.sole);
        }
        if let Some(c) = &mut t.com {
            c.position = (d * Point3::from(c.position)).coords;
            c.velocity = d.rotation * c.velocity;
        }
        let b = moved.solve(&s.base, &s.q, &t).unwrap();
        assert_eq!(a.status, b.status);
        assert_eq!(a.stance, b.stance);
        assert!((&a.velocity - &b.velocity).amax() < 1e-7);
    }
    assert!(swing_steps > 20, "the walk never left double support");
}
