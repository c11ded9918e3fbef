//! `fuzzy.engine`: a [`FuzzyEngine`] on the bus, one inference per tick.
//!
//! Ports:
//! - subscribe one port per distinct `PORT` named in `inputs` ([`HumanState`]); an input
//!   maps as `variable = "PORT.FIELD"`, e.g. `distance = "map/human.distance"` (a port
//!   the manifest does not rename is the topic of the same name). Fields: `distance` (m),
//!   `bearing` (rad), `heading` (rad), `x`, `y`, `z` (m, position in the map), `visible`;
//! - publish `activation` ([`FuzzyActivation`]): the firing strengths of rule block
//!   `block` (rule order; rules that did not fire give 0), for `learning.fql`;
//! - publish `command` ([`WalkCommand`]) only when `outputs` maps output variables to
//!   its fields (`vx`, `vy`, `vtheta`, `step_frequency`).
//!
//! A tick waits (publishes nothing) until every input port has a sample. An output that
//! is NaN (no rule fired, no default) is not sent as a command; the run's results count it.

use std::collections::BTreeMap;
use std::path::PathBuf;

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{FuzzyActivation, HumanState, MAX_RULES, WalkCommand};
use serde::Deserialize;

use ambit_fuzzy::engine::FuzzyEngine;
use ambit_fuzzy::toml_form::EngineToml;

/// Config of `fuzzy.engine`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzyActorConfig {
    /// FLL file of the engine, relative to the manifest's directory (or give `engine` inline).
    #[serde(default)]
    pub fll: Option<PathBuf>,
    /// The engine in its TOML form (see `fuzzy::toml_form`).
    #[serde(default)]
    pub engine: Option<EngineToml>,
    /// Input variable -> `"PORT.FIELD"` of a [`HumanState`] port.
    pub inputs: BTreeMap<String, String>,
    /// Output variable -> [`WalkCommand`] field; empty: no `command` port.
    #[serde(default)]
    pub outputs: BTreeMap<String, String>,
    /// Rule block whose strengths are published (default 0).
    #[serde(default)]
    pub block: usize,
}

type HumanField = fn(&HumanState) -> f64;
type CommandField = fn(&mut WalkCommand, f64);

fn human_field(name: &str) -> Option<HumanField> {
    Some(match name {
        "distance" => |m| m.distance,
        "bearing" => |m| m.bearing,
        "heading" => |m| m.heading,
        "x" => |m| m.position.x,
        "y" => |m| m.position.y,
        "z" => |m| m.position.z,
        "visible" => |m| f64::from(m.visible),
        _ => return None,
    })
}

fn command_field(name: &str) -> Option<CommandField> {
    Some(match name {
        "vx" => |m, v| m.vx = v,
        "vy" => |m, v| m.vy = v,
        "vtheta" => |m, v| m.vtheta = v,
        "step_frequency" => |m, v| m.step_frequency = v,
        _ => return None,
    })
}

/// The `command` port and which output fills which field.
struct CommandOut {
    publisher: Pub<WalkCommand>,
    map: Vec<(usize, CommandField)>,
}

struct InputPort {
    sub: Sub<HumanState>,
    /// (input variable index, field reader)
    fields: Vec<(usize, HumanField)>,
}

/// The `fuzzy.engine` actor.
pub struct FuzzyActor {
    engine: FuzzyEngine,
    ports: Vec<InputPort>,
    have: Vec<bool>,
    block: usize,
    strengths: Vec<f64>,
    activation: Pub<FuzzyActivation>,
    command: Option<CommandOut>,
    evaluations: u64,
    waiting: u64,
    nan_outputs: u64,
}

fn cfg(msg: String) -> ActorError {
    ActorError::Config(msg)
}

impl Actor for FuzzyActor {
    const KIND: &'static str = "fuzzy.engine";
    type Config = FuzzyActorConfig;

