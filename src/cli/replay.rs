//! `ambit replay FILE`: republishes a recording's topics on a live bus with their
//! recorded timing (scaled by `--speed`, or as fast as possible); with `--view
//! [ADDR]` it serves the recording to the live view (Foxglove WebSocket protocol)
//! instead, no bus needed (`ambit_view::serve`).
//!
//! Topic limits: a live topic is joined with the limits its run gave it; a topic not
//! live yet is created with the `[[topic]]` limits of `--manifest` (the run that will
//! read it), or the defaults.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use ambit_runtime::bus::{TopicLimits, live_topics};
use ambit_runtime::replay::{live_limits, load_tracks, read_topics};
use ambit_runtime::{Bus, Manifest, Ports, clock, signals};
use anyhow::{Result, anyhow, bail};
use clap::Args;
use serde_json::json;

#[derive(Args)]
pub struct ReplayArgs {
    /// The MCAP recording.
    pub file: PathBuf,
    /// Only these topics (comma-separated; default: every recorded topic).
    #[arg(long, value_delimiter = ',')]
    pub topics: Option<Vec<String>>,
    /// Time scale: 2 plays twice as fast, 0.5 at half speed.
    #[arg(long, default_value_t = 1.0, conflicts_with = "as_fast_as_possible")]
    pub speed: f64,
    /// Publish every sample without waiting.
    #[arg(long)]
    pub as_fast_as_possible: bool,
    /// Bus domain (default: the only live Ambit domain).
    #[arg(long)]
    pub domain: Option<String>,
    /// The manifest of the run replayed into: its `[[topic]]` limits apply to topics
    /// that are not live yet.
    #[arg(long)]
    pub manifest: Option<PathBuf>,
    /// Write a JSON summary here: per topic published/recorded, the recording's span
    /// and the replay's wall time (ns).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Serve the recording to the live view on ADDR (Foxglove WebSocket protocol,
    /// default 127.0.0.1:8765) instead of publishing it on a bus (docs/live-view.md).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = ambit_view::DEFAULT_ADDR, conflicts_with_all = ["domain", "topics"])]
    pub view: Option<String>,
    /// With --view: start once N clients have subscribed to a channel.
    #[arg(long, value_name = "N", requires = "view")]
    pub view_wait: Option<usize>,
}

