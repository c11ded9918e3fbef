//! `ambit bench record`: what recording costs, with the baseline in the same run.
//!
//! - Headline (`overhead_percent`): `--manifest` (the come-to-me graph by default) on
//!   the real clock (20 ms cycles), alternately with and without `--record`. Cycle
//!   compute is the sum over actors of the median tick time times ticks per cycle (the
//!   scheduler's own histograms: what the actors' ticks cost, tap copies included, and
//!   not the scheduler's sleeping or spinning to the next release). The figure is the
//!   median over repetitions of each back-to-back pair's ratio.
//! - `sim`: the pipeline demo on the sim clock (every actor on this thread). It outruns
//!   the writer by far, so the lossless sim recording makes ticks wait for the writer:
//!   the scheduler thread's CPU time (`/proc/thread-self/schedstat`, setup removed as a
//!   long run minus a short one) and wall time there are the cost of a complete sim
//!   recording, not of recording a live run.
//! - Then a 4 KiB stream is recorded to measure the writer's sustained throughput.

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{CheckedManifest, ClockKind, Manifest};
use anyhow::{Context as _, Result, anyhow};
use clap::Args;
use serde_json::json;

/// The representative graph: the pipeline demo (its clock is overridden to sim).
const PIPELINE: &str = include_str!("../../../../manifests/pipeline-demo.toml");

#[derive(Args)]
pub struct RecordArgs {
    /// Alternating with/without repetitions (the median of each is reported).
    #[arg(long, default_value_t = 7)]
    pub repeat: u32,
    /// Sim duration of a long run, s (cycles of 20 ms). Long enough that the cycles'
    /// CPU time dwarfs the variance of a run's setup, which the short run removes.
    #[arg(long, default_value_t = 300.0)]
    pub seconds: f64,
    /// Real-clock duration of each headline run, s.
    #[arg(long, default_value_t = 10.0)]
    pub real_seconds: f64,
    /// The graph of the headline (real-clock) runs.
    #[arg(long, default_value = "manifests/come-to-me.toml")]
    pub manifest: std::path::PathBuf,
    /// Print only the JSON report.
    #[arg(long)]
    pub json: bool,
}

/// One real-clock run: (cycle compute ns = sum over actors of p50 tick x ticks per
/// cycle, samples dropped from the recording).
fn real_cycle(c: &CheckedManifest, duration_ns: u64, record: Option<&Path>) -> Result<(f64, u64)> {
    if let Some(f) = record {
        let _ = std::fs::remove_file(f);
    }
    let opts = RunOptions {
        clock: Some(ClockKind::Real),
        duration_ns: Some(duration_ns),
        record: record.map(Path::to_path_buf),
        ..Default::default()
    };
    let report = launcher::run(c, &crate::registry(), &opts, &std::env::current_exe()?)?;
    Ok((
        tick_compute(&report),
        report.recording.map(|r| r.dropped).unwrap_or(0),
    ))
}

/// Sum over actors of the median tick time x ticks per cycle, ns.
pub(crate) fn tick_compute(report: &ambit_runtime::RunReport) -> f64 {
    let cycle_s = report.cycle_ns as f64 * 1e-9;
    report
        .actors
        .iter()
        .map(|a| a.tick_ns.p50 as f64 * a.rate_hz * cycle_s)
        .sum()
}

/// Median of each list and the median of the pairwise overhead, percent.
pub(crate) fn paired(with: &[f64], without: &[f64]) -> (f64, f64, f64) {
    let mut r: Vec<f64> = with
        .iter()
        .zip(without)
        .map(|(w, wo)| (w / wo - 1.0) * 100.0)
        .collect();
    (
        median(&mut with.to_vec()),
        median(&mut without.to_vec()),
        median(&mut r),
    )
}

fn checked(name: &str, text: &str) -> Result<CheckedManifest> {
    Manifest::parse(name, text)
        .and_then(|m| m.check(&crate::registry()))
        .map_err(|d| anyhow!("{d}"))
}

/// CPU time this thread has run, ns (the kernel's scheduler statistics).
fn thread_cpu_ns() -> Result<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat")
        .map_err(|e| anyhow!("cannot read /proc/thread-self/schedstat: {e} (Linux only)"))?;
    s.split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| anyhow!("unexpected /proc/thread-self/schedstat: {s:?}"))
}

/// (Wall ns, this thread's CPU ns) of one sim run, and the recording's dropped count.
/// Per sim run: wall ns, this thread's CPU ns, the actors' tick compute per cycle ns
/// ([`tick_compute`]), samples dropped from the recording.
type Timed = ((u64, u64), f64, u64);

