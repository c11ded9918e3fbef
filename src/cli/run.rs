//! `ambit run`, `ambit check`, `ambit kinds` and the hidden child entry point.

use std::path::PathBuf;
use std::process::ExitCode;

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::manifest::parse_duration;
use ambit_runtime::replay::{TimeBase, replace_with_replay};
use ambit_runtime::scheduler::GroupOptions;
use ambit_runtime::{CheckedManifest, ClockKind, Registry};
use anyhow::{Context as _, Result, anyhow};
use clap::{Args, ValueEnum};

/// Clock choice on the command line.
#[derive(Clone, Copy, ValueEnum)]
pub enum ClockArg {
    /// CLOCK_MONOTONIC, absolute deadlines.
    Real,
    /// Simulated, as fast as the CPU allows.
    Sim,
}

impl From<ClockArg> for ClockKind {
    fn from(c: ClockArg) -> Self {
        match c {
            ClockArg::Real => ClockKind::Real,
            ClockArg::Sim => ClockKind::Sim,
        }
    }
}

#[derive(Args)]
pub struct RunArgs {
    /// Manifest file (TOML).
    pub manifest: PathBuf,
    /// Run length on the run's clock ("10s", "500ms"), overriding [runtime] duration.
    #[arg(long)]
    pub duration: Option<String>,
    /// Clock, overriding [runtime] clock.
    #[arg(long, value_enum)]
    pub clock: Option<ClockArg>,
    /// Seed, overriding [runtime] seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Bus domain (default: a fresh one per run, printed at start).
    #[arg(long)]
    pub domain: Option<String>,
    /// Write the JSON run report here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Record every published sample to this MCAP file (JSON encoding, JSON Schemas).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// With --record: only these topics (comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub record_topics: Option<Vec<String>>,
    /// Replay this MCAP recording in place of the actors named by --replace.
    #[arg(long, requires = "replace")]
    pub replay: Option<PathBuf>,
    /// With --replay: actors (comma-separated) whose published topics come from the
    /// recording instead (a `core.replay` actor takes their place).
    #[arg(long, value_delimiter = ',', requires = "replay")]
    pub replace: Option<Vec<String>>,
    /// Resume learning after a crash: every `learning.fql` actor must have a
    /// `checkpoint` that exists and verifies (checksum), or the run does not start.
    #[arg(long)]
    pub resume: bool,
    /// Serve a live view of the run (Foxglove WebSocket protocol) on ADDR
    /// (default 127.0.0.1:8765; docs/live-view.md).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = ambit_view::DEFAULT_ADDR)]
    pub view: Option<String>,
    /// With --view: start the run once N clients have subscribed to a channel.
    #[arg(long, value_name = "N", requires = "view")]
    pub view_wait: Option<usize>,
}

#[derive(Args)]
pub struct CheckArgs {
    /// Manifest file (TOML).
    pub manifest: PathBuf,
}

#[derive(Args)]
pub struct ChildArgs {
    manifest: PathBuf,
    #[arg(long)]
    process: String,
    #[arg(long)]
    domain: String,
    #[arg(long)]
    seed: u64,
    #[arg(long)]
    start_ns: u64,
    #[arg(long)]
    duration_ns: Option<u64>,
    #[arg(long)]
    report_out: PathBuf,
    #[arg(long)]
    record: Option<PathBuf>,
    #[arg(long, value_delimiter = ',')]
    record_topics: Option<Vec<String>>,
    #[arg(long)]
    replay: Option<PathBuf>,
    #[arg(long, value_delimiter = ',')]
    replace: Option<Vec<String>>,
}

/// Applies `--replay FILE --replace A,B` to a checked manifest.
fn with_replay(
    checked: CheckedManifest,
    replay: Option<&(PathBuf, Vec<String>)>,
    clock: ClockKind,
) -> Result<CheckedManifest> {
    let Some((file, actors)) = replay else {
        return Ok(checked);
    };
    // Sim runs start at 0 ns like the recorded one; a real run shifts the recording to its start.
    let time = match clock {
        ClockKind::Sim => TimeBase::Log,
        ClockKind::Real => TimeBase::Start,
    };
    replace_with_replay(&checked, crate::active_registry(), file, actors, time)
        .map_err(|e| anyhow!(e))
}

