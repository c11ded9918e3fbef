//! `learning.fql`: FQL(lambda) on the bus, one decision per tick.
//!
//! Ports:
//! - subscribe `activation` ([`FuzzyActivation`]): the rule strengths of the state, in the
//!   rule order of the configured partition (first input slowest), e.g. from the fuzzy
//!   engine over the same terms;
//! - subscribe `reward` ([`LearnerTelemetry`] used as the task's reward message: its
//!   `reward` is r of the last action, `done = 1` ends the episode at a terminal state);
//! - publish `command` ([`WalkCommand`]): the continuous action on the configured axis;
//! - publish `telemetry` ([`LearnerTelemetry`]): delta, Q, V(x'), epsilon, returns.
//!
//! A tick without a new activation does nothing (the learner waits for the state). The
//! first activation of an episode starts it; rewards then pair with the next activation.
//! With `checkpoint` set, the learner is loaded in `start` if the file exists and saved
//! in `stop`; with `checkpoint_every = N` also every N episodes, off the tick thread
//! ([`super::checkpointing`]).

use std::path::PathBuf;

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{FuzzyActivation, LearnerTelemetry, WalkCommand};
use serde::Deserialize;

use super::checkpointing::Checkpointer;
use super::fql::{Fql, FqlConfig, Transition};
use super::partition::{Firing, FuzzyPartition, InputTerms};
use super::persist::{load_matching, save_checkpoint};

/// Which [`WalkCommand`] field carries the action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CommandAxis {
    /// Forward speed, m/s.
    Vx,
    /// Leftward speed, m/s.
    Vy,
    /// Yaw rate, rad/s.
    Vtheta,
}

/// Config of `learning.fql`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FqlActorConfig {
    /// The partition's inputs and term peaks (must match the activation's rule order).
    pub inputs: Vec<InputTerms>,
    /// Candidate action values per rule (units of the command axis).
    pub actions: Vec<f64>,
    /// The command field the action drives.
    pub axis: CommandAxis,
    /// Hyper-parameters (fields default as [`FqlConfig::default`]).
    #[serde(default)]
    pub fql: FqlConfig,
    /// Checkpoint file: loaded at start if present, written at stop.
    #[serde(default)]
    pub checkpoint: Option<PathBuf>,
    /// Also save the checkpoint every this many completed episodes (0: only at stop).
    #[serde(default)]
    pub checkpoint_every: u64,
}

/// The `learning.fql` actor.
pub struct FqlActor {
    fql: Fql,
    firing: Firing,
    axis: CommandAxis,
    checkpoint: Option<PathBuf>,
    checkpoint_every: u64,
    checkpointer: Option<Checkpointer>,
    activation: Sub<FuzzyActivation>,
    reward: Sub<LearnerTelemetry>,
    command: Pub<WalkCommand>,
    telemetry: Pub<LearnerTelemetry>,
    in_episode: bool,
    step: u64,
    ret: f64,
    discount: f64,
    last_return: f64,
    last_len: u64,
    sum_abs_delta: f64,
    steps_total: u64,
    name: String,
}

impl FqlActor {
    fn send_command(&mut self, value: f64) -> Result<(), ActorError> {
        let axis = self.axis;
        self.command.publish_with(|m| match axis {
            CommandAxis::Vx => m.vx = value,
            CommandAxis::Vy => m.vy = value,
            CommandAxis::Vtheta => m.vtheta = value,
        })
    }
}

impl Actor for FqlActor {
    const KIND: &'static str = "learning.fql";
    type Config = FqlActorConfig;

    fn new(c: FqlActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let partition =
            FuzzyPartition::new(c.inputs).map_err(|e| ActorError::Config(e.to_string()))?;
        let n = partition.n_rules();
        if n > ambit_schemas::MAX_RULES {
            return Err(ActorError::Config(format!(
                "the partition has {n} rules; a FuzzyActivation carries at most {} (use fewer terms)",
                ambit_schemas::MAX_RULES
            )));
        }
        if c.checkpoint_every > 0 && c.checkpoint.is_none() {
            return Err(ActorError::Config(format!(
                "checkpoint_every = {} needs a checkpoint file: add checkpoint = \"learner.ckpt\"",
                c.checkpoint_every
            )));
        }
        let fql = Fql::new(partition, &c.actions, c.fql)
            .map_err(|e| ActorError::Config(e.to_string()))?;
        Ok(Self {
            firing: Firing::with_capacity(n, n),
            fql,
            axis: c.axis,
            checkpoint: c.checkpoint,
            checkpoint_every: c.checkpoint_every,
            checkpointer: None,
            activation: ports.subscribe("activation")?,
            reward: ports.subscribe("reward")?,
            command: ports.publish("command")?,
            telemetry: ports.publish("telemetry")?,
            in_episode: false,
            step: 0,
            ret: 0.0,
            discount: 1.0,
            last_return: 0.0,
            last_len: 0,
            sum_abs_delta: 0.0,
            steps_total: 0,
            name: String::new(),
        })
    }

