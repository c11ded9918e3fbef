//! `learning.fql`: FQL(lambda) on the bus, one decision per tick.
//!
//! Ports:
//! - subscribe `activation` ([`FuzzyActivation`]): the rule strengths of the state, in the
//!   rule order of the configured partition (first input slowest), e.g. from the fuzzy
//!   engine over the same terms;
//! - subscribe `reward` ([`LearnerTelemetry`] used as the task's reward message: its
//!   `reward` is r of the last action, `done = 1` ends the episode at a terminal state);
//! - publish `command` ([`WalkCommand`]): the continuous action on the configured `axis`
//!   (scalar `actions`), or per dimension on the configured `axes` (vector `actions`,
//!   e.g. `axes = ["vx", "vtheta"]`, `actions = [[0.0, 0.0], [0.095, 0.0], ...]`);
//! - publish `telemetry` ([`LearnerTelemetry`]): delta, Q, V(x'), epsilon, returns.
//!
//! A tick without a new activation does nothing (the learner waits for the state). The
//! first activation of an episode starts it; rewards then pair with the next activation.
//! With `checkpoint` set, the learner is loaded in `start` if the file exists and saved
//! in `stop`; with `checkpoint_every = N` also every N episodes, off the tick thread
//! ([`ambit_learn::checkpointing`]). With `prior` set (and no checkpoint loaded), q is
//! initialised in `start` by the application's [`FqlPrior`] from a seed drawn from the
//! actor's seeded rng, so two manifests with the same seed and actor name get the same
//! prior. `learning.fql` itself has none ([`NoPrior`]).

use std::path::PathBuf;

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{FuzzyActivation, LearnerTelemetry, WalkCommand};
use serde::Deserialize;
use serde::de::DeserializeOwned;

use ambit_learn::checkpointing::Checkpointer;
use ambit_learn::fql::{Fql, FqlConfig, Transition};
use ambit_learn::partition::{Firing, FuzzyPartition, InputTerms};
use ambit_learn::persist::{load_matching, save_checkpoint};
use rand::RngCore;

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

/// Candidate actions: scalars (with `axis`) or vectors (with `axes`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum ActionValues {
    /// One value per candidate, units of the axis.
    Scalar(Vec<f64>),
    /// One vector per candidate, one value per axis (units of each axis).
    Vector(Vec<Vec<f64>>),
}

/// Where a learner's q comes from before it learns, when no checkpoint was loaded: an
/// application's demonstrations (come-to-me: its expert walked on the LIPM walk). The
/// learner knows nothing of the task; the application registers
/// `FqlActor<ItsPrior>` under its own kind.
pub trait FqlPrior: DeserializeOwned + 'static {
    /// The actor kind of a learner with this prior (e.g. `task.fql`).
    const KIND: &'static str;
    /// Checks the prior against the learner's axes and rules (called in `new`); the
    /// error names the setting and the fix.
    fn check(&self, axes: &[CommandAxis], fql: &Fql) -> Result<(), String>;
    /// Initialises q from `seed` (drawn from the actor's seeded rng, so two manifests
    /// with the same seed and actor name get the same prior); returns the number of
    /// demonstration pairs applied.
    fn initialise(&self, fql: &mut Fql, seed: u64) -> Result<usize, String>;
}

/// No prior: `learning.fql` learns from q = `fql.initial_q` (or its checkpoint).
#[derive(Debug, Deserialize)]
pub enum NoPrior {}

impl FqlPrior for NoPrior {
    const KIND: &'static str = "learning.fql";
    fn check(&self, _: &[CommandAxis], _: &Fql) -> Result<(), String> {
        match *self {}
    }
    fn initialise(&self, _: &mut Fql, _: u64) -> Result<usize, String> {
        match *self {}
    }
}

fn one_tick() -> u32 {
    1
}

