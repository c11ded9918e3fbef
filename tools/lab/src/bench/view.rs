//! `ambit-lab bench view`: what the live view (`ambit run --view`) costs the ticks,
//! with the baseline in the same run, measured as `bench record` measures recording.
//!
//! `--manifest` (the come-to-me graph by default) on the real clock (20 ms cycles),
//! in back-to-back pairs without and with the view (alternating which goes first), a client subscribed to every channel (so
//! every conversion and encoding the view can do is done: link transforms through the
//! kinematics, scenes, poses, JSON). Cycle compute is the sum over actors of the
//! median tick time times ticks per cycle (the scheduler's own histograms); the figure
//! is the median over repetitions of each back-to-back pair's ratio. The view runs in
//! its own thread: what it can cost a tick is contention (CPU, caches, the bus), which
//! is what this measures.

use std::net::TcpStream;
use std::process::ExitCode;
use std::thread::JoinHandle;

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{CheckedManifest, ClockKind, Manifest};
use anyhow::{Result, anyhow};
use clap::Args;
use serde_json::{Value, json};
use tungstenite::client::IntoClientRequest as _;
use tungstenite::{Message, WebSocket, stream::MaybeTlsStream};

use super::record::{paired, tick_compute};

#[derive(Args)]
pub struct ViewArgs {
    /// Back-to-back pairs (without, with the view).
    #[arg(long, default_value_t = 5)]
    pub repeat: u32,
    /// Real-clock duration of each run, s.
    #[arg(long, default_value_t = 10.0)]
    pub real_seconds: f64,
    /// The graph.
    #[arg(long, default_value = "manifests/come-to-me.toml")]
    pub manifest: std::path::PathBuf,
    /// Print only the JSON report.
    #[arg(long)]
    pub json: bool,
}

/// A Foxglove WebSocket client that subscribes to every channel (also those advertised
/// later) and counts the binary messages it gets until the server closes.
fn client(port: u16) -> Result<JoinHandle<u64>> {
    let mut req = format!("ws://127.0.0.1:{port}/").into_client_request()?;
    req.headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse()?);
    let (mut ws, _) = tungstenite::connect(req)?;
    Ok(std::thread::spawn(move || {
        let mut next = 1u64;
        let mut n = 0u64;
        while let Ok(m) = ws.read() {
            match m {
                Message::Binary(_) => n += 1,
                Message::Text(t) => subscribe_advertised(&mut ws, &t, &mut next),
                Message::Close(_) => break,
                _ => {}
            }
        }
        n
    }))
}

fn subscribe_advertised(ws: &mut WebSocket<MaybeTlsStream<TcpStream>>, text: &str, next: &mut u64) {
    let Ok(v) = serde_json::from_str::<Value>(text) else {
        return;
    };
    if v["op"] != "advertise" {
        return;
    }
    let subs: Vec<Value> = v["channels"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|c| {
            *next += 1;
            json!({"id": *next, "channelId": c["id"]})
        })
        .collect();
    let _ = ws.send(Message::text(
        json!({"op": "subscribe", "subscriptions": subs}).to_string(),
    ));
}

/// The view's counts of one run: samples shown, dropped, messages the client got, the
/// view thread's CPU time (ns).
type ViewCounts = (u64, u64, u64, u64);

/// The 1-minute load average (`/proc/loadavg`), if readable.
fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// One real-clock run: (cycle compute ns, the view's counts when it ran).
fn run_once(
    c: &CheckedManifest,
    duration_ns: u64,
    view: bool,
) -> Result<(f64, Option<ViewCounts>)> {
    let domain = launcher::fresh_domain();
    let v = if view {
        Some(ambit::cli::view::start(c, &domain, "127.0.0.1:0", None)?)
    } else {
        None
    };
    let cl = match &v {
        Some(v) => {
            let h = client(v.port())?;
            v.wait_for_subscribers(1);
            Some(h)
        }
        None => None,
    };
    let opts = RunOptions {
        clock: Some(ClockKind::Real),
        duration_ns: Some(duration_ns),
        domain: Some(domain),
        ..Default::default()
    };
    let report = launcher::run(c, &crate::registry(), &opts, &std::env::current_exe()?);
    let counts = v.map(|v| v.finish());
    let got = cl.and_then(|h| h.join().ok());
    let report = report?;
    Ok((
        tick_compute(&report),
        counts.map(|r| (r.shown, r.dropped, got.unwrap_or(0), r.cpu_ns)),
    ))
}

pub fn run(a: ViewArgs) -> Result<ExitCode> {
    let c = Manifest::load(&a.manifest)
        .and_then(|m| m.check(&crate::registry()))
        .map_err(|d| anyhow!("--manifest: {d}"))?;
    let ns = (a.real_seconds.max(1.0) * 1e9) as u64;
    let (mut with, mut without, mut counts) = (Vec::new(), Vec::new(), Vec::new());
    let mut load = Vec::new();
    load.extend(load_average());
    for i in 0..a.repeat.max(1) {
        // Each pair alternates which run goes first, so a drift in the machine's load
        // does not always fall on the same side.
        let with_first = i % 2 == 1;
        if !with_first {
            without.push(run_once(&c, ns, false)?.0);
        }
        let (w, k) = run_once(&c, ns, true)?;
        with.push(w);
        counts.extend(k);
        if with_first {
            without.push(run_once(&c, ns, false)?.0);
        }
        load.extend(load_average());
    }
    // The view thread's CPU, as a share of one core over the run.
    let mut cpu: Vec<f64> = counts
        .iter()
        .map(|k| k.3 as f64 / (a.real_seconds * 1e9) * 100.0)
        .collect();
    cpu.sort_by(f64::total_cmp);
    let view_cpu = cpu.get(cpu.len() / 2).copied().unwrap_or(0.0);
    let (w, wo, overhead) = paired(&with, &without);
    let report = json!({
        "graph": format!("{} ({} actors, real clock)", a.manifest.display(), c.manifest.actors.len()),
        "repeat": a.repeat.max(1),
        "overhead_percent": overhead,
        "cycle_ns_with": w.round(),
        "cycle_ns_without": wo.round(),
        "measure": "real clock, 20 ms cycles: sum over actors of p50 tick x ticks per cycle; overhead = median over repetitions of each back-to-back pair's ratio; with = a client subscribed to every channel",
        "seconds_per_run": a.real_seconds,
        "cycle_ns_with_runs": with,
        "cycle_ns_without_runs": without,
        "view_shown_dropped_client_messages_cpu_ns": counts,
        "view_thread_cpu_percent_of_a_core_median": view_cpu,
        "load_average_1min_before_and_after_each_pair": load,
    });
    if !a.json {
        eprintln!(
            "live view overhead on {}: {overhead:.1} % ({w:.0} ns/cycle with, {wo:.0} without); view thread {view_cpu:.1} % of a core; load average {load:?}",
            a.manifest.display()
        );
    }
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(ExitCode::SUCCESS)
}
