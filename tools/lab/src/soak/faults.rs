//! The fault injectors of `ambit soak`: `soak.fault` (an actor that panics once) and
//! `soak.sink` (counts and validates what the ingress delivered). The WebSocket
//! producers are in `soak_producer`.

use std::sync::atomic::{AtomicBool, Ordering};

use ambit_runtime::{Actor, ActorError, Context, Ports, Registry, Sub};
use ambit_schemas::{ContextEvent, Skeleton, Validate};
use serde::Deserialize;

/// Adds the soak's kinds (`soak.fault`, `soak.sink`) to `r` (child processes of a
/// soak are started by this binary, so they know them too).
pub fn register(r: &mut Registry) {
    r.register::<FaultActor>().register::<SinkActor>();
}

/// Set once a `soak.fault` of this process has panicked: its restarted incarnation
/// runs cleanly, so that the soak injects exactly one panic.
static PANICKED: AtomicBool = AtomicBool::new(false);

/// Config of `soak.fault`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultConfig {
    /// Panics at this tick of its first incarnation.
    pub panic_at_tick: u64,
}

/// `soak.fault`: panics once (an injected bug), then ticks cleanly after its restart.
pub struct FaultActor {
    panic_at_tick: u64,
    ticks: u64,
}

impl Actor for FaultActor {
    const KIND: &'static str = "soak.fault";
    type Config = FaultConfig;
    fn new(c: FaultConfig, _: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            panic_at_tick: c.panic_at_tick,
            ticks: 0,
        })
    }
    fn tick(&mut self, _: &mut Context) -> Result<(), ActorError> {
        self.ticks += 1;
        if self.ticks == self.panic_at_tick && !PANICKED.swap(true, Ordering::Relaxed) {
            panic!("soak: injected panic at tick {}", self.ticks);
        }
        Ok(())
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinkConfig {}

/// `soak.sink`: drains `skeleton` and `context` every tick and validates every sample.
pub struct SinkActor {
    skeleton: Sub<Skeleton>,
    context: Sub<ContextEvent>,
    valid: u64,
    invalid: u64,
    first_seq: Option<u64>,
    last_seq: u64,
}

impl Actor for SinkActor {
    const KIND: &'static str = "soak.sink";
    type Config = SinkConfig;
    fn new(_: SinkConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            skeleton: ports.subscribe("skeleton")?,
            context: ports.subscribe("context")?,
            valid: 0,
            invalid: 0,
            first_seq: None,
            last_seq: 0,
        })
    }
    fn tick(&mut self, _: &mut Context) -> Result<(), ActorError> {
        let (mut valid, mut invalid) = (0, 0);
        let mut judge = |ok: bool| {
            if ok { valid += 1 } else { invalid += 1 }
        };
        let (first, last) = (&mut self.first_seq, &mut self.last_seq);
        self.skeleton.drain(|s| {
            first.get_or_insert(s.header.seq);
            *last = s.header.seq;
            judge(s.validate().is_ok())
        })?;
        self.context.drain(|c| judge(c.validate().is_ok()))?;
        self.valid += valid;
        self.invalid += invalid;
        Ok(())
    }
    fn results(&self) -> Option<serde_json::Value> {
        Some(
            serde_json::json!({ "sink": { "valid": self.valid, "invalid": self.invalid,
            "skeleton_seq": [self.first_seq, self.last_seq] } }),
        )
    }
}
