//! `fuzzy.engine` on the bus (sim clock): a test source publishes a person's distance,
//! the fuzzy actor turns it into a walk speed and rule strengths, a recorder keeps what
//! arrives. Every recorded value must equal the engine evaluated directly.

use ambit_fuzzy::FuzzyEngine;
use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{Actor, ActorError, Context, Manifest, Ports, Pub, Registry, Sub};
use ambit_schemas::{FuzzyActivation, HumanState, WalkCommand};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Empty {}

fn distance_at(tick: u64) -> f64 {
    (tick % 50) as f64 * 0.06
}

struct Source {
    out: Pub<HumanState>,
}

impl Actor for Source {
    const KIND: &'static str = "test.human_source";
    type Config = Empty;
    fn new(_: Empty, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            out: ports.publish("human")?,
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let d = distance_at(ctx.tick_index());
        self.out.publish_with(|m| {
            m.distance = d;
            m.visible = 1;
        })
    }
}

struct Recorder {
    command: Sub<WalkCommand>,
    activation: Sub<FuzzyActivation>,
    rows: Vec<(u64, f64, Vec<f64>)>,
}

impl Actor for Recorder {
    const KIND: &'static str = "test.recorder";
    type Config = Empty;
    fn new(_: Empty, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            command: ports.subscribe("command")?,
            activation: ports.subscribe("activation")?,
            rows: Vec::new(),
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let vx = self.command.latest()?.map(|c| c.vx);
        let a = self.activation.latest()?.map(|a| a.active().to_vec());
        if let (Some(vx), Some(a)) = (vx, a) {
            self.rows.push((ctx.tick_index(), vx, a));
        }
        Ok(())
    }
    fn results(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "recorder": self.rows }))
    }
}

const ENGINE: &str = r#"
name = "approach"
[[input]]
name = "distance"
range = [0.0, 3.0]
terms = [
  { name = "near", kind = "Ramp", params = [1.0, 0.0] },
  { name = "mid", kind = "Triangle", params = [0.5, 1.5, 2.5] },
  { name = "far", kind = "Ramp", params = [2.0, 3.0] },
]
[[output]]
name = "speed"
range = [0.0, 0.1]
defuzzifier = "WeightedAverage TakagiSugeno"
terms = [
  { name = "stop", kind = "Constant", params = [0.0] },
  { name = "slow", kind = "Constant", params = [0.04] },
  { name = "fast", kind = "Constant", params = [0.08] },
]
[[rule_block]]
rules = ["if distance is near then speed is stop", "if distance is mid then speed is slow", "if distance is far then speed is fast"]
"#;

fn manifest() -> String {
    // the engine inline: its tables become sub-tables of the fuzzy actor's config
    let engine = ENGINE
        .replace("[[input]]", "[[actor.config.engine.input]]")
        .replace("[[output]]", "[[actor.config.engine.output]]")
        .replace("[[rule_block]]", "[[actor.config.engine.rule_block]]");
    format!(
        r#"
[runtime]
cycle = "20ms"
clock = "sim"
duration = "2s"

[[actor]]
name = "source"
kind = "test.human_source"
rate_hz = 50
publish = {{ human = "map/human" }}

[[actor]]
name = "recorder"
kind = "test.recorder"
rate_hz = 50
subscribe = {{ command = "walk/command", activation = "fuzzy/activations" }}

[[actor]]
name = "fuzzy"
kind = "fuzzy.engine"
rate_hz = 50
subscribe = {{ human = "map/human" }}
publish = {{ activation = "fuzzy/activations", command = "walk/command" }}
[actor.config]
inputs = {{ distance = "human.distance" }}
outputs = {{ speed = "vx" }}
[actor.config.engine]
{engine}
"#
    )
}

#[test]
fn fuzzy_actor_publishes_what_the_engine_computes() {
    let mut reg: Registry = ambit_actors::registry();
    reg.register::<Source>().register::<Recorder>();
    let text = manifest();
    let checked = Manifest::parse("fuzzy_actor.toml", &text)
        .and_then(|m| m.check(&reg))
        .unwrap_or_else(|d| panic!("{d}\n{text}"));
    let report = launcher::run(
        &checked,
        &reg,
        &RunOptions {
            seed: Some(1),
            ..Default::default()
        },
        std::path::Path::new("/nonexistent"),
    )
    .unwrap();
    let rows = report.results["recorder"].as_array().unwrap();
    assert!(rows.len() > 80, "{} rows", rows.len());
    let mut engine = FuzzyEngine::from_toml(ENGINE).unwrap();
    let mut checked_rows = 0;
    for row in rows {
        let tick = row[0].as_u64().unwrap();
        let d = distance_at(tick);
        engine.evaluate(&[d], &mut [0.0]);
        let strengths: Vec<f64> = row[2]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let want: Vec<f64> = engine
            .rule_degrees(0)
            .iter()
            .zip(engine.rules_fired(0))
            .map(|(x, f)| if *f { *x } else { 0.0 })
            .collect();
        assert_eq!(strengths, want, "tick {tick}, distance {d}");
        if engine.output(0).is_finite() {
            assert_eq!(
                row[1].as_f64().unwrap(),
                engine.output(0),
                "tick {tick}, distance {d}"
            );
            checked_rows += 1;
        }
    }
    assert!(checked_rows > 80);
    assert!(report.results["fuzzy"]["evaluations"].as_u64().unwrap() >= rows.len() as u64);
}

#[test]
fn fuzzy_actor_config_errors_name_the_fix() {
    let mut reg: Registry = ambit_actors::registry();
    reg.register::<Source>().register::<Recorder>();
    let check = |text: &str| -> String {
        match Manifest::parse("m.toml", text).and_then(|m| m.check(&reg)) {
            Ok(_) => panic!("must fail:\n{text}"),
            Err(d) => d.to_string(),
        }
    };
    let err = check(&manifest().replace("human.distance", "human.dist"));
    assert!(err.contains("no field 'dist'"), "{err}");
    let err = check(&manifest().replace("inputs = { distance", "inputs = { range"));
    assert!(err.contains("no input 'range'"), "{err}");
    let err = check(&manifest().replace("speed is slow", "speed is slower"));
    assert!(err.contains("no term 'slower'"), "{err}");
}
