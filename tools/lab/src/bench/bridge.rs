//! `ambit bench bridge`: cross-process ping-pong through the Zenoh bridge's byte path on
//! loopback (C layout bytes + attachment, Zenoh TCP, lock-free handoff), against the
//! same payloads over the local iceoryx2 bus in the same run, and a one-way 256 B
//! stream's delivered rate over Zenoh. Latency is measured twice over Zenoh: peer to
//! peer, and client to client through a router (the `zenoh` crate's own, started in
//! this process: the topology of `mode = "client"` bridges).

use std::cell::Cell;
use std::collections::BTreeMap;
use std::io::BufRead;
use std::process::{Child, Command, ExitCode, Stdio};
use std::rc::Rc;
use std::time::{Duration, Instant};

use ambit_bridge::{BridgeConfig, BridgeMode, TopicSpec, ZenohLink, ZenohRouter, key_expr};
use ambit_runtime::metrics::ns_histogram;
use ambit_runtime::{Bus, Overflow, Ports, TopicLimits, clock};
use ambit_schemas::wire::{as_bytes, from_bytes, layout_hash};
use ambit_schemas::{Blob, Blob4K, Blob256, Message};
use anyhow::{Context as _, Result, anyhow, bail};
use clap::{Args, ValueEnum};
use serde_json::json;

#[derive(Args)]
pub struct BridgeArgs {
    /// Round trips per payload size and path (after 10% warm-up).
    #[arg(long, default_value_t = 5_000)]
    pub round_trips: u64,
    /// Messages in the Zenoh throughput run (256 B).
    #[arg(long, default_value_t = 200_000)]
    pub messages: u64,
    /// Print only the JSON report.
    #[arg(long)]
    pub json: bool,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
pub enum PeerMode {
    /// Send every ping back as a pong.
    Echo,
    /// Count a one-way stream and print the rate.
    Sink,
}

#[derive(Args)]
pub struct BridgePeerArgs {
    #[arg(long)]
    connect: String,
    #[arg(long)]
    domain: String,
    #[arg(long)]
    payload: usize,
    #[arg(long, value_enum)]
    mode: PeerMode,
    #[arg(long)]
    messages: u64,
    /// Join as a Zenoh client (of the router at --connect) instead of a peer.
    #[arg(long)]
    client: bool,
}

fn spec(topic: &str, type_name: &str) -> TopicSpec {
    TopicSpec {
        topic: topic.into(),
        type_name: type_name.into(),
    }
}

/// A bridge config in `mode` that exports `tx` and imports `rx` as `T`.
fn link_config<T: Message>(
    mode: BridgeMode,
    domain: &str,
    listen: Option<&str>,
    connect: Option<&str>,
    tx: &str,
    rx: &str,
) -> BridgeConfig {
    BridgeConfig {
        mode,
        domain: domain.into(),
        connect: connect.into_iter().map(String::from).collect(),
        listen: listen.into_iter().map(String::from).collect(),
        export: vec![spec(tx, T::TYPE_NAME)],
        import: vec![spec(rx, T::TYPE_NAME)],
        queue: 1024,
        multicast_scouting: false,
    }
}

/// The Zenoh path's two ends in this process.
struct ZenohEnds<T: Message> {
    link: ZenohLink,
    tx: ambit_bridge::Exporter,
    rx: ambit_bridge::Importer,
    msg: T,
}

impl<T: Message + Blob> ZenohEnds<T> {
    fn open(cfg: &BridgeConfig) -> Result<Self> {
        let link = ZenohLink::open(cfg)?;
        let (tx, rx) = (&cfg.export[0].topic, &cfg.import[0].topic);
        let exporter =
            link.exporter(&key_expr(&cfg.domain, tx), T::TYPE_NAME, layout_hash::<T>())?;
        let importer = link.importer(
            &key_expr(&cfg.domain, rx),
            T::TYPE_NAME,
            layout_hash::<T>(),
            size_of::<T>(),
            cfg.queue,
        )?;
        Ok(Self {
            link,
            tx: exporter,
            rx: importer,
            msg: T::default(),
        })
    }

    fn send(&mut self, v: u64, len: usize) -> Result<()> {
        self.msg.header_mut().seq = v;
        self.msg.fill(len)[..8].copy_from_slice(&v.to_le_bytes());
        self.tx.send(as_bytes(&self.msg))?;
        Ok(())
    }

