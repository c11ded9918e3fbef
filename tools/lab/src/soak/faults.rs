//! The fault injectors of `ambit soak`: `soak.fault` (an actor that panics once) and
//! `soak.sink` (counts and validates what the ingress delivered, and which of the
//! producer's numbered messages came, each once or more). The WebSocket producers are
//! in `producer`.

use std::sync::atomic::{AtomicBool, Ordering};

use ambit_runtime::{Actor, ActorError, Context, Ports, Registry, Sub};
use ambit_schemas::{ContextEvent, Skeleton, Validate};
use serde::Deserialize;

use super::producer::TRACKING_BASE;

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

/// Config of `soak.sink`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinkConfig {
    /// Message numbers it tells apart (`0..numbers`; one bit each, allocated once).
    pub numbers: u64,
}

/// The numbers seen, one bit each (allocated at construction, never on a tick).
struct Seen {
    bits: Vec<u64>,
    distinct: u64,
    duplicates: u64,
    unnumbered: u64,
}

impl Seen {
    fn note(&mut self, n: Option<u64>) {
        let Some(n) = n.filter(|n| (*n as usize) < self.bits.len() * 64) else {
            self.unnumbered += 1;
            return;
        };
        let (w, b) = ((n / 64) as usize, n % 64);
        if self.bits[w] & (1 << b) != 0 {
            self.duplicates += 1;
        } else {
            self.bits[w] |= 1 << b;
            self.distinct += 1;
        }
    }
}

/// The number of a producer's frame: its first body's tracking id less 2^56.
fn frame_number(s: &Skeleton) -> Option<u64> {
    s.bodies().first()?.tracking_id.checked_sub(TRACKING_BASE)
}

/// The number of a producer's document: the digits after `urn:soak:`.
fn document_number(c: &ContextEvent) -> Option<u64> {
    let doc = c.document().ok()?;
    let at = doc.find("urn:soak:")? + "urn:soak:".len();
    let digits = doc[at..].bytes().take_while(u8::is_ascii_digit).count();
    doc[at..at + digits].parse().ok()
}

/// `soak.sink`: drains `skeleton` and `context` every tick, validates every sample and
/// notes its producer number.
pub struct SinkActor {
    skeleton: Sub<Skeleton>,
    context: Sub<ContextEvent>,
    valid: u64,
    invalid: u64,
    first_seq: Option<u64>,
    last_seq: u64,
    seen: Seen,
}

impl Actor for SinkActor {
    const KIND: &'static str = "soak.sink";
    type Config = SinkConfig;
    fn new(c: SinkConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        if c.numbers == 0 || c.numbers > 1 << 32 {
            return Err(ActorError::Config(format!(
                "numbers = {}: give 1..=2^32 (the messages the producer may send)",
                c.numbers
            )));
        }
        Ok(Self {
            seen: Seen {
                bits: vec![0; c.numbers.div_ceil(64) as usize],
                distinct: 0,
                duplicates: 0,
                unnumbered: 0,
            },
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
        let (first, last, seen) = (&mut self.first_seq, &mut self.last_seq, &mut self.seen);
        self.skeleton.drain(|s| {
            first.get_or_insert(s.header.seq);
            *last = s.header.seq;
            seen.note(frame_number(s));
            judge(s.validate().is_ok())
        })?;
        self.context.drain(|c| {
            seen.note(document_number(c));
            judge(c.validate().is_ok())
        })?;
        self.valid += valid;
        self.invalid += invalid;
        Ok(())
    }
    fn results(&self) -> Option<serde_json::Value> {
        Some(
            serde_json::json!({ "sink": { "valid": self.valid, "invalid": self.invalid,
            "skeleton_seq": [self.first_seq, self.last_seq],
            "distinct": self.seen.distinct, "duplicates": self.seen.duplicates,
            "unnumbered": self.seen.unnumbered } }),
        )
    }
}