/// `--view`: the recording served to the live view at its recorded timing.
fn serve(a: &ReplayArgs, addr: &str) -> Result<ExitCode> {
    let plan = match &a.manifest {
        Some(p) => {
            let c = ambit_runtime::CheckedManifest::load(p, crate::active_registry())
                .map_err(|d| anyhow!("--manifest {}: {d}", p.display()))?;
            ambit_view::ViewPlan::of(&c)
        }
        None => ambit_view::ViewPlan::default(),
    };
    let opts = ambit_view::serve::ServeOptions {
        speed: (!a.as_fast_as_possible).then_some(a.speed),
        wait: a.view_wait,
        plan,
    };
    signals::install();
    let host = addr.rsplit_once(':').map_or(addr, |(h, _)| h).to_string();
    let started = |port: u16| {
        eprintln!(
            "replay: serving {} to the live view on ws://{host}:{port} (open it in Foxglove or Lichtblick: docs/live-view.md)",
            a.file.display()
        );
        if let Some(n) = a.view_wait {
            eprintln!("replay: waiting for {n} client(s) to subscribe");
        }
    };
    let r = ambit_view::serve::serve_recording(
        &a.file,
        addr,
        &opts,
        &signals::stop_requested,
        &started,
    )
    .map_err(|e| anyhow!(e))?;
    for (topic, n) in &r.channels {
        eprintln!("  {topic:<32} {n:>8} messages");
    }
    eprintln!(
        "replay: {} channels served to {} client(s) in {:.3} s{}",
        r.channels.len(),
        r.clients,
        r.wall_ns as f64 * 1e-9,
        if r.derived {
            " (well-known channels derived: the file had none)"
        } else {
            ""
        }
    );
    if let Some(path) = &a.report {
        std::fs::write(path, serde_json::to_vec_pretty(&r)?)
            .map_err(|e| anyhow!("cannot write {}: {e}", path.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}

fn pick_domain(given: Option<String>) -> Result<String> {
    if let Some(d) = given {
        return Ok(d);
    }
    let mut domains: Vec<String> = live_topics(None)
        .map_err(|e| anyhow!(e))?
        .into_iter()
        .map(|t| t.domain)
        .collect();
    domains.dedup();
    match domains.len() {
        1 => Ok(domains.remove(0)),
        0 => bail!("no live Ambit domain to replay into (hint: pass --domain D)"),
        _ => bail!(
            "several live domains: {} (hint: pass --domain)",
            domains.join(", ")
        ),
    }
}

pub fn run(a: ReplayArgs) -> Result<ExitCode> {
    if !(a.speed.is_finite() && a.speed > 0.0) {
        bail!("--speed {} must be a positive number", a.speed);
    }
    if let Some(addr) = a.view.clone() {
        return serve(&a, &addr);
    }
    let raw = read_topics(&a.file, a.topics.as_deref()).map_err(|e| anyhow!(e))?;
    if raw.is_empty() {
        bail!("{} holds no messages", a.file.display());
    }
    let domain = pick_domain(a.domain)?;
    let bus =
        Bus::new(&domain, &format!("replay{}", std::process::id())).map_err(|e| anyhow!(e))?;
    let declared = match &a.manifest {
        Some(p) => Some(Manifest::load(p).map_err(|d| anyhow!("{d}"))?),
        None => None,
    };
    let live = live_limits(&domain).map_err(|e| anyhow!(e))?;
    let limits = |t: &str| match (live.get(t), &declared) {
        (Some(l), _) => *l,
        (None, Some(m)) => m.limits(t),
        (None, None) => TopicLimits::default(),
    };
    let empty = BTreeMap::new();
    let now = std::rc::Rc::new(std::cell::Cell::new(0u64));
    let mut ports = Ports::standalone(Some(&bus), &empty, &empty, &limits, now.clone());
    let mut tracks = load_tracks(&raw, &mut ports).map_err(|e| anyhow!("{e}"))?;
    let first = tracks
        .iter()
        .filter_map(|t| t.next_log_ns())
        .min()
        .unwrap_or(0);
    signals::install();
    eprintln!(
        "replaying {} topics of {} into domain `{domain}`",
        tracks.len(),
        a.file.display()
    );
    let t0 = clock::mono_ns();
    // The track whose next sample is due first (ties: topic order).
    let next = |tracks: &[Box<dyn ambit_runtime::replay::Track>]| {
        tracks
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.next_log_ns().map(|l| (i, l)))
            .min_by_key(|&(_, l)| l)
    };
    while let Some((i, log)) = next(&tracks) {
        if signals::stop_requested() {
            break;
        }
        if !a.as_fast_as_possible {
            let due = t0 + ((log - first) as f64 / a.speed) as u64;
            clock::sleep_until(due, 0);
        }
        let stamp = clock::mono_ns();
        now.set(stamp);
        tracks[i].publish_next(stamp)?;
    }
    let wall_ns = clock::mono_ns() - t0;
    let last = raw
        .values()
        .filter_map(|(_, s)| s.last().map(|(t, _)| *t))
        .max()
        .unwrap_or(first);
    let mut topics = serde_json::Map::new();
    for t in &tracks {
        eprintln!(
            "  {:<32} {:>8} of {:>8} samples",
            t.topic(),
            t.published(),
            t.len()
        );
        topics.insert(
            t.topic().to_string(),
            json!({"published": t.published(), "recorded": t.len()}),
        );
    }
    if let Some(path) = &a.report {
        let report = json!({
            "file": a.file.display().to_string(),
            "domain": domain,
            "speed": if a.as_fast_as_possible { None } else { Some(a.speed) },
            "recorded_span_ns": last - first,
            "wall_ns": wall_ns,
            "topics": topics,
        });
        std::fs::write(path, serde_json::to_vec_pretty(&report)?)
            .map_err(|e| anyhow!("cannot write {}: {e}", path.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}