    /// The value of the oldest queued sample, if any.
    fn recv(&mut self) -> Result<Option<u64>> {
        let Some((_, buf)) = self.rx.pop() else {
            return Ok(None);
        };
        let m = from_bytes::<T>(&buf);
        self.rx.recycle(buf);
        let m = m?;
        Ok(Some(u64::from_le_bytes(m.bytes()[..8].try_into()?)))
    }
}

fn free_port() -> Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port())
}

fn spawn(
    args: &[String],
) -> Result<(
    Child,
    std::io::Lines<std::io::BufReader<std::process::ChildStdout>>,
)> {
    let exe = std::env::current_exe().context("cannot find the ambit binary")?;
    let mut child = Command::new(exe)
        .args(args)
        .stdout(Stdio::piped())
        .stdin(Stdio::null())
        .spawn()?;
    let out = child
        .stdout
        .take()
        .ok_or_else(|| anyhow!("peer has no stdout"))?;
    let mut lines = std::io::BufReader::new(out).lines();
    match lines.next() {
        Some(Ok(l)) if l == "ready" => Ok((child, lines)),
        other => {
            let _ = child.kill();
            bail!("bench peer did not start: {other:?}")
        }
    }
}

fn spawn_zenoh_peer(
    mode: PeerMode,
    payload: usize,
    domain: &str,
    endpoint: &str,
    messages: u64,
    client: bool,
) -> Result<(
    Child,
    std::io::Lines<std::io::BufReader<std::process::ChildStdout>>,
)> {
    let mode = if mode == PeerMode::Echo {
        "echo"
    } else {
        "sink"
    };
    let mut args: Vec<String> = [
        "bench",
        "bridge-peer",
        "--connect",
        endpoint,
        "--domain",
        domain,
        "--payload",
        &payload.to_string(),
        "--mode",
        mode,
        "--messages",
        &messages.to_string(),
    ]
    .map(String::from)
    .to_vec();
    if client {
        args.push("--client".into());
    }
    spawn(&args)
}

/// Waits for `v` to come back; `resend` is called every 100 ms (used while the peers'
/// declarations propagate). Returns false on timeout.
fn wait_for(
    mut recv: impl FnMut() -> Result<Option<u64>>,
    v: u64,
    timeout: Duration,
    mut resend: impl FnMut() -> Result<()>,
) -> Result<bool> {
    let start = Instant::now();
    let mut last = Instant::now();
    loop {
        if recv()? == Some(v) {
            return Ok(true);
        }
        if start.elapsed() > timeout {
            return Ok(false);
        }
        if last.elapsed() > Duration::from_millis(100) {
            resend()?;
            last = Instant::now();
        }
        std::hint::spin_loop();
    }
}

/// How the two bench ends meet over Zenoh.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Topology {
    /// This end listens, the peer connects to it.
    Peers,
    /// Both ends are clients of a router in this process (the `zenoh` crate's own).
    ClientsOfRouter,
}

fn zenoh_ping_pong<T: Message + Blob>(
    payload: usize,
    round_trips: u64,
    topology: Topology,
) -> Result<(u64, u64)> {
    let domain = ambit_runtime::launcher::fresh_domain();
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let client = topology == Topology::ClientsOfRouter;
    let router = if client {
        Some(ZenohRouter::start(std::slice::from_ref(&endpoint))?)
    } else {
        None
    };
    let cfg = if client {
        link_config::<T>(
            BridgeMode::Client,
            &domain,
            None,
            Some(&endpoint),
            "ping",
            "pong",
        )
    } else {
        link_config::<T>(
            BridgeMode::Peer,
            &domain,
            Some(&endpoint),
            None,
            "ping",
            "pong",
        )
    };
    let mut ends = ZenohEnds::<T>::open(&cfg)?;
    let (mut child, _lines) = spawn_zenoh_peer(
        PeerMode::Echo,
        payload,
        &domain,
        &endpoint,
        round_trips,
        client,
    )?;
    // First contact: resend until the peer's subscriber is known here.
    let ends_cell = std::cell::RefCell::new(&mut ends);
    let ok = wait_for(
        || ends_cell.borrow_mut().recv(),
        1,
        Duration::from_secs(10),
        || ends_cell.borrow_mut().send(1, payload),
    )?;
    if !ok {
        let _ = child.kill();
        bail!("the Zenoh bench peer never answered on {endpoint}");
    }
    while ends.recv()?.is_some() {}
    let mut hist = ns_histogram();
    let warm = round_trips / 10;
    for i in 2..=round_trips + warm + 1 {
        let t0 = clock::mono_ns();
        ends.send(i, payload)?;
        let deadline = Instant::now() + Duration::from_secs(2);
        loop {
            match ends.recv()? {
                Some(v) if v == i => break,
                Some(_) => {}
                None if Instant::now() > deadline => {
                    let _ = child.kill();
                    bail!("no pong for ping {i} within 2 s (zenoh, {payload} B)");
                }
                None => std::hint::spin_loop(),
            }
        }
        if i > warm + 1 {
            let _ = hist.record(((clock::mono_ns() - t0) / 2).max(1));
        }
    }
    ends.send(u64::MAX, payload)?;
    let _ = child.wait();
    ends.link.close();
    if let Some(r) = router {
        r.close();
    }
    Ok((hist.value_at_quantile(0.5), hist.value_at_quantile(0.99)))
}

