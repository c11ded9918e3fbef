//! `ambit bench record`: what recording costs. The pipeline-demo graph runs on the sim
//! clock (every actor on the calling thread) with and without `--record`, alternating in
//! one process. Cycle compute is the scheduler thread's CPU time per cycle (from
//! `/proc/thread-self/schedstat`, ns), with the setup removed (a long run minus a short
//! one): it is what recording adds to the actors' ticks (the tap copies), not the writer
//! thread's own work, which runs on another core (its wall-clock effect on a sim run is
//! reported beside it). Then a 4 KiB stream is recorded to measure the writer's
//! sustained throughput.

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{CheckedManifest, ClockKind, Manifest};
use anyhow::{Result, anyhow};
use clap::Args;
use serde_json::json;

/// The representative graph: the pipeline demo (its clock is overridden to sim).
const PIPELINE: &str = include_str!("../../manifests/pipeline-demo.toml");

#[derive(Args)]
pub struct RecordArgs {
    /// Alternating with/without repetitions (the median of each is reported).
    #[arg(long, default_value_t = 7)]
    pub repeat: u32,
    /// Sim duration of a long run, s (cycles of 20 ms). Long enough that the cycles'
    /// CPU time dwarfs the variance of a run's setup, which the short run removes.
    #[arg(long, default_value_t = 300.0)]
    pub seconds: f64,
    /// Print only the JSON report.
    #[arg(long)]
    pub json: bool,
}

fn checked(name: &str, text: &str) -> Result<CheckedManifest> {
    Manifest::parse(name, text)
        .and_then(|m| m.check(&ambit_actors::registry()))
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
fn timed(
    c: &CheckedManifest,
    duration_ns: u64,
    record: Option<&Path>,
) -> Result<((u64, u64), u64)> {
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
    let report = launcher::run(c, &ambit_actors::registry(), &opts, &exe)?;
    let cpu = thread_cpu_ns()? - cpu0;
    let wall = t0.elapsed().as_nanos() as u64;
    Ok((
        (wall, cpu),
        report.recording.map(|r| r.dropped).unwrap_or(0),
    ))
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

pub fn run(a: RecordArgs) -> Result<ExitCode> {
    let pipeline = checked("pipeline-demo.toml", PIPELINE)?;
    let cycle_ns = pipeline.manifest.runtime.cycle_ns;
    let long_ns = (a.seconds.max(1.0) * 1e9) as u64;
    let short_ns = 5 * cycle_ns;
    let cycles = ((long_ns - short_ns) / cycle_ns) as f64;
    let dir = std::env::temp_dir().join(format!("ambit-bench-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let file = dir.join("bench.mcap");
    let (mut without, mut with) = (Vec::new(), Vec::new());
    let (mut wall_without, mut wall_with) = (Vec::new(), Vec::new());
    let per_cycle = |l: u64, s: u64| l.saturating_sub(s) as f64 / cycles;
    let mut dropped = 0;
    for _ in 0..a.repeat.max(1) {
        let ((lw, lc), _) = timed(&pipeline, long_ns, None)?;
        let ((sw, sc), _) = timed(&pipeline, short_ns, None)?;
        without.push(per_cycle(lc, sc));
        wall_without.push(per_cycle(lw, sw));
        let ((lw, lc), d) = timed(&pipeline, long_ns, Some(&file))?;
        let ((sw, sc), _) = timed(&pipeline, short_ns, Some(&file))?;
        with.push(per_cycle(lc, sc));
        wall_with.push(per_cycle(lw, sw));
        dropped += d;
    }
    // Each repetition's with/without pair ran back to back: their ratio cancels the
    // machine's slow drifts, and the median of the ratios is the figure to quote.
    let mut paired: Vec<f64> = with
        .iter()
        .zip(&without)
        .map(|(w, wo)| (w / wo - 1.0) * 100.0)
        .collect();
    let runs = json!({"with": with.clone(), "without": without.clone(), "overhead_percent": paired.clone()});
    let paired_median = median(&mut paired);
    let (cw, cwo) = (median(&mut with), median(&mut without));
    let (ww, wwo) = (median(&mut wall_with), median(&mut wall_without));
    // Throughput: 4 KiB samples at 1 kHz for 4 s of sim time (4000 samples, within the
    // recording queue, so none is dropped); wall time includes draining the queue.
    let stream = checked(
        "record-stream.toml",
        "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\n[[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 1000\npublish = { out = \"big\" }\nconfig = { payload_bytes = 4096 }\n",
    )?;
    let ((wall, _), stream_dropped) = timed(&stream, 4_000_000_000, Some(&file))?;
    let bytes = std::fs::metadata(&file)?.len();
    let _ = std::fs::remove_dir_all(&dir);
    let report = json!({
        "graph": "manifests/pipeline-demo.toml (sim clock, 7 actors)",
        "cycles_per_run": cycles,
        "repeat": a.repeat.max(1),
        "cycle_ns_without": cwo.round(),
        "cycle_ns_with": cw.round(),
        "overhead_percent": (cw / cwo - 1.0) * 100.0,
        "overhead_percent_paired_median": paired_median,
        "cycle_ns_runs": runs,
        "dropped": dropped,
        "wall_cycle_ns_without": wwo.round(),
        "wall_cycle_ns_with": ww.round(),
        "wall_overhead_percent": (ww / wwo - 1.0) * 100.0,
        "wall_note": "wall time of a sim run includes the writer draining its queue at stop; a sim run outpaces the writer, so dropped counts samples a real-time run would keep",
        "throughput_mb_per_s": bytes as f64 / 1e6 / (wall as f64 * 1e-9),
        "throughput_bytes": bytes,
        "throughput_dropped": stream_dropped,
    });
    if !a.json {
        eprintln!(
            "recording overhead on the pipeline demo: {:.1} % ({:.0} ns/cycle with, {:.0} without); writer {:.1} MB/s",
            report["overhead_percent"].as_f64().unwrap_or(f64::NAN),
            cw,
            cwo,
            report["throughput_mb_per_s"].as_f64().unwrap_or(f64::NAN)
        );
    }
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(ExitCode::SUCCESS)
}