fn timed(c: &CheckedManifest, duration_ns: u64, record: Option<&Path>) -> Result<Timed> {
    let opts = RunOptions {
        clock: Some(ClockKind::Sim),
        duration_ns: Some(duration_ns),
        record: record.map(Path::to_path_buf),
        ..Default::default()
    };
    let exe = std::env::current_exe()?;
    if let Some(f) = record {
        // Creating the file truncates the last run's: a cost of that run's size, not of
        // this one, so it is paid here, outside the timed part.
        let _ = std::fs::remove_file(f);
    }
    let (t0, cpu0) = (Instant::now(), thread_cpu_ns()?);
    let report = launcher::run(c, &crate::registry(), &opts, &exe)?;
    let cpu = thread_cpu_ns()? - cpu0;
    let wall = t0.elapsed().as_nanos() as u64;
    Ok((
        (wall, cpu),
        tick_compute(&report),
        report.recording.map(|r| r.dropped).unwrap_or(0),
    ))
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

pub fn run(a: RecordArgs) -> Result<ExitCode> {
    let dir = std::env::temp_dir().join(format!("ambit-bench-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    // On the real clock the `edge` group is a child process that reads the manifest
    // from its file: give it one.
    let manifest_file = dir.join("pipeline-demo.toml");
    std::fs::write(&manifest_file, PIPELINE)
        .with_context(|| format!("writing {}", manifest_file.display()))?;
    let pipeline = Manifest::load(&manifest_file)
        .and_then(|m| m.check(&crate::registry()))
        .map_err(|d| anyhow!("{d}"))?;
    let headline = Manifest::load(&a.manifest)
        .and_then(|m| m.check(&crate::registry()))
        .map_err(|d| anyhow!("--manifest: {d}"))?;
    let cycle_ns = pipeline.manifest.runtime.cycle_ns;
    let long_ns = (a.seconds.max(1.0) * 1e9) as u64;
    let short_ns = 5 * cycle_ns;
    let cycles = ((long_ns - short_ns) / cycle_ns) as f64;
    let file = dir.join("bench.mcap");
    let (mut real_with, mut real_without, mut real_dropped) = (Vec::new(), Vec::new(), 0);
    let real_ns = (a.real_seconds.max(1.0) * 1e9) as u64;
    for _ in 0..a.repeat.max(1) {
        real_without.push(real_cycle(&headline, real_ns, None)?.0);
        let (c, d) = real_cycle(&headline, real_ns, Some(&file))?;
        real_with.push(c);
        real_dropped += d;
    }
    let (rw, rwo, real_overhead) = paired(&real_with, &real_without);
    let (mut without, mut with) = (Vec::new(), Vec::new());
    let (mut wall_without, mut wall_with) = (Vec::new(), Vec::new());
    let (mut tick_without, mut tick_with) = (Vec::new(), Vec::new());
    let per_cycle = |l: u64, s: u64| l.saturating_sub(s) as f64 / cycles;
    let mut dropped = 0;
    for _ in 0..a.repeat.max(1) {
        let ((lw, lc), t, _) = timed(&pipeline, long_ns, None)?;
        let ((sw, sc), _, _) = timed(&pipeline, short_ns, None)?;
        without.push(per_cycle(lc, sc));
        wall_without.push(per_cycle(lw, sw));
        tick_without.push(t);
        let ((lw, lc), t, d) = timed(&pipeline, long_ns, Some(&file))?;
        let ((sw, sc), _, _) = timed(&pipeline, short_ns, Some(&file))?;
        with.push(per_cycle(lc, sc));
        wall_with.push(per_cycle(lw, sw));
        tick_with.push(t);
        dropped += d;
    }
    let (cw, cwo, sim_overhead) = paired(&with, &without);
    let (tw, two, tick_overhead) = paired(&tick_with, &tick_without);
    let (ww, wwo, wall_overhead) = paired(&wall_with, &wall_without);
    // Throughput: 4 KiB samples at 1 kHz for 4 s of sim time (4000 samples, within the
    // recording queue, so none is dropped); wall time includes draining the queue.
    let stream = checked(
        "record-stream.toml",
        "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\n[[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 1000\npublish = { out = \"big\" }\nconfig = { payload_bytes = 4096 }\n",
    )?;
    let ((wall, _), _, stream_dropped) = timed(&stream, 4_000_000_000, Some(&file))?;
    let bytes = std::fs::metadata(&file)?.len();
    let _ = std::fs::remove_dir_all(&dir);
    let report = json!({
        "graph": format!(
            "{} ({} actors, {} processes, real clock)",
            a.manifest.display(),
            headline.manifest.actors.len(),
            headline.manifest.processes().len()
        ),
        "sim_graph": "manifests/pipeline-demo.toml (sim clock)",
        "repeat": a.repeat.max(1),
        "overhead_percent": real_overhead,
        "cycle_ns_with": rw.round(),
        "cycle_ns_without": rwo.round(),
        "dropped": real_dropped,
        "measure": "real clock, 20 ms cycles: sum over actors of p50 tick x ticks per cycle; overhead = median over repetitions of each back-to-back pair's ratio",
        "real": {"seconds_per_run": a.real_seconds, "cycle_ns_with_runs": real_with, "cycle_ns_without_runs": real_without},
        "sim": {
            "cycles_per_run": cycles,
            "tick_cycle_ns_with": tw.round(),
            "tick_cycle_ns_without": two.round(),
            "tick_overhead_percent": tick_overhead,
            "tick_note": "sum over actors of p50 tick x ticks per cycle on the sim clock (hot caches); a tick that waits for the writer is in the tail, not the median",
            "cpu_cycle_ns_with": cw.round(),
            "cpu_cycle_ns_without": cwo.round(),
            "cpu_overhead_percent": sim_overhead,
            "cpu_cycle_ns_with_runs": with,
            "cpu_cycle_ns_without_runs": without,
            "wall_cycle_ns_with": ww.round(),
            "wall_cycle_ns_without": wwo.round(),
            "wall_overhead_percent": wall_overhead,
            "dropped": dropped,
            "note": "the sim clock outruns the writer (JSON serialisation), and a sim recording is lossless, so ticks wait for the writer: this is the cost of a complete sim recording, not of recording a live run",
        },
        "throughput_mb_per_s": bytes as f64 / 1e6 / (wall as f64 * 1e-9),
        "throughput_bytes": bytes,
        "throughput_dropped": stream_dropped,
    });
    if !a.json {
        eprintln!(
            "recording overhead on the pipeline demo: {:.1} % ({:.0} ns/cycle with, {:.0} without); writer {:.1} MB/s",
            report["overhead_percent"].as_f64().unwrap_or(f64::NAN),
            rw,
            rwo,
            report["throughput_mb_per_s"].as_f64().unwrap_or(f64::NAN)
        );
    }
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(ExitCode::SUCCESS)
}
