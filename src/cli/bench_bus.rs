//! `ambit bench bus`: the same cross-process ping-pong and one-way stream, once through
//! Ambit's typed ports and once through raw iceoryx2, in one run.

use std::cell::Cell;
use std::collections::BTreeMap;
use std::io::BufRead;
use std::process::{Command, ExitCode, Stdio};
use std::rc::Rc;
use std::time::{Duration, Instant};

use ambit_runtime::metrics::ns_histogram;
use ambit_runtime::{Bus, Overflow, Ports, TopicLimits, clock};
use ambit_schemas::{Blob, Blob1K, Blob4K, Blob64, Blob256, Message};
use anyhow::{Context as _, Result, anyhow, bail};
use clap::{Args, ValueEnum};
use iceoryx2::prelude::*;
use serde_json::json;

#[derive(Args)]
pub struct BusArgs {
    /// Round trips per payload size and run (after 10% warm-up).
    #[arg(long, default_value_t = 10_000)]
    pub round_trips: u64,
    /// Messages in each throughput run.
    #[arg(long, default_value_t = 1_000_000)]
    pub messages: u64,
    /// Back-to-back pairs (Ambit, raw) per case; figures are medians over them.
    #[arg(long, default_value_t = 5)]
    pub pairs: u32,
    /// Print only the JSON report.
    #[arg(long)]
    pub json: bool,
    /// Run this process on CPU 0 and its peer on CPU 1, for both paths (as iceoryx2's own
    /// benchmarks pin their two participants): two busy-polling processes that migrate
    /// onto one CPU measure the OS, not the bus. Off by default: on a machine busy with
    /// other work a pinned peer can wait seconds for its CPU.
    #[arg(long)]
    pub pin: bool,
    /// Also measure the throughput with Ambit's ports on one side only (its publisher
    /// into a raw subscriber, a raw publisher into its subscriber), each against raw on
    /// both sides: which side a throughput gap is on.
    #[arg(long)]
    pub sides: bool,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
pub enum Path {
    Ambit,
    Raw,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
pub enum Mode {
    /// Echo every ping back as a pong.
    Echo,
    /// Count a one-way stream and report.
    Sink,
}

#[derive(Args)]
pub struct PeerArgs {
    #[arg(long, value_enum)]
    path: Path,
    #[arg(long, value_enum)]
    mode: Mode,
    #[arg(long)]
    payload: usize,
    #[arg(long)]
    domain: String,
    #[arg(long)]
    messages: u64,
    /// CPU to pin the peer to.
    #[arg(long)]
    cpu: Option<usize>,
}

fn limits(block: bool) -> TopicLimits {
    TopicLimits {
        buffer: if block { 256 } else { 4 },
        history: 0,
        overflow: if block {
            Overflow::Block
        } else {
            Overflow::DropOldest
        },
        ..TopicLimits::default()
    }
}

/// Raw iceoryx2 endpoints with the same limits Ambit's ports use.
struct Raw<T: Message> {
    _node: Node<ipc::Service>,
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, T, ()>,
    subscriber: iceoryx2::port::subscriber::Subscriber<ipc::Service, T, ()>,
}

fn raw<T: Message>(domain: &str, tx: &str, rx: &str, block: bool) -> Result<Raw<T>> {
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| anyhow!("{e:?}"))?;
    let l = limits(block);
    let open = |topic: &str| {
        ambit_runtime::bus::open_service::<T>(&node, domain, topic, &l).map_err(|e| anyhow!(e))
    };
    let strategy = if block {
        BackpressureStrategy::RetryUntilDelivered
    } else {
        BackpressureStrategy::DiscardData
    };
    let publisher = open(tx)?
        .publisher_builder()
        .backpressure_strategy(strategy)
        .max_loaned_samples(2)
        .create()
        .map_err(|e| anyhow!("{e:?}"))?;
    let subscriber = open(rx)?
        .subscriber_builder()
        .buffer_size(l.buffer)
        .create()
        .map_err(|e| anyhow!("{e:?}"))?;
    Ok(Raw {
        _node: node,
        publisher,
        subscriber,
    })
}

/// One endpoint pair, either path, with the same operations.
enum Ends<T: Message> {
    Ambit(Box<(Bus, ambit_runtime::Pub<T>, ambit_runtime::Sub<T>)>),
    Raw(Raw<T>),
}

impl<T: Message + Blob> Ends<T> {
    fn new(path: Path, domain: &str, who: &str, tx: &str, rx: &str, block: bool) -> Result<Self> {
        Ok(match path {
            Path::Raw => Ends::Raw(raw::<T>(domain, tx, rx, block)?),
            Path::Ambit => {
                let bus = Bus::new(domain, who).map_err(|e| anyhow!(e))?;
                let clock = Rc::new(Cell::new(0));
                let (p, s) = {
                    let (pm, sm) = (BTreeMap::new(), BTreeMap::new());
                    let lim = move |_: &str| limits(block);
                    let mut ports = Ports::standalone(Some(&bus), &pm, &sm, &lim, clock);
                    (ports.publish::<T>(tx)?, ports.subscribe::<T>(rx)?)
                };
                Ends::Ambit(Box::new((bus, p, s)))
            }
        })
    }

