//! # ambit-example-follow: a user's own actor kind, in the user's own crate
//!
//! [`Follower`] (`follow.follower`) follows a moving target with a first-order lag. The
//! target is the stream of the built-in `core.counter`: its samples carry origin
//! numbers 1, 2, 3, ... (one per tick), read here as the target's position
//! `origin * step_m`. Each tick the follower moves a fraction `alpha` of the way to the
//! newest target, `alpha = 1 - exp(-period / tau_s)` (a first-order lag of time
//! constant `tau_s`, sampled at the actor's rate), and publishes its position as a
//! [`Pose`] in the map frame.
//!
//! The binary (`src/main.rs`) is the whole `ambit` command line with this kind added.

use ambit_actors::core::blob_port::check_pattern;
use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{Blob, Blob64, Frame, Pose, Quat};
use serde::Deserialize;

/// Config of `follow.follower`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FollowerConfig {
    /// Time constant of the lag, s (> 0).
    pub tau_s: f64,
    /// Target position per origin number of the counter's samples, m (default 0.01:
    /// a 50 Hz counter makes a target moving at 0.5 m/s).
    #[serde(default = "default_step")]
    pub step_m: f64,
}

fn default_step() -> f64 {
    0.01
}

/// Follows the target on port `target` (`core.counter` blobs of 64 bytes) with a
/// first-order lag; publishes its position on port `pose`. Results under its own name:
/// samples received, corrupt samples, `alpha`, the last target and position, m.
pub struct Follower {
    target: Sub<Blob64>,
    pose: Pub<Pose>,
    tau_s: f64,
    step_m: f64,
    alpha: f64,
    name: String,
    /// The newest target, m (`None` until the first sample).
    goal: Option<f64>,
    /// The follower's position, m (starts at 0).
    position: f64,
    received: u64,
    corrupt: u64,
}

impl Actor for Follower {
    const KIND: &'static str = "follow.follower";
    type Config = FollowerConfig;

    fn new(c: FollowerConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        if !(c.tau_s.is_finite() && c.tau_s > 0.0) {
            return Err(ActorError::Config(format!(
                "tau_s = {} must be a positive number of seconds",
                c.tau_s
            )));
        }
        if !c.step_m.is_finite() {
            return Err(ActorError::Config(format!(
                "step_m = {} must be finite",
                c.step_m
            )));
        }
        Ok(Self {
            target: ports.subscribe("target")?,
            pose: ports.publish("pose")?,
            tau_s: c.tau_s,
            step_m: c.step_m,
            alpha: 0.0,
            name: String::new(),
            goal: None,
            position: 0.0,
            received: 0,
            corrupt: 0,
        })
    }

    fn start(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        self.name = ctx.name().to_string();
        self.alpha = 1.0 - (-ctx.period_s() / self.tau_s).exp();
        Ok(())
    }

    fn tick(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        let (step, goal, received, corrupt) = (
            self.step_m,
            &mut self.goal,
            &mut self.received,
            &mut self.corrupt,
        );
        self.target.drain(|b| match check_pattern(b.bytes()) {
            Some(origin) => {
                *goal = Some(origin as f64 * step);
                *received += 1;
            }
            None => *corrupt += 1,
        })?;
        if let Some(g) = self.goal {
            self.position += self.alpha * (g - self.position);
        }
        let x = self.position;
        self.pose.publish_with(|p| {
            p.header.frame = Frame::Map as u32;
            p.position.x = x;
            p.orientation = Quat::IDENTITY;
        })
    }

    fn results(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ self.name.clone(): {
            "received": self.received,
            "corrupt": self.corrupt,
            "alpha": self.alpha,
            "target_m": self.goal,
            "position_m": self.position,
        }}))
    }
}