    fn new(c: FuzzyActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let def = match (&c.fll, &c.engine) {
            (Some(path), None) => {
                let path = &ports.resolve(path);
                let text = std::fs::read_to_string(path)
                    .map_err(|e| cfg(format!("fll = {}: {e}", path.display())))?;
                ambit_fuzzy::fll::parse_fll(&text)
                    .map_err(|e| cfg(e.with_file(path.display().to_string()).to_string()))?
            }
            (None, Some(t)) => t.to_def().map_err(|e| cfg(format!("engine: {e}")))?,
            _ => {
                return Err(cfg(
                    "give exactly one of `fll = \"FILE.fll\"` or an inline `engine` table".into(),
                ));
            }
        };
        let engine = FuzzyEngine::new(def).map_err(|e| cfg(e.to_string()))?;
        let names: Vec<&str> = engine
            .def()
            .inputs
            .iter()
            .map(|v| v.name.as_str())
            .collect();
        let mut by_port: BTreeMap<String, Vec<(usize, HumanField)>> = BTreeMap::new();
        for (var, path) in &c.inputs {
            let i = engine.input_index(var).ok_or_else(|| {
                cfg(format!(
                    "inputs.{var}: the engine has no input '{var}' (inputs: {})",
                    names.join(", ")
                ))
            })?;
            let (port, field) = path
                .rsplit_once('.')
                .ok_or_else(|| cfg(format!("inputs.{var} = \"{path}\": expected \"PORT.FIELD\", e.g. \"map/human.distance\"")))?;
            let f = human_field(field).ok_or_else(|| {
                cfg(format!(
                    "inputs.{var}: HumanState has no field '{field}' (distance, bearing, heading, x, y, z, visible)"
                ))
            })?;
            by_port.entry(port.to_string()).or_default().push((i, f));
        }
        for (i, name) in names.iter().enumerate() {
            if !by_port.values().flatten().any(|(k, _)| *k == i) {
                return Err(cfg(format!(
                    "input '{name}' of the engine is not mapped; add inputs.{name} = \"PORT.FIELD\""
                )));
            }
        }
        let n_blocks = engine.def().blocks.len();
        if c.block >= n_blocks.max(1) {
            return Err(cfg(format!(
                "block = {} but the engine has {n_blocks} rule block(s)",
                c.block
            )));
        }
        let n_rules = engine
            .def()
            .blocks
            .get(c.block)
            .map_or(0, |b| b.rules.len());
        if n_rules > MAX_RULES {
            return Err(cfg(format!(
                "rule block {} has {n_rules} rules; a FuzzyActivation carries at most {MAX_RULES}",
                c.block
            )));
        }
        let mut input_ports = Vec::new();
        for (port, fields) in by_port {
            input_ports.push(InputPort {
                sub: ports.subscribe(&port)?,
                fields,
            });
        }
        let activation = ports.publish("activation")?;
        let command = if c.outputs.is_empty() {
            None
        } else {
            let mut map = Vec::new();
            for (var, field) in &c.outputs {
                let o = engine.output_index(var).ok_or_else(|| {
                    cfg(format!("outputs.{var}: the engine has no output '{var}'"))
                })?;
                let f = command_field(field).ok_or_else(|| {
                    cfg(format!("outputs.{var} = \"{field}\": WalkCommand fields are vx, vy, vtheta, step_frequency"))
                })?;
                map.push((o, f));
            }
            Some(CommandOut {
                publisher: ports.publish("command")?,
                map,
            })
        };
        Ok(Self {
            have: vec![false; input_ports.len()],
            ports: input_ports,
            strengths: vec![0.0; n_rules],
            block: c.block,
            activation,
            command,
            engine,
            evaluations: 0,
            waiting: 0,
            nan_outputs: 0,
        })
    }

    fn tick(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        for (p, have) in self.ports.iter_mut().zip(self.have.iter_mut()) {
            if let Some(m) = p.sub.latest()? {
                for &(i, f) in &p.fields {
                    self.engine.set_input(i, f(m));
                }
                *have = true;
            }
        }
        if !self.have.iter().all(|h| *h) {
            self.waiting += 1;
            return Ok(());
        }
        self.engine.process();
        self.evaluations += 1;
        let (degrees, fired) = (
            self.engine.rule_degrees(self.block),
            self.engine.rules_fired(self.block),
        );
        for ((s, d), f) in self.strengths.iter_mut().zip(degrees).zip(fired) {
            *s = if *f { d.clamp(0.0, 1.0) } else { 0.0 };
        }
        let strengths = &self.strengths;
        self.activation.publish_with(|m| {
            let n = strengths.len();
            m.strengths[..n].copy_from_slice(strengths);
            m.strengths[n..].fill(0.0);
            m.count = n as u32;
        })?;
        if let Some(CommandOut { publisher, map }) = &mut self.command {
            let engine = &self.engine;
            if map.iter().any(|(o, _)| engine.output(*o).is_nan()) {
                self.nan_outputs += 1;
            } else {
                publisher.publish_with(|m| {
                    for &(o, f) in map.iter() {
                        f(m, engine.output(o));
                    }
                })?;
            }
        }
        Ok(())
    }

    fn results(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "fuzzy": {
            "evaluations": self.evaluations,
            "ticks_waiting_for_input": self.waiting,
            "nan_outputs": self.nan_outputs,
        }}))
    }
}
