//! `bench bridge-peer`: the other end of `bench bridge`, echoing pings or counting a stream.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use ambit_bridge::BridgeMode;
use ambit_schemas::{Blob, Blob4K, Blob256, Message};
use anyhow::Result;
use serde_json::json;

use super::{BridgePeerArgs, PeerMode, ZenohEnds, link_config};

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