    fn start(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        self.name = ctx.name().to_string();
        if let Some(path) = &self.checkpoint
            && path.exists()
        {
            let f = &self.fql;
            self.fql = load_matching(path, "bus", f.partition(), f.n_actions())
                .map_err(|e| ActorError::Config(e.to_string()))?;
            tracing::info!(path = %path.display(), episodes = self.fql.episodes(), "FQL checkpoint loaded");
        }
        if let Some(path) = &self.checkpoint
            && self.checkpoint_every > 0
        {
            self.checkpointer = Some(
                Checkpointer::start(path, "bus", self.checkpoint_every, &self.fql)
                    .map_err(|e| ActorError::Config(e.to_string()))?,
            );
        }
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let (mut r, mut done) = (0.0, false);
        self.reward.drain(|m| {
            r += m.reward;
            done |= m.done != 0;
        })?;
        let Some(act) = self.activation.latest()? else {
            return Ok(());
        };
        let n = self.fql.n_rules();
        if act.count as usize != n {
            return Err(ActorError::Input(format!(
                "activation.count = {} but the learner has {n} rules",
                act.count
            )));
        }
        self.firing
            .set_strengths(act.active().iter().copied().enumerate())
            .map_err(|e| ActorError::Input(e.to_string()))?;
        if !r.is_finite() {
            return Err(ActorError::Input(format!("reward = {r} is not finite")));
        }
        if !self.in_episode {
            // Rewards before an episode's first state belong to no action.
            let a = self
                .fql
                .begin_firing(&self.firing, ctx.rng())
                .map_err(|e| ActorError::Input(e.to_string()))?;
            (self.in_episode, self.step, self.ret, self.discount) = (true, 0, 0.0, 1.0);
            return self.send_command(a.value);
        }
        let end = if done {
            Transition::Terminated
        } else {
            Transition::Continue
        };
        let v_next = if done {
            0.0
        } else {
            self.fql.value_of(&self.firing)
        };
        let q = self.fql.q_chosen();
        let epsilon = self.fql.epsilon();
        let out = self
            .fql
            .step_firing(r, &self.firing, end, ctx.rng())
            .map_err(|e| ActorError::Input(e.to_string()))?;
        self.ret += self.discount * r;
        self.discount *= self.fql.config().gamma;
        self.sum_abs_delta += out.delta.abs();
        self.steps_total += 1;
        let (episode, step, ret) = (self.fql.episodes(), self.step, self.ret);
        self.telemetry.publish_with(|m| {
            m.episode = episode;
            m.step = step;
            m.reward = r;
            m.episode_return = ret;
            m.td_error = out.delta;
            m.q = q;
            m.v_next = v_next;
            m.epsilon = epsilon;
            m.done = u32::from(done);
        })?;
        self.step += 1;
        match out.action {
            Some(a) => self.send_command(a.value),
            None => {
                self.fql.end_episode();
                if let Some(c) = self.checkpointer.as_mut() {
                    c.episode_ended(&self.fql);
                }
                (self.in_episode, self.last_return, self.last_len) = (false, self.ret, self.step);
                self.send_command(0.0)
            }
        }
    }

    fn stop(&mut self, _ctx: &mut Context) {
        if let Some(c) = self.checkpointer.take() {
            if let Err(e) = c.finish(&self.fql) {
                tracing::error!(error = %e, "FQL checkpoint not saved");
            }
        } else if let Some(path) = &self.checkpoint
            && let Err(e) = save_checkpoint(path, &self.fql.checkpoint("bus", 0))
        {
            tracing::error!(error = %e, "FQL checkpoint not saved");
        }
    }

    fn results(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ self.name.clone(): {
            "episodes": self.fql.episodes(),
            "steps": self.steps_total,
            "mean_abs_delta": self.sum_abs_delta / self.steps_total.max(1) as f64,
            "last_episode_return": self.last_return,
            "last_episode_length": self.last_len,
            "epsilon": self.fql.epsilon(),
        }}))
    }
}