/// `--resume`: verifies every learner's checkpoint before anything runs (the learners
/// load them in `start`); a missing, truncated or corrupt one is refused naming the file.
fn check_resume(checked: &CheckedManifest) -> Result<()> {
    use ambit_learn::persist::load_checkpoint;
    let learners: Vec<_> = checked
        .manifest
        .actors
        .iter()
        .filter(|a| a.kind == "learning.fql")
        .collect();
    if learners.is_empty() {
        return Err(anyhow!(
            "--resume: the manifest has no learning.fql actor to resume; run without --resume"
        ));
    }
    for a in learners {
        let Some(file) = a.config.get("checkpoint").and_then(|v| v.as_str()) else {
            return Err(anyhow!(
                "--resume: learner `{}` has no checkpoint; add config.checkpoint = \"learner.ckpt\" \
                 (and checkpoint_every = 1 to lose at most one episode in a crash)",
                a.name
            ));
        };
        // As the learner resolves it: relative to the manifest's base directory.
        let path = &checked.manifest.base_dir().join(file);
        if !path.exists() {
            return Err(anyhow!(
                "--resume: learner `{}`: checkpoint {} does not exist; run without --resume to start fresh",
                a.name,
                path.display()
            ));
        }
        let c =
            load_checkpoint(path).map_err(|e| anyhow!("--resume: learner `{}`: {e}", a.name))?;
        eprintln!(
            "resuming learner `{}` from {} after {} episodes",
            a.name,
            path.display(),
            c.episodes
        );
    }
    Ok(())
}

/// Loads and fully checks a manifest, every problem in one pass; diagnostics go to stderr.
fn load(path: &std::path::Path) -> std::result::Result<CheckedManifest, String> {
    CheckedManifest::load(path, crate::active_registry()).map_err(|d| {
        let n = d.0.len();
        let s = if n == 1 { "" } else { "s" };
        format!("{d}\nerror: {}: {n} problem{s} found", path.display())
    })
}

pub fn check(a: CheckArgs) -> Result<ExitCode> {
    match load(&a.manifest) {
        Ok(c) => {
            let m = &c.manifest;
            println!(
                "{}: ok ({} actors in {} processes, {} topics, cycle {} ns)",
                a.manifest.display(),
                m.actors.len(),
                m.processes().len(),
                c.topic_types().len(),
                m.runtime.cycle_ns
            );
            Ok(ExitCode::SUCCESS)
        }
        Err(d) => {
            eprintln!("{d}");
            Ok(ExitCode::from(2))
        }
    }
}

pub fn kinds() -> Result<ExitCode> {
    for k in crate::active_registry().kinds() {
        println!("{k}");
    }
    // Not a registered kind: the runtime runs a Python class for it (docs/python-actors.md).
    println!("{}", ambit_runtime::manifest::PYTHON_KIND);
    Ok(ExitCode::SUCCESS)
}