/// `ambit bench bus-peer`'s limits for ping-pong (it must see the same service config).
fn bus_limits() -> TopicLimits {
    TopicLimits {
        buffer: 4,
        history: 0,
        overflow: Overflow::DropOldest,
        ..TopicLimits::default()
    }
}

fn local_ping_pong<T: Message + Blob>(payload: usize, round_trips: u64) -> Result<(u64, u64)> {
    let domain = ambit_runtime::launcher::fresh_domain();
    let args = [
        "bench",
        "bus-peer",
        "--path",
        "ambit",
        "--mode",
        "echo",
        "--payload",
        &payload.to_string(),
        "--domain",
        &domain,
        "--messages",
        &round_trips.to_string(),
    ];
    let (mut child, _lines) = spawn(&args.map(String::from))?;
    let bus = Bus::new(&domain, "bridge-bench").map_err(|e| anyhow!(e))?;
    let (pm, sm) = (BTreeMap::new(), BTreeMap::new());
    let lim = |_: &str| bus_limits();
    let mut ports = Ports::standalone(Some(&bus), &pm, &sm, &lim, Rc::new(Cell::new(0)));
    let mut tx = ports.publish::<T>("ping")?;
    let mut rx = ports.subscribe::<T>("pong")?;
    let mut send =
        |v: u64| tx.publish_with(|m| m.fill(payload)[..8].copy_from_slice(&v.to_le_bytes()));
    std::thread::sleep(Duration::from_millis(50)); // both sides connect
    let mut hist = ns_histogram();
    let warm = round_trips / 10;
    for i in 1..=round_trips + warm {
        let t0 = clock::mono_ns();
        send(i)?;
        let deadline = Instant::now() + Duration::from_secs(2);
        loop {
            let mut got = false;
            rx.drain(|m| got |= m.bytes()[..8] == i.to_le_bytes())?;
            if got {
                break;
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                bail!("no pong for ping {i} within 2 s (local bus, {payload} B)");
            }
            std::hint::spin_loop();
        }
        if i > warm {
            let _ = hist.record(((clock::mono_ns() - t0) / 2).max(1));
        }
    }
    send(u64::MAX)?;
    let _ = child.wait();
    Ok((hist.value_at_quantile(0.5), hist.value_at_quantile(0.99)))
}

fn zenoh_throughput(messages: u64) -> Result<serde_json::Value> {
    let domain = ambit_runtime::launcher::fresh_domain();
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let mut ends = ZenohEnds::<Blob256>::open(&link_config::<Blob256>(
        BridgeMode::Peer,
        &domain,
        Some(&endpoint),
        None,
        "stream",
        "unused",
    ))?;
    let (mut child, mut lines) =
        spawn_zenoh_peer(PeerMode::Sink, 256, &domain, &endpoint, messages, false)?;
    // The sink answers its first sample on `unused` once it is connected.
    let ends_cell = std::cell::RefCell::new(&mut ends);
    if !wait_for(
        || ends_cell.borrow_mut().recv(),
        0,
        Duration::from_secs(10),
        || ends_cell.borrow_mut().send(0, 256),
    )? {
        let _ = child.kill();
        bail!("the Zenoh sink never answered on {endpoint}");
    }
    let t0 = Instant::now();
    for i in 1..=messages {
        ends.send(i, 256)?;
    }
    let send_s = t0.elapsed().as_secs_f64();
    ends.send(u64::MAX, 256)?;
    let line = lines
        .next()
        .ok_or_else(|| anyhow!("sink printed no result"))??;
    let _ = child.wait();
    ends.link.close();
    let v: serde_json::Value = serde_json::from_str(&line)?;
    Ok(json!({
        "sent": messages,
        "send_msgs_per_s": messages as f64 / send_s.max(1e-9),
        "received": v["received"],
        "msgs_per_s": v["msgs_per_s"],
    }))
}

