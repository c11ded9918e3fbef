//! `kind = "python"`: an actor whose `tick` runs in a supervised Python process.
//!
//! The scheduler ticks a [`PythonActor`] like any actor; its tick is a round trip with
//! the child process (`python -m ambit.runner`, the package in `python/ambit`) over
//! four iceoryx2 services of the actor's own, `ambit/<domain>/_python/<actor>/...`:
//! `release` ([`TickRelease`]: tick index, the run's time, safe mode) and `done`
//! ([`TickDone`]: status, requests, a traceback or the results), each with an event
//! service (`release-event`, `done-event`) that wakes the waiting side, so neither side
//! spins. The child opens the actor's data topics itself, with the manifest's limits.
//!
//! - The scheduler waits for the tick's `done`: on the sim clock for as long as it takes
//!   (the run stays deterministic), up to [`HANG_LIMIT`] of wall time; on the real clock
//!   until the tick's deadline. A tick still running at its deadline is a deadline miss
//!   (the scheduler counts it, `on_miss` applies), the next release waits for it first,
//!   and one that runs longer than [`HANG_LIMIT`] kills the process: an actor error.
//! - An exception in `__init__`, `start` or `tick` is an actor error carrying the Python
//!   traceback; a process that exits or is killed is an actor error naming its status.
//!   The actor's restart policy applies: a restart starts a new process, which
//!   reconnects to the same topics (dead nodes' resources are cleaned first).
//!
//! The protocol and process handling are `process.rs`.

mod process;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

use ambit_schemas::{TickDone, TickRelease};

use crate::actor::{Context, DynActor};
use crate::bus::{Bus, TopicLimits};
use crate::error::ActorError;
use crate::manifest::{ActorSpec, ClockKind, Manifest, schema_type};

pub use process::HANG_LIMIT;

/// How long a Python actor may take to import, build and start, wall time.
pub const STARTUP_LIMIT: Duration = Duration::from_secs(60);

/// The limits of an actor's control services (`release`, `done`): one tick in flight,
/// two publishers and subscribers so that a killed process's stale port never blocks its
/// successor.
pub const CONTROL_LIMITS: TopicLimits = TopicLimits {
    buffer: 4,
    history: 0,
    max_publishers: 2,
    max_subscribers: 2,
    max_nodes: 4,
    overflow: crate::bus::Overflow::DropOldest,
};

/// The control topic `what` (`release`, `done`, `release-event`, `done-event`) of actor `name`.
pub fn control_topic(name: &str, what: &str) -> String {
    format!("_python/{name}/{what}")
}

/// A Python actor: the runtime's end of the tick protocol with its process.
pub struct PythonActor {
    link: process::Link,
    sim: bool,
    deadline: Duration,
    results: Option<serde_json::Value>,
}

/// The JSON the child reads (`AMBIT_ACTOR`): where its file and class are, its config,
/// its ports with their topics, types and limits, and its control services.
fn start_request(
    m: &Manifest,
    spec: &ActorSpec,
    domain: &str,
    rng_seed: u64,
) -> Result<String, ActorError> {
    let Some(py) = &spec.python else {
        return Err(ActorError::other("not a kind = \"python\" actor"));
    };
    let ports = |types: &BTreeMap<String, crate::manifest::PortType>,
                 topics: &BTreeMap<String, String>|
     -> Result<serde_json::Value, ActorError> {
        let mut out = serde_json::Map::new();
        for (port, ty) in types {
            let info = schema_type(&ty.name)
                .ok_or_else(|| ActorError::Config(format!("unknown type `{}`", ty.name)))?;
            let topic = topics.get(port).cloned().unwrap_or_else(|| port.clone());
            out.insert(
                port.clone(),
                serde_json::json!({
                    "topic": topic,
                    "type": info.name,
                    "limits": m.limits(&topic),
                }),
            );
        }
        Ok(serde_json::Value::Object(out))
    };
    let config = serde_json::to_value(&spec.config)
        .map_err(|e| ActorError::Config(format!("config is not JSON-like: {e}")))?;
    let path: PathBuf = m.base_dir().join(&py.path);
    let path = std::path::absolute(&path).unwrap_or(path);
    let req = serde_json::json!({
        "name": spec.name,
        "path": path,
        "class": py.class,
        "config": config,
        "domain": domain,
        "rng_seed": rng_seed,
        "period_ns": spec.period_ns,
        "publish": ports(&py.publish, &spec.publish)?,
        "subscribe": ports(&py.subscribe, &spec.subscribe)?,
        "control": {
            "release": control_topic(&spec.name, "release"),
            "done": control_topic(&spec.name, "done"),
            "release_event": control_topic(&spec.name, "release-event"),
            "done_event": control_topic(&spec.name, "done-event"),
            "limits": CONTROL_LIMITS,
        },
    });
    Ok(req.to_string())
}

