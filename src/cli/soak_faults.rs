//! The fault injectors and the judge of `ambit soak`: `soak.fault` (an actor that
//! panics once), `soak.sink` (counts and validates what the ingress delivered) and the
//! WebSocket producer that sends valid Kinect frames and context documents mixed with
//! malformed JSON and NaN frames.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use ambit_runtime::{Actor, ActorError, Context, Ports, Registry, Sub};
use ambit_schemas::{AMBIT_CONTEXT_IRI, ContextEvent, Skeleton, Validate};
use serde::Deserialize;
use tungstenite::{Message as WsMessage, WebSocket};

/// The actor kinds of the soak plus every kind of `ambit_actors` (child processes of a
/// soak are started with this registry too).
pub fn registry() -> Registry {
    let mut r = ambit_actors::registry();
    r.register::<FaultActor>().register::<SinkActor>();
    r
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

/// What the producer sent and heard back.
#[derive(Debug, Default)]
pub struct ProducerCounts {
    /// Valid messages sent (frames and documents).
    pub valid: AtomicU64,
    /// Malformed JSON and NaN frames sent.
    pub bad: AtomicU64,
    /// Refusal replies received.
    pub refusals: AtomicU64,
    /// Connection errors (each followed by a reconnect).
    pub reconnects: AtomicU64,
}

fn kinect_frame(i: u64) -> String {
    let sway = 0.02 * (i as f64 * 0.3).sin();
    let joints: Vec<String> = (0..25)
        .map(|j| {
            format!(
                r#"{{"cameraX":{},"cameraY":{},"cameraZ":2.5,"orientationX":0,"orientationY":0,"orientationZ":0,"orientationW":1}}"#,
                sway + 0.01 * j as f64,
                0.05 * j as f64 - 0.6
            )
        })
        .collect();
    format!(
        r#"{{"bodies":[{{"trackingId":"72057594037927936","tracked":true,"joints":[{}]}}]}}"#,
        joints.join(",")
    )
}

fn context_doc(i: u64) -> String {
    format!(
        r#"{{"@context":"{AMBIT_CONTEXT_IRI}","id":"urn:soak:{i}","type":"Observation","madeBySensor":"urn:ambit:soak-producer","observedProperty":"ambit:gesture","hasSimpleResult":"beckon","resultTime":"2026-12-14T11:30:00.25Z"}}"#
    )
}

/// Message `i` of the stream: 1 in 50 malformed JSON, 1 in 50 a frame with a NaN, 1 in
/// 10 a context document, the rest Kinect frames. `true` when it is valid.
fn message(i: u64) -> (String, bool) {
    match i % 50 {
        7 => (
            r#"{"bodies": [{"trackingId": "1", "joints": ["#.into(),
            false,
        ),
        31 => (
            kinect_frame(i).replacen("\"cameraX\":", "\"cameraX\":NaN,\"x\":", 1),
            false,
        ),
        k if k % 10 == 3 => (context_doc(i), true),
        _ => (kinect_frame(i), true),
    }
}

fn drain_replies<S: std::io::Read + std::io::Write>(
    ws: &mut WebSocket<S>,
    counts: &ProducerCounts,
) -> Result<(), tungstenite::Error> {
    loop {
        match ws.read() {
            Ok(WsMessage::Text(_)) => {
                counts.refusals.fetch_add(1, Ordering::Relaxed);
            }
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                return Ok(());
            }
            Err(e) => return Err(e),
        }
    }
}

/// Sends `rate` messages per second to `ws://{addr}/` in 10 ms batches until `stop`,
/// reading the server's refusals between batches; reconnects after a connection error.
pub fn produce(addr: String, rate: u32, stop: Arc<AtomicBool>, counts: Arc<ProducerCounts>) {
    let per_batch = (rate as f64 / 100.0).max(1.0);
    let mut i: u64 = 0;
    let mut owed = 0.0;
    let start = Instant::now();
    let mut tick = 0u64;
    while !stop.load(Ordering::Relaxed) {
        let url = format!("ws://{addr}/");
        let (mut ws, _) = match tungstenite::connect(&url) {
            Ok(c) => c,
            Err(_) => {
                std::thread::sleep(Duration::from_millis(50)); // the ingress is not up yet
                continue;
            }
        };
        if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_mut() {
            let _ = s.set_read_timeout(Some(Duration::from_millis(1)));
        }
        let result: Result<(), tungstenite::Error> = (|| {
            while !stop.load(Ordering::Relaxed) {
                owed += per_batch;
                while owed >= 1.0 {
                    owed -= 1.0;
                    let (text, valid) = message(i);
                    i += 1;
                    ws.send(WsMessage::text(text))?;
                    let c = if valid { &counts.valid } else { &counts.bad };
                    c.fetch_add(1, Ordering::Relaxed);
                }
                drain_replies(&mut ws, &counts)?;
                tick += 1;
                // Absolute 10 ms pacing from the start (no drift).
                let due = start + Duration::from_millis(10 * tick);
                if let Some(d) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(d);
                }
            }
            // Let the last refusals arrive, then close.
            let until = Instant::now() + Duration::from_millis(300);
            while Instant::now() < until {
                drain_replies(&mut ws, &counts)?;
            }
            ws.close(None)
        })();
        if result.is_err() && !stop.load(Ordering::Relaxed) {
            counts.reconnects.fetch_add(1, Ordering::Relaxed);
        }
    }
}
