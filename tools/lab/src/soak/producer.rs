//! The soak's WebSocket context producers, one stream in two languages: a Python client
//! (`examples/python/ambit_soak_producer.py` on the `websockets` package, the default: a
//! producer from outside Rust, as a lab's tools would be) speaking the acknowledged
//! protocol `ambit.ack/1` (`examples/python/ambit_ack_client.py`), and the same stream
//! from a Rust thread (`--producer rust`, for machines without Python) in the old,
//! unacknowledged form. Either sends `rate` messages per second in 10 ms batches, Kinect
//! frames and JSON-LD documents with 1 in 50 malformed JSON and 1 in 50 NaN frames,
//! numbered where the bus keeps them (a frame's tracking id is 2^56 + i, a document's
//! id `urn:soak:i`), and counts the ingress's refusals.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use ambit_schemas::AMBIT_CONTEXT_IRI;
use anyhow::{Context as _, Result, anyhow, bail};
use tungstenite::{Message as WsMessage, WebSocket};

/// The Python producer's source, written beside the soak's manifest at run time.
const PYTHON_PRODUCER: &str = include_str!("../../../../examples/python/ambit_soak_producer.py");
/// The acknowledged-protocol client it imports.
const PYTHON_ACK_CLIENT: &str = include_str!("../../../../examples/python/ambit_ack_client.py");

/// A frame's tracking id is this plus its message number.
pub const TRACKING_BASE: u64 = 1 << 56;

/// Seconds the Python producer waits, once stopped, for its last acknowledgements.
pub const DRAIN_S: f64 = 10.0;

/// Which producer feeds the ingress.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ProducerKind {
    /// `examples/python/ambit_soak_producer.py` (needs Python 3 with `websockets`).
    Python,
    /// A Rust thread (tungstenite) in the `ambit soak` process.
    Rust,
}

/// What a producer sent and heard back, at its end.
#[derive(Debug, Default, Clone, Copy)]
pub struct Sent {
    /// Valid messages sent (frames and documents).
    pub valid: u64,
    /// Malformed JSON and NaN frames sent.
    pub bad: u64,
    /// Refusal replies received.
    pub refusals: u64,
    /// Connection errors (each followed by a reconnect).
    pub reconnects: u64,
    /// Messages sent again after a reconnect (acknowledged form).
    pub resent: u64,
    /// Valid messages never acknowledged (`None`: the old form, which cannot tell).
    pub unacked_valid: Option<u64>,
    /// The protocol spoken: `ambit.ack/1` or `unacknowledged`.
    pub form: &'static str,
    /// Seconds from the producer's first batch to its stop.
    pub sending_s: f64,
}

impl Sent {
    /// Messages per second the producer kept while it sent (valid and bad).
    pub fn rate_per_s(&self) -> f64 {
        (self.valid + self.bad) as f64 / self.sending_s.max(1e-9)
    }
}

/// A running producer.
pub enum Producer {
    /// The Rust thread and what it counts.
    Thread {
        stop: Arc<AtomicBool>,
        counts: Arc<ProducerCounts>,
        handle: JoinHandle<f64>,
    },
    /// The Python process (stopped by closing its stdin).
    Python { child: Child, python: PathBuf },
}

/// Fails with the fix when `python` cannot run the producer.
pub fn check_python(python: &Path) -> Result<()> {
    let out = Command::new(python)
        .args(["-c", "import websockets.sync.client"])
        .output();
    match out {
        Ok(o) if o.status.success() => Ok(()),
        Ok(o) => bail!(
            "the soak's context producer is Python with the `websockets` package, which {} \
             lacks ({}): `{} -m pip install websockets`, or pass --python PATH, or \
             --producer rust",
            python.display(),
            String::from_utf8_lossy(&o.stderr)
                .trim()
                .lines()
                .last()
                .unwrap_or(""),
            python.display()
        ),
        Err(e) => bail!(
            "cannot run {} for the soak's context producer ({e}): install Python 3 with \
             `pip install websockets`, pass --python PATH (or set AMBIT_PYTHON), or pass \
             --producer rust",
            python.display()
        ),
    }
}

