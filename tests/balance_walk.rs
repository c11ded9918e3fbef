//! The walking balancer on the bus, sim clock: `walk.lipm -> balance.qp ->
//! balance.sim_body` in process for a straight, a lateral and a turning walk, and safe
//! mode (the balancer stops following targets and holds a double-support stance).
//!
//! Numbers from outside: NAO's sole box (DESIGN.md: x in [-0.047, 0.11] m, y in
//! [-0.038, 0.050] m for the left foot) bounds the CoM margin through the balancer's
//! support polygon; the walk command and the gait's step timing bound the distance.

mod common;

use ambit_runtime::launcher::RunOptions;
use ambit_runtime::{Actor, ActorError, ClockKind, Context, Ports, Pub, Registry, Sub};
use ambit_schemas::{BalanceTarget, WalkCommand};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CmdConfig {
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
struct Command {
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

fn manifest(vx: f64, vy: f64, vtheta: f64, stop_at_s: f64, safe_at_s: f64, duration_s: f64) -> String {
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
    common::run_manifest("walk.toml", text, &reg, &opts)
        .unwrap()
        .results
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn scratch_walks() {
    for (vx, vy, vt) in [(0.08, 0.0, 0.0), (0.0, 0.05, 0.0), (0.0, 0.0, 0.3)] {
        let r = run(&manifest(vx, vy, vt, 3.0, 0.0, 4.5));
        println!("{vx} {vy} {vt}\n{}\n{}\n{}", r["balance"], r["plan"], r["sim_body"]);
    }
    let r = run(&manifest(0.08, 0.0, 0.0, 3.0, 1.3, 3.0));
    println!("safe\n{}\n{}\n{}", r["balance"], r["plan"], r["sim_body"]);
}
