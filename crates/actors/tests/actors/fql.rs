//! `learning.fql` on the bus (sim clock): a test task on a line publishes the fuzzy
//! activation of the distance to a goal and the reward; the learner drives `vx`. The
//! episodes must get much shorter as it learns, and the run is bit-reproducible.

use ambit_learn::{FuzzyPartition, InputTerms};
use ambit_runtime::launcher::RunOptions;
use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Registry, RunReport, Sub};
use ambit_schemas::{FuzzyActivation, LearnerTelemetry, WalkCommand};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Empty {}

/// Distance d to a goal, from 2.0 m; d -= 0.5 s * vx each tick; reward -0.1 per step,
/// +10 when d < 0.25 (terminal); an episode is also cut after 60 steps.
struct LineTask {
    partition: FuzzyPartition,
    firing: ambit_learn::Firing,
    command: Sub<WalkCommand>,
    activation: Pub<FuzzyActivation>,
    reward: Pub<LearnerTelemetry>,
    d: f64,
    steps: u32,
    fresh: bool,
    lengths: Vec<u32>,
}

fn terms() -> Vec<InputTerms> {
    vec![InputTerms::new(
        "distance",
        vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5],
    )]
}

impl Actor for LineTask {
    const KIND: &'static str = "test.line_task";
    type Config = Empty;
    fn new(_: Empty, ports: &mut Ports) -> Result<Self, ActorError> {
        let partition = FuzzyPartition::new(terms()).unwrap();
        Ok(Self {
            firing: partition.firing_buffer(),
            partition,
            command: ports.subscribe("command")?,
            activation: ports.publish("activation")?,
            reward: ports.publish("reward")?,
            d: 2.0,
            steps: 0,
            fresh: true,
            lengths: Vec::new(),
        })
    }
    fn tick(&mut self, _: &mut Context) -> Result<(), ActorError> {
        let cmd = self.command.latest()?.copied();
        if self.fresh {
            self.fresh = false;
        } else {
            let vx = cmd.map_or(0.0, |c| c.vx);
            self.d = (self.d - 0.5 * vx).clamp(0.0, 3.0);
            self.steps += 1;
            let reached = self.d < 0.25;
            let cut = self.steps >= 60;
            let r = if reached { 10.0 } else { -0.1 };
            self.reward.publish_with(|m| {
                m.reward = r;
                m.done = u32::from(reached || cut);
            })?;
            if reached || cut {
                self.lengths.push(self.steps);
                (self.d, self.steps, self.fresh) = (2.0, 0, true);
                // The terminal state's activation closes the episode.
                return self.publish_state(if reached { 0.0 } else { 2.0 });
            }
        }
        self.publish_state(self.d)
    }
    fn results(&self) -> Option<serde_json::Value> {
        let mean = |s: &[u32]| s.iter().sum::<u32>() as f64 / s.len().max(1) as f64;
        let n = self.lengths.len();
        Some(serde_json::json!({ "task": {
            "episodes": n,
            "first10": mean(&self.lengths[..10.min(n)]),
            "last10": mean(&self.lengths[n.saturating_sub(10)..]),
        }}))
    }
}

impl LineTask {
    fn publish_state(&mut self, d: f64) -> Result<(), ActorError> {
        self.partition.fire(&[d], &mut self.firing).unwrap();
        let mut dense = [0.0; 6];
        for (i, p) in self.firing.iter() {
            dense[i] = p;
        }
        self.activation.publish_with(|m| m.set(&dense).unwrap())
    }
}

const MANIFEST: &str = r#"
[runtime]
cycle = "20ms"
clock = "sim"
duration = "60s"

[[actor]]
name = "task"
kind = "test.line_task"
rate_hz = 50
subscribe = { command = { topic = "walk/command", feedback = true } }
publish = { activation = "fuzzy/activations", reward = "task/reward" }

[[actor]]
name = "learner"
kind = "learning.fql"
rate_hz = 50
subscribe = { activation = "fuzzy/activations", reward = "task/reward" }
publish = { command = "walk/command", telemetry = "learner/telemetry" }
config = { inputs = [{ name = "distance", peaks = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5] }], actions = [-0.2, 0.0, 0.2], axis = "vx", fql = { gamma = 0.95, beta = 0.2, lambda = 0.8, initial_q = 0.0, exploration = { epsilon_greedy = { epsilon = 0.2, decay = 0.97, min = 0.0 } } } }
"#;

fn run(seed: u64) -> RunReport {
    let mut reg: Registry = ambit_actors::registry();
    reg.register::<LineTask>();
    let opts = RunOptions {
        seed: Some(seed),
        ..Default::default()
    };
    ambit_testkit::run_manifest("learning_actor.toml", MANIFEST, &reg, &opts).unwrap()
}

#[test]
fn fql_actor_learns_to_reach_the_goal() {
    let r = run(3);
    let task = &r.results["task"];
    let learner = &r.results["learner"];
    let first = task["first10"].as_f64().unwrap();
    let last = task["last10"].as_f64().unwrap();
    // The goal is 18 steps away at full speed; random walking rarely reaches it in 60.
    assert!(first > 30.0, "{task}");
    assert!(last <= 22.0, "{task}");
    assert_eq!(learner["episodes"], task["episodes"]);
    assert!(learner["episodes"].as_u64().unwrap() > 40, "{learner}");
    assert_eq!(
        run(3).results,
        r.results,
        "seeded sim runs are bit-identical"
    );
}