impl Producer {
    /// Starts a producer of `kind` sending `rate` msg/s to `ws://{addr}/`; the Python
    /// one's script is written into `dir`.
    pub fn start(
        kind: ProducerKind,
        python: &Path,
        dir: &Path,
        addr: &str,
        rate: u32,
    ) -> Result<Self> {
        match kind {
            ProducerKind::Rust => {
                let stop = Arc::new(AtomicBool::new(false));
                let counts = Arc::new(ProducerCounts::default());
                let (s, c, addr) = (stop.clone(), counts.clone(), addr.to_string());
                let handle = std::thread::spawn(move || produce(addr, rate, s, c));
                Ok(Producer::Thread {
                    stop,
                    counts,
                    handle,
                })
            }
            ProducerKind::Python => {
                let script = dir.join("ambit_soak_producer.py");
                let client = dir.join("ambit_ack_client.py");
                std::fs::write(&script, PYTHON_PRODUCER)
                    .and_then(|()| std::fs::write(&client, PYTHON_ACK_CLIENT))
                    .with_context(|| format!("writing {}", script.display()))?;
                let child = Command::new(python)
                    .arg(&script)
                    .args([
                        "--url",
                        &format!("ws://{addr}/"),
                        "--rate",
                        &rate.to_string(),
                        "--drain",
                        &DRAIN_S.to_string(),
                    ])
                    .stdin(Stdio::piped())
                    .stdout(Stdio::piped())
                    .stderr(Stdio::piped())
                    .spawn()
                    .with_context(|| {
                        format!(
                            "starting the producer {} {}",
                            python.display(),
                            script.display()
                        )
                    })?;
                Ok(Producer::Python {
                    child,
                    python: python.to_path_buf(),
                })
            }
        }
    }

    /// Stops the producer (the Python one waits up to [`DRAIN_S`] for its last
    /// acknowledgements, the Rust one 0.3 s for the last refusals) and returns its counts.
    pub fn finish(self) -> Result<Sent> {
        match self {
            Producer::Thread {
                stop,
                counts,
                handle,
            } => {
                stop.store(true, Ordering::Relaxed);
                let sending_s = handle
                    .join()
                    .map_err(|_| anyhow!("the producer thread panicked"))?;
                let n = |c: &AtomicU64| c.load(Ordering::Relaxed);
                Ok(Sent {
                    valid: n(&counts.valid),
                    bad: n(&counts.bad),
                    refusals: n(&counts.refusals),
                    reconnects: n(&counts.reconnects),
                    resent: 0,
                    unacked_valid: None,
                    form: "unacknowledged",
                    sending_s,
                })
            }
            Producer::Python { mut child, python } => {
                // Closing stdin is the stop signal (and a dead soak stops it the same way).
                if let Some(mut stdin) = child.stdin.take() {
                    let _ = stdin.flush();
                }
                let out = child
                    .wait_with_output()
                    .context("waiting for the Python producer")?;
                let stdout = String::from_utf8_lossy(&out.stdout);
                let stderr = String::from_utf8_lossy(&out.stderr);
                let last = stdout.lines().last().unwrap_or("");
                let v: serde_json::Value = match serde_json::from_str(last) {
                    Ok(v) if out.status.success() => v,
                    _ => bail!(
                        "the Python producer ({}) ended with {} and no counts: {}",
                        python.display(),
                        out.status,
                        stderr.trim()
                    ),
                };
                let n = |k: &str| {
                    v[k].as_u64()
                        .ok_or_else(|| anyhow!("the Python producer's counts lack `{k}`: {last}"))
                };
                Ok(Sent {
                    valid: n("valid")?,
                    bad: n("bad")?,
                    refusals: n("refusals")?,
                    reconnects: n("reconnects")?,
                    resent: n("resent")?,
                    unacked_valid: v["unacked_valid"].as_u64(),
                    form: if v["form"] == "ambit.ack/1" {
                        "ambit.ack/1"
                    } else {
                        "unacknowledged"
                    },
                    sending_s: v["sending_s"].as_f64().ok_or_else(|| {
                        anyhow!("the Python producer's counts lack `sending_s`: {last}")
                    })?,
                })
            }
        }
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
        r#"{{"bodies":[{{"trackingId":"{}","tracked":true,"joints":[{}]}}]}}"#,
        TRACKING_BASE + i,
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
/// Returns the seconds it sent for.
fn produce(addr: String, rate: u32, stop: Arc<AtomicBool>, counts: Arc<ProducerCounts>) -> f64 {
    let per_batch = (rate as f64 / 100.0).max(1.0);
    let mut i: u64 = 0;
    let mut owed = 0.0;
    let start = Instant::now();
    let sending = std::cell::Cell::new(0.0);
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
            sending.set(start.elapsed().as_secs_f64());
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
    if sending.get() == 0.0 {
        sending.set(start.elapsed().as_secs_f64()); // stopped while not connected
    }
    sending.get()
}
