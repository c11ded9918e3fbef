//! `walk.lipm` on the bus: commands in, balance targets out, on the sim clock.

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{Actor, ActorError, Context, Manifest, Ports, Pub, Registry, Sub};
use ambit_schemas::{BalanceTarget, WalkCommand};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Cmd {
    vx: f64,
    #[serde(default)]
    poison_every: u64,
}

/// Sends a constant forward command; every `poison_every`-th one carries a NaN.
struct Source {
    out: Pub<WalkCommand>,
    cfg: Cmd,
}

impl Actor for Source {
    const KIND: &'static str = "test.cmd";
    type Config = Cmd;
    fn new(cfg: Cmd, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            out: ports.publish("out")?,
            cfg,
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let poison = self.cfg.poison_every > 0 && ctx.tick_index() % self.cfg.poison_every == 1;
        let vx = if poison { f64::NAN } else { self.cfg.vx };
        self.out.publish_with(|m| {
            m.vx = vx;
            m.step_frequency = 1.0;
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Nothing {}

/// Records the last balance target and whether one foot was always down.
struct Sink {
    input: Sub<BalanceTarget>,
    last: BalanceTarget,
    n: u64,
    airborne: u64,
}

impl Actor for Sink {
    const KIND: &'static str = "test.target_sink";
    type Config = Nothing;
    fn new(_: Nothing, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            input: ports.subscribe("in")?,
            last: Default::default(),
            n: 0,
            airborne: 0,
        })
    }
    fn tick(&mut self, _: &mut Context) -> Result<(), ActorError> {
        if let Some(t) = self.input.latest()? {
            self.last = *t;
            self.n += 1;
            if !t.left_foot.in_contact() && !t.right_foot.in_contact() {
                self.airborne += 1;
            }
        }
        Ok(())
    }
    fn results(&self) -> Option<serde_json::Value> {
        Some(
            serde_json::json!({"sink": {"n": self.n, "com_x": self.last.com.x, "airborne": self.airborne}}),
        )
    }
}

fn run(vx: f64, poison_every: u64) -> serde_json::Map<String, serde_json::Value> {
    let mut reg: Registry = ambit_actors::registry();
    reg.register::<Source>().register::<Sink>();
    let text = format!(
        "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"10s\"\n\
         [[actor]]\nname = \"cmd\"\nkind = \"test.cmd\"\nrate_hz = 50\npublish = {{ out = \"walk/command\" }}\nconfig = {{ vx = {vx}, poison_every = {poison_every} }}\n\
         [[actor]]\nname = \"walk\"\nkind = \"walk.lipm\"\nrate_hz = 50\nsubscribe = {{ command = \"walk/command\" }}\npublish = {{ target = \"balance/target\" }}\n\
         [[actor]]\nname = \"sink\"\nkind = \"test.target_sink\"\nrate_hz = 50\nsubscribe = {{ in = \"balance/target\" }}\n"
    );
    let checked = Manifest::parse("walk.toml", &text)
        .and_then(|m| m.check(&reg))
        .unwrap_or_else(|d| panic!("{d}"));
    launcher::run(
        &checked,
        &reg,
        &RunOptions::default(),
        std::path::Path::new("/x"),
    )
    .unwrap()
    .results
}

#[test]
fn forward_command_walks_forward_within_the_gait_limits() {
    let r = run(0.5, 0); // far above the gait limit: the engine clamps
    assert_eq!(r["sink"]["n"], 500);
    assert_eq!(r["sink"]["airborne"], 0);
    assert_eq!(r["walk"]["zmp_outside_ticks"], 0, "{r:?}");
    let x = r["sink"]["com_x"].as_f64().unwrap();
    // MaxStepX 0.04 m per 0.42 s at most: <= 0.95 m in 10 s, and clearly moving.
    assert!(x > 0.3 && x <= 10.0 * 0.04 / 0.42 + 0.05, "com x {x}");
}

#[test]
fn non_finite_commands_are_refused_and_counted() {
    let r = run(0.05, 10);
    assert_eq!(r["walk"]["rejected_commands"], 50);
    assert_eq!(r["walk"]["zmp_outside_ticks"], 0);
    assert!(r["sink"]["com_x"].as_f64().unwrap() > 0.2);
}