impl PythonActor {
    /// The actor of manifest actor `spec` on `bus`: opens its control services, starts
    /// the process and waits until it has built and started the Python actor (its
    /// `start(ctx)` sees `ctx.now_ns` 0). `rng_seed` is the actor's seed (the run's seed
    /// and its name, as for a Rust actor).
    pub fn new(
        m: &Manifest,
        spec: &ActorSpec,
        bus: &Bus,
        clock: ClockKind,
        rng_seed: u64,
    ) -> Result<Self, ActorError> {
        let py = spec
            .python
            .as_ref()
            .ok_or_else(|| ActorError::other("not a kind = \"python\" actor"))?;
        let mut link = process::Link::open(bus, &spec.name)?;
        link.spawn(
            &py.interpreter(),
            &start_request(m, spec, bus.domain(), rng_seed)?,
        )?;
        Ok(Self {
            link,
            sim: clock == ClockKind::Sim,
            deadline: Duration::from_nanos(spec.deadline_ns),
            results: None,
        })
    }
}

impl DynActor for PythonActor {
    /// The process was started and its actor built and started in [`PythonActor::new`],
    /// so that the interpreter's start-up is over before the schedule's first cycle.
    fn start(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let budget = if self.sim { HANG_LIMIT } else { self.deadline };
        let release = TickRelease {
            tick: ctx.tick_index(),
            now_ns: ctx.now_ns(),
            command: TickRelease::TICK,
            safe_mode: u32::from(ctx.safe_mode()),
            ..Default::default()
        };
        match self.link.tick(release, budget)? {
            process::Answer::Late => {
                tracing::warn!(
                    actor = ctx.name(),
                    tick = ctx.tick_index(),
                    "python tick still running at its deadline"
                );
                Ok(())
            }
            process::Answer::Done(d) => {
                if d.flags & TickDone::FLAG_SAFE_MODE != 0 {
                    ctx.enter_safe_mode();
                }
                if d.flags & TickDone::FLAG_STOP_RUN != 0 {
                    ctx.request_stop();
                }
                Ok(())
            }
        }
    }

    fn stop(&mut self, ctx: &mut Context) {
        // A stop cannot fail the run, so a failure is logged and also put in the report's
        // results under the actor's name, where a reader of the results finds it.
        let failed = |why: String| {
            tracing::error!(actor = ctx.name(), "{why}");
            Some(serde_json::json!({ ctx.name(): { "stop_error": why } }))
        };
        match self.link.stop(ctx.tick_index(), ctx.now_ns()) {
            Ok(text) if text.trim().is_empty() => {}
            Ok(text) => match serde_json::from_str::<serde_json::Value>(&text) {
                Ok(v @ serde_json::Value::Object(_)) => self.results = Some(v),
                Ok(_) | Err(_) => {
                    self.results = failed(format!("results() did not give a JSON object: {text}"))
                }
            },
            Err(e) => self.results = failed(format!("python stop failed: {e}")),
        }
    }

    fn results(&self) -> Option<serde_json::Value> {
        self.results.clone()
    }
}
