//! `ambit replay FILE`: republishes a recording's topics on a live bus with their
//! recorded timing (scaled by `--speed`, or as fast as possible).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use ambit_runtime::bus::{TopicLimits, live_topics};
use ambit_runtime::replay::{load_tracks, read_topics};
use ambit_runtime::{Bus, Ports, clock, signals};
use anyhow::{Result, anyhow, bail};
use clap::Args;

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
    let raw = read_topics(&a.file, a.topics.as_deref()).map_err(|e| anyhow!(e))?;
    if raw.is_empty() {
        bail!("{} holds no messages", a.file.display());
    }
    let domain = pick_domain(a.domain)?;
    let bus =
        Bus::new(&domain, &format!("replay{}", std::process::id())).map_err(|e| anyhow!(e))?;
    let empty = BTreeMap::new();
    let limits = |_: &str| TopicLimits::default();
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
    for t in &tracks {
        eprintln!(
            "  {:<32} {:>8} of {:>8} samples",
            t.topic(),
            t.published(),
            t.len()
        );
    }
    Ok(ExitCode::SUCCESS)
}