/// Config of `learning.fql` (and of an application's learner with prior `P`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, bound = "P: FqlPrior")]
pub struct FqlActorConfig<P = NoPrior> {
    /// The partition's inputs and term peaks (must match the activation's rule order).
    pub inputs: Vec<InputTerms>,
    /// Candidate actions per rule: scalars (units of `axis`) or vectors (one value per
    /// entry of `axes`).
    pub actions: ActionValues,
    /// The command field a scalar action drives.
    #[serde(default)]
    pub axis: Option<CommandAxis>,
    /// The command fields a vector action drives, in the order of its values.
    #[serde(default)]
    pub axes: Vec<CommandAxis>,
    /// What initialises q when no checkpoint was loaded (the application's prior).
    #[serde(default = "Option::default")]
    pub prior: Option<P>,
    /// Activations per decision (default 1): in between, the command is held and the
    /// rewards summed (the headless trainer's `decision_steps`).
    #[serde(default = "one_tick")]
    pub decision_ticks: u32,
    /// Largest change of the published command per tick, one value per axis (units of
    /// the axis per tick); absent: no rate limit. Come-to-me: the body's acceleration
    /// limits x 20 ms, as the headless trainer.
    #[serde(default)]
    pub slew_per_tick: Option<Vec<f64>>,
    /// Hyper-parameters (fields default as [`FqlConfig::default`]).
    #[serde(default)]
    pub fql: FqlConfig,
    /// Checkpoint file (relative to the manifest's directory): loaded at start if
    /// present, written at stop.
    #[serde(default)]
    pub checkpoint: Option<PathBuf>,
    /// Also save the checkpoint every this many completed episodes (0: only at stop).
    #[serde(default)]
    pub checkpoint_every: u64,
}

/// The `learning.fql` actor (an application's learner with prior `P`).
pub struct FqlActor<P = NoPrior> {
    fql: Fql,
    firing: Firing,
    axes: Vec<CommandAxis>,
    prior: Option<P>,
    max_abs_q: f64,
    decision_ticks: u32,
    held_ticks: u32,
    pending_reward: f64,
    slew: Option<Vec<f64>>,
    sent: Vec<f64>,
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

impl<P> FqlActor<P> {
    /// Publishes the last chosen global action, rate-limited by `slew_per_tick`, or
    /// zeros on every axis with `stop` (the episode is over; the next starts at rest).
    fn send_command(&mut self, stop: bool) -> Result<(), ActorError> {
        let a = self.fql.action_vector();
        for (k, (s, want)) in self.sent.iter_mut().zip(a).enumerate() {
            *s = match (&self.slew, stop) {
                (_, true) => 0.0,
                (Some(d), false) => *s + (*want - *s).clamp(-d[k], d[k]),
                (None, false) => *want,
            };
        }
        let (axes, sent) = (&self.axes, &self.sent);
        self.command.publish_with(|m| {
            for (axis, v) in axes.iter().zip(sent) {
                let v = *v;
                match axis {
                    CommandAxis::Vx => m.vx = v,
                    CommandAxis::Vy => m.vy = v,
                    CommandAxis::Vtheta => m.vtheta = v,
                }
            }
        })
    }

    fn track_q(&mut self) {
        self.max_abs_q = self
            .fql
            .q()
            .iter()
            .fold(self.max_abs_q, |m, q| m.max(q.abs()));
    }
}

/// The axes and the flat `[j][dim]` candidates of a config, checked.
fn axes_and_actions<P>(c: &FqlActorConfig<P>) -> Result<(Vec<CommandAxis>, Vec<f64>), ActorError> {
    let err = |m: String| Err(ActorError::Config(m));
    match (&c.actions, c.axis, c.axes.is_empty()) {
        (ActionValues::Scalar(v), Some(axis), true) => Ok((vec![axis], v.clone())),
        (ActionValues::Vector(v), None, false) => {
            let d = c.axes.len();
            if let Some((j, a)) = v.iter().enumerate().find(|(_, a)| a.len() != d) {
                return err(format!(
                    "actions[{j}] has {} values but axes names {d} ({:?}); give one value per axis",
                    a.len(),
                    c.axes
                ));
            }
            Ok((c.axes.clone(), v.iter().flatten().copied().collect()))
        }
        (ActionValues::Scalar(_), _, _) => err(
            "scalar actions need `axis = \"vx\"` (or vy, vtheta) and no `axes`; for vector actions write actions = [[vx, vtheta], ...] with axes = [\"vx\", \"vtheta\"]".into(),
        ),
        (ActionValues::Vector(_), _, _) => err(
            "vector actions need `axes = [\"vx\", \"vtheta\"]` (one per value) and no `axis`".into(),
        ),
    }
}

impl<P: FqlPrior> Actor for FqlActor<P> {
    const KIND: &'static str = P::KIND;
    type Config = FqlActorConfig<P>;

