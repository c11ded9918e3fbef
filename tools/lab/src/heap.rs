//! `ambit-lab heap MANIFEST`: runs a graph with the trapping counting allocator and
//! checks that its steady state does not touch the heap.
//!
//! The run's first `--warmup` cycles are set-up (actors built, ports connected on first
//! use, first episode); the next `--cycles` are the window. Every process of the run
//! (child processes are this binary too, and get the window through
//! [`ambit_runtime::heap_probe::WINDOW_ENV`]) counts each actor's ticks and its
//! scheduler loop apart, and keeps a backtrace of the first heap operations in the
//! window. Prints a JSON report; exits 1, naming each actor and call site, when the
//! window saw any heap operation.

use std::process::ExitCode;

use ambit_runtime::heap_probe::{self, HeapCounts, HeapWindow};
use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{Actor, ActorError, ClockKind, Context, Manifest, Ports, Registry, RunReport};
use ambit_testkit::heap;
use anyhow::{Result, anyhow, bail};
use serde::Deserialize;
use serde_json::{Map, json};

/// Adds `heap.allocating` to `r` (child processes are this binary, so they know it too).
pub fn register(r: &mut Registry) {
    r.register::<AllocatingActor>();
}

/// Config of `heap.allocating`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AllocatingConfig {
    /// Allocates from this tick on.
    #[serde(default)]
    pub from_tick: u64,
}

/// `heap.allocating`: boxes a 64-byte buffer in every tick from `from_tick` on. The
/// negative control of the heap check: the check must name it and this call site.
pub struct AllocatingActor {
    from_tick: u64,
    sum: u64,
}

impl Actor for AllocatingActor {
    const KIND: &'static str = "heap.allocating";
    type Config = AllocatingConfig;
    fn new(c: AllocatingConfig, _: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            from_tick: c.from_tick,
            sum: 0,
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        if ctx.tick_index() >= self.from_tick {
            let b = std::hint::black_box(Box::new([ctx.tick_index() as u8; 64]));
            self.sum = self.sum.wrapping_add(u64::from(b[0]));
        }
        Ok(())
    }
}

/// Arguments of `ambit-lab heap`.
#[derive(Debug, clap::Args)]
pub struct HeapArgs {
    /// The manifest to run.
    pub manifest: std::path::PathBuf,
    /// Cycles before the window.
    #[arg(long, default_value_t = 500)]
    pub warmup: u64,
    /// Cycles in the window.
    #[arg(long, default_value_t = 10_000)]
    pub cycles: u64,
    /// Clock (default: the manifest's).
    #[arg(long, value_parser = ["sim", "real"])]
    pub clock: Option<String>,
    /// Seed (default: the manifest's).
    #[arg(long)]
    pub seed: Option<u64>,
}

fn counts(h: HeapCounts) -> serde_json::Value {
    json!({"allocations": h.allocations, "frees": h.frees})
}

/// What each actor and scheduler did in the window; the offenders by name.
fn window_map(r: &RunReport) -> Result<(Map<String, serde_json::Value>, Vec<String>)> {
    let mut actors = Map::new();
    let mut offenders = Vec::new();
    for a in &r.actors {
        let w = a.heap_window.ok_or_else(|| {
            anyhow!(
                "actor `{}` (process `{}`) did not reach the window: is the run shorter than \
                 --warmup + --cycles, or did its process fail?",
                a.name,
                a.process
            )
        })?;
        if w != HeapCounts::default() {
            offenders.push(format!(
                "actor `{}` (process `{}`): {} allocations, {} frees",
                a.name, a.process, w.allocations, w.frees
            ));
        }
        let total = a.heap.unwrap_or_default();
        actors.insert(
            a.name.clone(),
            json!({"process": a.process, "kind": a.kind, "ticks": a.ticks,
                   "window": counts(w), "warmup": counts(total - w)}),
        );
    }
    let s = r
        .scheduler_heap_window
        .ok_or_else(|| anyhow!("no scheduler reached the window"))?;
    if s != HeapCounts::default() {
        offenders.push(format!(
            "the scheduler loops (outside ticks): {} allocations, {} frees",
            s.allocations, s.frees
        ));
    }
    Ok((actors, offenders))
}

/// Episode restarts of a come-to-me run inside the window: episodes run back to back,
/// so each one's end is the next one's start.
fn episode_restarts(r: &RunReport, w: HeapWindow, cycle_ns: u64) -> Option<u64> {
    let log = r
        .results
        .get("come_to_me")?
        .get("episode_log")?
        .as_array()?;
    let (from, to) = (
        (w.warmup * cycle_ns) as f64 * 1e-9,
        ((w.warmup + w.cycles) * cycle_ns) as f64 * 1e-9,
    );
    let mut end = 0.0;
    let mut n = 0;
    for e in log {
        end += e.get("time_s")?.as_f64()?;
        if end >= from && end < to {
            n += 1;
        }
    }
    Some(n)
}

pub fn run(a: HeapArgs) -> Result<ExitCode> {
    let checked = Manifest::load(&a.manifest)
        .and_then(|m| m.check(&crate::registry()))
        .map_err(|d| anyhow!("{d}"))?;
    if a.cycles == 0 {
        bail!("--cycles must be at least 1");
    }
    let window = HeapWindow {
        warmup: a.warmup,
        cycles: a.cycles,
    };
    if !heap_probe::set_window(window) {
        bail!(
            "a heap window was set before ({:?}); unset {}",
            heap_probe::window(),
            heap_probe::WINDOW_ENV
        );
    }
    let cycle_ns = checked.manifest.runtime.cycle_ns;
    let opts = RunOptions {
        clock: a.clock.as_deref().map(|c| match c {
            "real" => ClockKind::Real,
            _ => ClockKind::Sim,
        }),
        duration_ns: Some((a.warmup + a.cycles + 1) * cycle_ns),
        seed: a.seed,
        ..Default::default()
    };
    let exe = std::env::current_exe()?;
    let report = launcher::run(&checked, &crate::registry(), &opts, &exe)?;
    if let Some(p) = report.processes.iter().find(|p| p.failure.is_some()) {
        bail!("the run failed in process {}: {:?}", p.name, p.failure);
    }
    let (actors, offenders) = window_map(&report)?;
    let sites = heap::sites();
    let out = json!({
        "manifest": a.manifest.display().to_string(),
        "clock": report.clock,
        "cycle_ns": cycle_ns,
        "window": window,
        "cycles_run": report.duration_ns / cycle_ns,
        "processes": report.processes.iter().map(|p| &p.name).collect::<Vec<_>>(),
        "actors": actors,
        "scheduler": {
            "window": report.scheduler_heap_window.map(counts),
            "warmup": report.scheduler_heap.zip(report.scheduler_heap_window).map(|(t, w)| counts(t - w)),
        },
        "offenders": offenders,
        "trapped_in_this_process": heap::trapped(),
        "episode_restarts_in_window": episode_restarts(&report, window, cycle_ns),
    });
    println!("{}", serde_json::to_string_pretty(&out)?);
    if offenders.is_empty() {
        return Ok(ExitCode::SUCCESS);
    }
    eprintln!(
        "heap operations in the steady state ({} cycles after a {}-cycle warm-up):",
        a.cycles, a.warmup
    );
    for o in &offenders {
        eprintln!("  {o}");
    }
    for s in sites {
        eprintln!("first site in the main process: {s}");
    }
    Ok(ExitCode::FAILURE)
}
