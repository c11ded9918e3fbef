//! `ambit bench bridge`: cross-process ping-pong through the Zenoh bridge's byte path on
//! loopback (C layout bytes + attachment, Zenoh TCP, lock-free handoff), against the
//! same payloads over the local iceoryx2 bus in the same run, and a one-way 256 B
//! stream's delivered rate over Zenoh. Latency is measured twice over Zenoh: peer to
//! peer, and client to client through a router (the `zenoh` crate's own, started in
//! this process: the topology of `mode = "client"` bridges).
//!
//! Here: the arguments, the Zenoh ends and the report; `bridge/measure.rs`: the
//! measurements; `bridge/peer.rs`: the peer process (`bench bridge-peer`).

use std::process::ExitCode;

use ambit_bridge::{BridgeConfig, BridgeMode, TopicSpec, ZenohLink, key_expr};
use ambit_schemas::wire::{as_bytes, from_bytes, layout_hash};
use ambit_schemas::{Blob, Blob4K, Blob256, Message};
use anyhow::Result;
use clap::{Args, ValueEnum};
use serde_json::json;

mod measure;
mod peer;

use measure::{Topology, local_ping_pong, zenoh_ping_pong, zenoh_throughput};
pub use peer::peer;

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