    fn new(c: FqlActorConfig<P>, ports: &mut Ports) -> Result<Self, ActorError> {
        let (axes, actions) = axes_and_actions(&c)?;
        let n_axes = axes.len();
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
        let fql = Fql::with_vector_actions(partition, axes.len(), &actions, c.fql)
            .map_err(|e| ActorError::Config(e.to_string()))?;
        if c.decision_ticks == 0 {
            return Err(ActorError::Config(
                "decision_ticks = 0; give 1 (a decision per activation) or more".into(),
            ));
        }
        if let Some(d) = &c.slew_per_tick
            && (d.len() != axes.len() || d.iter().any(|v| !(v.is_finite() && *v > 0.0)))
        {
            return Err(ActorError::Config(format!(
                "slew_per_tick = {d:?}: give one positive value per axis ({axes:?})"
            )));
        }
        if let Some(p) = &c.prior {
            p.check(&axes, &fql)
                .map_err(|e| ActorError::Config(format!("prior: {e}")))?;
        }
        Ok(Self {
            firing: Firing::with_capacity(n, n),
            fql,
            axes,
            prior: c.prior,
            max_abs_q: 0.0,
            decision_ticks: c.decision_ticks,
            held_ticks: 0,
            pending_reward: 0.0,
            slew: c.slew_per_tick,
            sent: vec![0.0; n_axes],
            checkpoint: c.checkpoint.map(|p| ports.resolve(p)),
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
            let loaded = load_matching(path, "bus", f.partition(), f.n_actions())
                .map_err(|e| ActorError::Config(e.to_string()))?;
            if loaded.n_dims() != f.n_dims() {
                return Err(ActorError::Config(format!(
                    "checkpoint {}: its actions have {} dimensions, axes names {}; delete it or match the axes",
                    path.display(),
                    loaded.n_dims(),
                    f.n_dims()
                )));
            }
            self.fql = loaded;
            tracing::info!(path = %path.display(), episodes = self.fql.episodes(), "FQL checkpoint loaded");
        } else if let Some(p) = &self.prior {
            let seed = ctx.rng().next_u64();
            let pairs = p
                .initialise(&mut self.fql, seed)
                .map_err(|e| ActorError::Config(format!("prior: {e}")))?;
            tracing::info!(pairs, "FQL q initialised from demonstrations");
        }
        if let Some(path) = &self.checkpoint
            && self.checkpoint_every > 0
        {
            self.checkpointer = Some(
                Checkpointer::start(path, "bus", self.checkpoint_every, &self.fql)
                    .map_err(|e| ActorError::Config(e.to_string()))?,
            );
        }
        self.track_q();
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
            self.fql
                .begin_firing(&self.firing, ctx.rng())
                .map_err(|e| ActorError::Input(e.to_string()))?;
            (self.in_episode, self.step, self.ret, self.discount) = (true, 0, 0.0, 1.0);
            (self.held_ticks, self.pending_reward) = (1, 0.0);
            return self.send_command(false);
        }
        // Hold the decision (summing rewards) until decision_ticks activations passed or
        // the episode ends.
        self.pending_reward += r;
        if !done && self.held_ticks < self.decision_ticks {
            self.held_ticks += 1;
            return self.send_command(false);
        }
        let r = std::mem::take(&mut self.pending_reward);
        self.held_ticks = 1;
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
            Some(_) => self.send_command(false),
            None => {
                self.fql.end_episode();
                if let Some(c) = self.checkpointer.as_mut() {
                    c.episode_ended(&self.fql);
                }
                self.track_q();
                (self.in_episode, self.last_return, self.last_len) = (false, self.ret, self.step);
                self.send_command(true)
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
            "max_abs_q": self.max_abs_q,
        }}))
    }
}