pub fn run(a: RunArgs) -> Result<ExitCode> {
    let checked = match load(&a.manifest) {
        Ok(c) => c,
        Err(d) => {
            eprintln!("{d}");
            return Ok(ExitCode::from(2));
        }
    };
    let duration_ns = a
        .duration
        .as_deref()
        .map(parse_duration)
        .transpose()
        .map_err(|e| anyhow!("--duration: {e} (write e.g. 10s or 500ms)"))?;
    if a.resume {
        check_resume(&checked)?;
    }
    let replay = a.replay.zip(a.replace);
    let clock = a.clock.map(Into::into);
    let run_clock = clock.unwrap_or(checked.manifest.runtime.clock);
    let checked = with_replay(checked, replay.as_ref(), run_clock)?;
    // A task that publishes episode outcomes gets a progress bar, read off the bus.
    let episodes = super::progress::episode_topic(&checked);
    let domain = match (episodes.is_some() || a.view.is_some(), a.domain) {
        (true, None) => Some(launcher::fresh_domain()),
        (_, d) => d,
    };
    let view = match (&a.view, &domain) {
        (Some(addr), Some(d)) => Some(super::view::start(&checked, d, addr, a.view_wait)?),
        _ => None,
    };
    let record_file = a.record.clone();
    let opts = RunOptions {
        clock,
        duration_ns,
        seed: a.seed,
        domain: domain.clone(),
        record: a.record,
        record_topics: a.record_topics,
        replay,
    };
    let exe =
        std::env::current_exe().context("cannot find the ambit binary to start child processes")?;
    let wall = std::time::Instant::now();
    let watch = episodes
        .zip(domain)
        .map(|(_, domain)| super::progress::EpisodeWatch::start(domain));
    let report = launcher::run(&checked, crate::active_registry(), &opts, &exe);
    if let Some(w) = watch {
        w.finish();
    }
    let view = view.map(ambit_view::View::finish);
    let report = report?;
    let wall_s = wall.elapsed().as_secs_f64();
    eprintln!(
        "run finished: {} actors, {:.3} s on the {} clock in {:.3} s wall",
        report.actors.len(),
        report.duration_ns as f64 * 1e-9,
        report.clock,
        wall_s
    );
    for act in &report.actors {
        eprintln!(
            "  {:<16} {:<22} ticks {:>7}  misses {:>4}  tick p50 {:>8} ns  jitter p99 {:>8} ns",
            act.name,
            act.kind,
            act.ticks,
            act.deadline_misses,
            act.tick_ns.p50,
            act.start_jitter_ns.p99
        );
    }
    for (name, r) in &report.results {
        if let Some(line) = scalar_summary(r) {
            eprintln!("results.{name}: {line}");
        }
    }
    if let Some(rec) = &report.recording {
        eprintln!(
            "recorded {} messages to {} ({} dropped from the recording)",
            rec.messages, rec.file, rec.dropped
        );
    }
    if let Some(v) = &view {
        eprintln!("{}", super::view::summary(v));
    }
    let well_known = match &record_file {
        Some(file) => Some(super::view::add_well_known(&checked, file)?),
        None => None,
    };
    if let Some(path) = a.report {
        let mut json = serde_json::to_value(&report)?;
        if let Some(o) = json.as_object_mut() {
            if let Some(v) = &view {
                o.insert("view".into(), serde_json::to_value(v)?);
            }
            if let Some(w) = &well_known {
                o.insert("recording_well_known".into(), serde_json::to_value(w)?);
            }
        }
        let json = serde_json::to_string_pretty(&json)?;
        std::fs::write(&path, json)
            .with_context(|| format!("cannot write the report to {}", path.display()))?;
    }
    let failed = report.processes.iter().any(|p| p.failure.is_some());
    Ok(if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}

/// The top-level numbers, strings and booleans of one actor's `results` entry on one
/// line (`k=v, ...`); nested tables and lists are in the `--report` file only.
fn scalar_summary(r: &serde_json::Value) -> Option<String> {
    use serde_json::Value;
    let parts: Vec<String> = r
        .as_object()?
        .iter()
        .filter_map(|(k, v)| match v {
            Value::Number(n) if n.is_f64() => Some(format!("{k}={:.4}", n.as_f64()?)),
            Value::Number(n) => Some(format!("{k}={n}")),
            Value::Bool(b) => Some(format!("{k}={b}")),
            Value::String(t) => Some(format!("{k}={t}")),
            Value::Null => Some(format!("{k}=null")),
            _ => None,
        })
        .collect();
    (!parts.is_empty()).then(|| parts.join(", "))
}

/// One process group of a run, with the kinds of the binary that started it.
pub fn child(a: ChildArgs, registry: &Registry) -> Result<ExitCode> {
    let checked = CheckedManifest::load(&a.manifest, registry).map_err(|d| anyhow!("{d}"))?;
    let checked = with_replay(checked, a.replay.zip(a.replace).as_ref(), ClockKind::Real)?;
    let opts = GroupOptions {
        clock: ClockKind::Real,
        duration_ns: a.duration_ns,
        seed: a.seed,
        domain: a.domain,
        who: a.process.clone(),
        start_ns: a.start_ns,
        stop: Default::default(),
        safe_mode: Default::default(),
        record: None,
    };
    launcher::run_child(
        &checked,
        registry,
        &a.process,
        opts,
        &a.report_out,
        a.record.as_deref().map(|p| (p, a.record_topics.clone())),
    )?;
    Ok(ExitCode::SUCCESS)
}