pub fn run(a: BridgeArgs) -> Result<ExitCode> {
    let mut results = Vec::new();
    for payload in [256usize, 4096] {
        let rt = a.round_trips;
        let (peers, clients) = (Topology::Peers, Topology::ClientsOfRouter);
        let (z, c, l) = if payload == 256 {
            (
                zenoh_ping_pong::<Blob256>(payload, rt, peers)?,
                zenoh_ping_pong::<Blob256>(payload, rt, clients)?,
                local_ping_pong::<Blob256>(payload, rt)?,
            )
        } else {
            (
                zenoh_ping_pong::<Blob4K>(payload, rt, peers)?,
                zenoh_ping_pong::<Blob4K>(payload, rt, clients)?,
                local_ping_pong::<Blob4K>(payload, rt)?,
            )
        };
        if !a.json {
            eprintln!(
                "{payload} B: zenoh p50 {} ns p99 {} ns | via router p50 {} ns p99 {} ns | local p50 {} ns p99 {} ns",
                z.0, z.1, c.0, c.1, l.0, l.1
            );
        }
        results.push(json!({
            "payload_bytes": payload,
            "zenoh": {"p50_ns": z.0, "p99_ns": z.1},
            "zenoh_via_router": {"p50_ns": c.0, "p99_ns": c.1},
            "local": {"p50_ns": l.0, "p99_ns": l.1},
            "ratio_p50": z.0 as f64 / l.0.max(1) as f64,
        }));
    }
    let t = zenoh_throughput(a.messages)?;
    let report = json!({
        "results": results,
        "throughput_msgs_per_s": t["msgs_per_s"],
        "throughput": t,
        "latency": "one way = round trip / 2, cross-process, loopback; zenoh = bridge byte path (tag + TCP + handoff) between two peers; zenoh_via_router = both ends clients of a router (the zenoh crate's, in the bench process): two TCP hops",
        "round_trips": a.round_trips,
    });
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(ExitCode::SUCCESS)
}

fn peer_typed<T: Message + Blob>(a: &BridgePeerArgs) -> Result<()> {
    let (tx, rx) = match a.mode {
        PeerMode::Echo => ("pong", "ping"),
        PeerMode::Sink => ("unused", "stream"),
    };
    let mode = if a.client {
        BridgeMode::Client
    } else {
        BridgeMode::Peer
    };
    let mut ends = ZenohEnds::<T>::open(&link_config::<T>(
        mode,
        &a.domain,
        None,
        Some(&a.connect),
        tx,
        rx,
    ))?;
    println!("ready");
    let idle_limit = Duration::from_secs(10);
    let mut idle = Instant::now();
    let mut received = 0u64;
    let mut first: Option<Instant> = None;
    let mut last = Instant::now();
    loop {
        match ends.recv()? {
            Some(u64::MAX) => break,
            Some(v) => {
                idle = Instant::now();
                match a.mode {
                    PeerMode::Echo => ends.send(v, a.payload)?,
                    PeerMode::Sink if v == 0 => ends.send(0, a.payload)?,
                    PeerMode::Sink => {
                        received += 1;
                        first.get_or_insert(idle);
                        last = idle;
                    }
                }
            }
            None if idle.elapsed() > idle_limit => break,
            None if a.mode == PeerMode::Sink
                && received > 0
                && idle.elapsed() > Duration::from_secs(1) =>
            {
                break;
            }
            None => std::thread::yield_now(),
        }
    }
    if a.mode == PeerMode::Sink {
        let dt = first.map(|f| (last - f).as_secs_f64()).unwrap_or(0.0);
        let rate = received.saturating_sub(1) as f64 / dt.max(1e-9);
        println!("{}", json!({"received": received, "msgs_per_s": rate}));
    }
    ends.link.close();
    Ok(())
}

pub fn peer(a: BridgePeerArgs) -> Result<ExitCode> {
    match a.payload {
        0..=256 => peer_typed::<Blob256>(&a)?,
        _ => peer_typed::<Blob4K>(&a)?,
    }
    Ok(ExitCode::SUCCESS)
}