    /// Sends one sample whose first 8 data bytes carry `v`.
    fn send(&mut self, v: u64, len: usize) -> Result<()> {
        match self {
            Ends::Ambit(b) => {
                b.1.publish_with(|m| m.fill(len)[..8].copy_from_slice(&v.to_le_bytes()))?
            }
            Ends::Raw(r) => {
                let s = r.publisher.loan_uninit().map_err(|e| anyhow!("{e:?}"))?;
                let mut s = s.write_payload(T::default());
                s.payload_mut().fill(len)[..8].copy_from_slice(&v.to_le_bytes());
                s.payload_mut().header_mut().seq = v;
                s.send().map_err(|e| anyhow!("{e:?}"))?;
            }
        }
        Ok(())
    }

    /// Receives every queued sample, returning (count, last value, sequence gaps).
    fn recv(&mut self, last_seq: &mut u64, gaps: &mut u64) -> Result<(u64, u64)> {
        let mut n = 0;
        let mut v = 0;
        let mut see = |m: &T| {
            n += 1;
            v = u64::from_le_bytes(m.bytes()[..8].try_into().unwrap_or([0; 8]));
            let seq = m.header().seq;
            if *last_seq != 0 && seq > *last_seq + 1 {
                *gaps += seq - *last_seq - 1;
            }
            *last_seq = seq;
        };
        match self {
            Ends::Ambit(b) => {
                b.2.drain(&mut see)?;
            }
            Ends::Raw(r) => {
                while let Some(s) = r.subscriber.receive().map_err(|e| anyhow!("{e:?}"))? {
                    see(s.payload());
                }
            }
        }
        Ok((n, v))
    }
}

fn spawn_peer(
    path: Path,
    mode: Mode,
    payload: usize,
    domain: &str,
    messages: u64,
    cpu: Option<usize>,
) -> Result<std::process::Child> {
    let exe = std::env::current_exe().context("cannot find the ambit binary")?;
    let mut cmd = Command::new(exe);
    cmd.args([
        "bench",
        "bus-peer",
        "--payload",
        &payload.to_string(),
        "--domain",
        domain,
        "--messages",
        &messages.to_string(),
    ])
    .args(["--path", if path == Path::Ambit { "ambit" } else { "raw" }])
    .args(["--mode", if mode == Mode::Echo { "echo" } else { "sink" }])
    .args(cpu.map(|c| format!("--cpu={c}")))
    .stdout(Stdio::piped())
    .stdin(Stdio::null());
    Ok(cmd.spawn()?)
}

/// Waits for a bench peer's `ready` line; returns the rest of its stdout.
pub fn wait_ready(
    child: &mut std::process::Child,
) -> Result<std::io::Lines<std::io::BufReader<std::process::ChildStdout>>> {
    let out = child
        .stdout
        .take()
        .ok_or_else(|| anyhow!("peer has no stdout"))?;
    let mut lines = std::io::BufReader::new(out).lines();
    match lines.next() {
        Some(Ok(l)) if l == "ready" => Ok(lines),
        other => bail!("bench peer did not start: {other:?}"),
    }
}

/// Half round-trip latency (ns) of `round_trips` pings between `ends`: `send(ends, i)`
/// sends ping `i`, `pong(ends, i)` polls for its answer. Pings start at `first`; the
/// first `round_trips / 10` are a warm-up and not counted. Returns (p50, p99); fails if a ping has no answer
/// within 2 s, naming `what` was measured.
pub fn ping_pong_latency<E>(
    ends: &mut E,
    first: u64,
    round_trips: u64,
    what: &str,
    mut send: impl FnMut(&mut E, u64) -> Result<()>,
    mut pong: impl FnMut(&mut E, u64) -> Result<bool>,
) -> Result<(u64, u64)> {
    let mut hist = ns_histogram();
    let warm = round_trips / 10;
    for i in first..first + round_trips + warm {
        let t0 = clock::mono_ns();
        send(ends, i)?;
        let deadline = Instant::now() + Duration::from_secs(2);
        while !pong(ends, i)? {
            if Instant::now() > deadline {
                bail!("no pong for ping {i} within 2 s ({what})");
            }
            std::hint::spin_loop();
        }
        if i >= first + warm {
            let _ = hist.record(((clock::mono_ns() - t0) / 2).max(1));
        }
    }
    Ok((hist.value_at_quantile(0.5), hist.value_at_quantile(0.99)))
}

/// Cross-process one-way latency (p50, p99 ns) of `payload`-byte pings over `path`, to
/// a peer process started from this binary (`bench bus-peer`), pinned to `peer_cpu`.
pub fn ping_pong<T: Message + Blob>(
    path: Path,
    payload: usize,
    round_trips: u64,
    peer_cpu: Option<usize>,
) -> Result<(u64, u64)> {
    let domain = ambit_runtime::launcher::fresh_domain();
    let mut child = spawn_peer(path, Mode::Echo, payload, &domain, round_trips, peer_cpu)?;
    let _lines = wait_ready(&mut child)?;
    let mut ends = Ends::<T>::new(path, &domain, "pinger", "ping", "pong", false)?;
    std::thread::sleep(Duration::from_millis(50)); // let both sides connect
    let (mut last_seq, mut gaps) = (0, 0);
    let what = format!("{path:?}, {payload} B");
    let latency = ping_pong_latency(
        &mut ends,
        1,
        round_trips,
        &what,
        |e, i| e.send(i, payload),
        |e, i| {
            let (n, v) = e.recv(&mut last_seq, &mut gaps)?;
            Ok(n > 0 && v == i)
        },
    );
    if latency.is_err() {
        let _ = child.kill();
    }
    let latency = latency?;
    ends.send(u64::MAX, payload)?; // tells the peer to stop
    let _ = child.wait();
    Ok(latency)
}

/// One throughput run: this process publishes on `source`'s ports, the peer subscribes
/// on `sink`'s.
fn throughput<T: Message + Blob>(
    (path, sink): (Path, Path),
    messages: u64,
    peer_cpu: Option<usize>,
) -> Result<(f64, u64)> {
    let domain = ambit_runtime::launcher::fresh_domain();
    let mut child = spawn_peer(sink, Mode::Sink, T::CAPACITY, &domain, messages, peer_cpu)?;
    let mut lines = wait_ready(&mut child)?;
    let mut ends = Ends::<T>::new(path, &domain, "source", "stream", "unused", true)?;
    std::thread::sleep(Duration::from_millis(100));
    for i in 1..=messages {
        ends.send(i, T::CAPACITY)?;
    }
    let line = lines
        .next()
        .ok_or_else(|| anyhow!("sink printed no result"))??;
    let _ = child.wait();
    let v: serde_json::Value = serde_json::from_str(&line)?;
    let rate = v["msgs_per_s"].as_f64().unwrap_or(0.0);
    let received = v["received"].as_u64().unwrap_or(0);
    Ok((
        rate,
        messages - received.min(messages) + v["gaps"].as_u64().unwrap_or(0),
    ))
}

/// The median of `v`, NaN when empty (no pair measured).
fn median(v: &[f64]) -> f64 {
    super::experiment_summary::median(v).unwrap_or(f64::NAN)
}

/// Runs `measure` for both paths in `pairs` back-to-back pairs, the order alternating
/// (Ambit first, then raw first), so a machine that speeds up or slows down during the
/// run biases neither side. Returns each path's results in run order.
fn pairs<R>(pairs: u32, mut measure: impl FnMut(Path) -> Result<R>) -> Result<(Vec<R>, Vec<R>)> {
    let (mut ambit, mut raw) = (Vec::new(), Vec::new());
    for i in 0..pairs.max(1) {
        if i % 2 == 0 {
            ambit.push(measure(Path::Ambit)?);
            raw.push(measure(Path::Raw)?);
        } else {
            raw.push(measure(Path::Raw)?);
            ambit.push(measure(Path::Ambit)?);
        }
    }
    Ok((ambit, raw))
}

fn latency_case<T: Message + Blob>(
    payload: usize,
    a: &BusArgs,
    peer_cpu: Option<usize>,
) -> Result<serde_json::Value> {
    let (am, rw) = pairs(a.pairs, |p| {
        ping_pong::<T>(p, payload, a.round_trips, peer_cpu)
    })?;
    let ratio: Vec<f64> = am
        .iter()
        .zip(&rw)
        .map(|(x, y)| x.0 as f64 / y.0.max(1) as f64)
        .collect();
    let med = |v: &[(u64, u64)], f: fn(&(u64, u64)) -> u64| {
        median(&v.iter().map(|x| f(x) as f64).collect::<Vec<_>>())
    };
    let (a50, a99, r50, r99) = (
        med(&am, |x| x.0),
        med(&am, |x| x.1),
        med(&rw, |x| x.0),
        med(&rw, |x| x.1),
    );
    if !a.json {
        eprintln!("{payload} B: ambit p50 {a50} ns p99 {a99} ns | raw p50 {r50} ns p99 {r99} ns");
    }
    Ok(json!({
        "payload_bytes": payload,
        "ambit": {"p50_ns": a50, "p99_ns": a99},
        "raw_iceoryx2": {"p50_ns": r50, "p99_ns": r99},
        "ratio_p50": median(&ratio),
        "pairs_ratio_p50": ratio,
    }))
}

/// With `--pin`, pins this process to CPU 0 and returns the peer's CPU (1).
fn pin(a: &BusArgs) -> Result<Option<usize>> {
    if !a.pin {
        return Ok(None);
    }
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cpus < 2 {
        bail!("--pin needs two CPUs, and this machine has {cpus} (hint: leave --pin out)");
    }
    clock::pin_to(&[0])
        .map_err(|e| anyhow!("cannot pin the bench to CPU 0: {e} (hint: leave --pin out)"))?;
    Ok(Some(1))
}

pub fn run(a: BusArgs) -> Result<ExitCode> {
    let peer_cpu = pin(&a)?;
    let results = vec![
        latency_case::<Blob64>(64, &a, peer_cpu)?,
        latency_case::<Blob1K>(1024, &a, peer_cpu)?,
        latency_case::<Blob4K>(4096, &a, peer_cpu)?,
    ];
    let (am, rw) = pairs(a.pairs, |p| {
        throughput::<Blob256>((p, p), a.messages, peer_cpu)
    })?;
    let ratios = |am: &[(f64, u64)], rw: &[(f64, u64)]| -> Vec<f64> {
        am.iter().zip(rw).map(|(x, y)| x.0 / y.0.max(1.0)).collect()
    };
    let ratio = ratios(&am, &rw);
    // Ambit's ports on one side only, each against raw on both (`--sides`).
    let mut sides = serde_json::Map::new();
    for (name, ambit_side) in [
        ("ambit_publisher", (Path::Ambit, Path::Raw)),
        ("ambit_subscriber", (Path::Raw, Path::Ambit)),
    ]
    .into_iter()
    .filter(|_| a.sides)
    {
        let (one, raw) = pairs(a.pairs, |p| {
            let ends = if p == Path::Ambit { ambit_side } else { (p, p) };
            throughput::<Blob256>(ends, a.messages, peer_cpu)
        })?;
        let r = ratios(&one, &raw);
        let lost = one.iter().chain(&raw).map(|x| x.1).sum::<u64>();
        sides.insert(
            name.into(),
            json!({"ratio": median(&r), "pairs_ratio": r, "lost": lost}),
        );
    }
    let rate = |v: &[(f64, u64)]| median(&v.iter().map(|x| x.0).collect::<Vec<_>>());
    // The fastest run of each path: another process on the machine only ever slows a
    // run down, so the best one is the least disturbed.
    let best = |v: &[(f64, u64)]| v.iter().map(|x| x.0).fold(0.0, f64::max);
    let report = json!({
        "method": "each figure is the median over back-to-back pairs (Ambit and raw iceoryx2 alternating which goes first); ratios are medians of the per-pair ratios",
        "pairs": a.pairs.max(1),
        "cpus": peer_cpu.map(|c| json!({"bench": 0, "peer": c})),
        "results": results,
        "throughput": {
            "payload_bytes": 256,
            "messages": a.messages,
            "ambit_msgs_per_s": rate(&am),
            "raw_iceoryx2_msgs_per_s": rate(&rw),
            "ratio": median(&ratio),
            "pairs_ratio": ratio,
            "ambit_pairs_msgs_per_s": am.iter().map(|x| x.0).collect::<Vec<_>>(),
            "raw_iceoryx2_pairs_msgs_per_s": rw.iter().map(|x| x.0).collect::<Vec<_>>(),
            "best_ratio": best(&am) / best(&rw).max(1.0),
            "lost": am.iter().map(|x| x.1).sum::<u64>(),
            "raw_lost": rw.iter().map(|x| x.1).sum::<u64>(),
        },
        "throughput_sides": a.sides.then_some(sides),
    });
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(ExitCode::SUCCESS)
}

fn peer_typed<T: Message + Blob>(a: &PeerArgs) -> Result<()> {
    if let Some(c) = a.cpu {
        clock::pin_to(&[c]).map_err(|e| anyhow!("cannot pin the bench peer to CPU {c}: {e}"))?;
    }
    let block = a.mode == Mode::Sink;
    let (tx, rx) = if block {
        ("unused", "stream")
    } else {
        ("pong", "ping")
    };
    let mut ends = Ends::<T>::new(a.path, &a.domain, "peer", tx, rx, block)?;
    println!("ready");
    let (mut last_seq, mut gaps) = (0, 0);
    let idle_limit = Duration::from_secs(10);
    let mut idle = Instant::now();
    match a.mode {
        Mode::Echo => loop {
            let (n, v) = ends.recv(&mut last_seq, &mut gaps)?;
            if n > 0 {
                if v == u64::MAX {
                    return Ok(());
                }
                ends.send(v, a.payload)?;
                idle = Instant::now();
            } else if idle.elapsed() > idle_limit {
                bail!("peer idle for 10 s");
            }
        },
        Mode::Sink => {
            let mut received = 0;
            let mut first = None;
            while received < a.messages {
                let (n, _) = ends.recv(&mut last_seq, &mut gaps)?;
                if n > 0 {
                    first.get_or_insert_with(Instant::now);
                    received += n;
                    idle = Instant::now();
                } else if idle.elapsed() > idle_limit {
                    break;
                }
            }
            let dt = first.map(|f| f.elapsed().as_secs_f64()).unwrap_or(1.0);
            // The first sample starts the clock: rate over the remaining intervals.
            let rate = received.saturating_sub(1) as f64 / dt.max(1e-9);
            println!(
                "{}",
                json!({"received": received, "gaps": gaps, "msgs_per_s": rate})
            );
            Ok(())
        }
    }
}

pub fn peer(a: PeerArgs) -> Result<ExitCode> {
    match a.payload {
        0..=64 => peer_typed::<Blob64>(&a)?,
        65..=256 => peer_typed::<Blob256>(&a)?,
        257..=1024 => peer_typed::<Blob1K>(&a)?,
        _ => peer_typed::<Blob4K>(&a)?,
    }
    Ok(ExitCode::SUCCESS)
}
