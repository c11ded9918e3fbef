//! `ambit bench pipeline`: the compute of one full 20 ms control cycle of the come-to-me
//! graph (every actor's tick of that cycle, summed) over many cycles, each actor's tick
//! time, the heap operations of each actor and of the scheduler per cycle (through
//! `ambit_runtime::heap_probe` and this binary's counting allocator), and the sim clock's
//! speed over real time.
//!
//! The runtime already times every tick (`ActorReport::tick_ns`, the per-actor
//! quantiles) and wraps each in a `tick` tracing span, but it keeps no per-cycle sum.
//! This bench listens to those spans on its own thread (a scoped tracing subscriber)
//! and groups them into cycles by the run's own release table, so it adds no timing
//! code to the runtime. The speed-up comes from a second, unobserved run: simulated s
//! over wall s (`sim_speedup`) and over the run thread's CPU s (`sim_speedup_cpu`,
//! what an idle core gives; the two differ on a shared machine).

use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use ambit_runtime::clock::thread_cpu_ns;
use ambit_runtime::heap_probe::HeapCounts;
use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::metrics::{Quantiles, ns_histogram};
use ambit_runtime::scheduler::build_table;
use ambit_runtime::{CheckedManifest, ClockKind, Manifest, RunReport};
use anyhow::{Result, anyhow, bail};
use clap::Args;
use serde_json::{Map, json};
use tracing::span::{Attributes, Id};
use tracing_subscriber::layer::{Context, Layer, SubscriberExt as _};
use tracing_subscriber::registry::LookupSpan;

#[derive(Args)]
pub struct PipelineArgs {
    /// The graph to measure.
    #[arg(long, default_value = "manifests/come-to-me.toml")]
    pub manifest: std::path::PathBuf,
    /// Control cycles to run (on the sim clock) in each of the two runs.
    #[arg(long, default_value_t = 3000)]
    pub cycles: u64,
    /// First cycles left out of the cycle statistics (actor setup, caches).
    #[arg(long, default_value_t = 20)]
    pub warmup: u64,
    /// Seed of both runs.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print only the JSON report.
    #[arg(long)]
    pub json: bool,
}

/// One finished tick: actor name and its span's duration, ns (wall, or the thread's
/// CPU: see [`Clock`]).
type Tick = (String, u64);

/// What a tick span's duration measures.
#[derive(Clone, Copy, PartialEq)]
enum Clock {
    /// Wall time, enter to exit.
    Wall,
    /// The thread's CPU time, enter to exit (two clock reads per tick: the run that
    /// measures it is not the one whose wall time is reported). Used on sim.mujoco graphs.
    #[cfg_attr(not(feature = "mujoco"), allow(dead_code))]
    ThreadCpu,
}

/// The span `ambit_mujoco`'s body opens around its `mj_step` calls in each tick.
const PHYSICS_SPAN: &str = "physics";
/// Its label among the collected ticks (not an actor name: a manifest's names are
/// identifiers).
const PHYSICS_LABEL: &str = "<physics>";

/// Collects the duration of every `tick` span (enter to exit) on the thread it is the
/// default subscriber of, and in [`Clock::ThreadCpu`] mode every `physics` span too.
struct TickSpans(Arc<Mutex<Vec<Tick>>>, Clock);

struct Started(Instant, String, u64);

struct ActorField(String);

impl tracing::field::Visit for ActorField {
    fn record_str(&mut self, field: &tracing::field::Field, value: &str) {
        if field.name() == "actor" {
            self.0 = value.to_string();
        }
    }
    fn record_debug(&mut self, field: &tracing::field::Field, value: &dyn std::fmt::Debug) {
        if field.name() == "actor" {
            self.0 = format!("{value:?}");
        }
    }
}

impl<S: tracing::Subscriber + for<'a> LookupSpan<'a>> Layer<S> for TickSpans {
    fn on_new_span(&self, attrs: &Attributes<'_>, id: &Id, ctx: Context<'_, S>) {
        let label = match attrs.metadata().name() {
            "tick" => {
                let mut name = ActorField(String::new());
                attrs.record(&mut name);
                name.0
            }
            PHYSICS_SPAN => PHYSICS_LABEL.to_string(),
            _ => return,
        };
        if let Some(span) = ctx.span(id) {
            span.extensions_mut()
                .insert(Started(Instant::now(), label, 0));
        }
    }
    fn on_enter(&self, id: &Id, ctx: Context<'_, S>) {
        if let Some(span) = ctx.span(id)
            && let Some(s) = span.extensions_mut().get_mut::<Started>()
        {
            if self.1 == Clock::ThreadCpu {
                s.2 = thread_cpu_ns();
            }
            s.0 = Instant::now();
        }
    }
    fn on_exit(&self, id: &Id, ctx: Context<'_, S>) {
        if let Some(span) = ctx.span(id)
            && let Some(s) = span.extensions().get::<Started>()
        {
            let ns = match self.1 {
                Clock::Wall => s.0.elapsed().as_nanos() as u64,
                Clock::ThreadCpu => thread_cpu_ns().saturating_sub(s.2),
            };
            if let Ok(mut v) = self.0.lock() {
                v.push((s.1.clone(), ns));
            }
        }
    }
}

/// CPU time of this thread so far, s. The sim clock runs the whole graph on this
/// thread, so sim seconds over this is the speed-up on an idle core even when the
/// machine is shared.
fn thread_cpu_s() -> f64 {
    thread_cpu_ns() as f64 * 1e-9
}

/// Runs `checked` on the sim clock for `cycles` cycles; with `spans`, under a subscriber
/// that collects every tick's duration. Returns the report, wall s and CPU s.
fn sim_run(
    checked: &CheckedManifest,
    cycles: u64,
    seed: u64,
    spans: Option<(Arc<Mutex<Vec<Tick>>>, Clock)>,
) -> Result<(RunReport, f64, f64)> {
    let opts = RunOptions {
        clock: Some(ClockKind::Sim),
        duration_ns: Some(cycles * checked.manifest.runtime.cycle_ns),
        seed: Some(seed),
        ..Default::default()
    };
    let exe = std::env::current_exe()?;
    let registry = crate::registry();
    let go = || {
        let (t, cpu) = (Instant::now(), thread_cpu_s());
        let r = launcher::run(checked, &registry, &opts, &exe);
        (r, t.elapsed().as_secs_f64(), thread_cpu_s() - cpu)
    };
    let (report, wall_s, cpu_s) = match spans {
        None => go(),
        Some((v, clock)) => {
            let warnings = tracing_subscriber::fmt::layer()
                .with_writer(std::io::stderr)
                .with_ansi(ambit::log_colour())
                .with_filter(tracing_subscriber::filter::LevelFilter::WARN);
            let physics = clock == Clock::ThreadCpu;
            let ticks =
                TickSpans(v, clock).with_filter(tracing_subscriber::filter::filter_fn(move |m| {
                    m.name() == "tick" || (physics && m.name() == PHYSICS_SPAN)
                }));
            let sub = tracing_subscriber::registry().with(ticks).with(warnings);
            tracing::subscriber::with_default(sub, go)
        }
    };
    let report = report?;
    if let Some(p) = report.processes.iter().find(|p| p.failure.is_some()) {
        bail!("the run failed in process {}: {:?}", p.name, p.failure);
    }
    Ok((report, wall_s, cpu_s))
}

/// Runs `checked` like [`sim_run`] with its tick spans timed on `clock`; returns the
/// report and the spans in the order they closed.
fn sim_run_ticks(
    checked: &CheckedManifest,
    cycles: u64,
    seed: u64,
    clock: Clock,
) -> Result<(RunReport, Vec<Tick>)> {
    let spans = Arc::new(Mutex::new(Vec::with_capacity(
        (cycles as usize) * checked.manifest.actors.len() * 2,
    )));
    let (report, _, _) = sim_run(checked, cycles, seed, Some((spans.clone(), clock)))?;
    let ticks = std::mem::take(
        &mut *spans
            .lock()
            .map_err(|_| anyhow!("tick collector poisoned"))?,
    );
    Ok((report, ticks))
}

/// Walks the recorded tick sequence over the run's release table (the same table the
/// scheduler builds), calling `each(cycle, actor, ns)` for every tick; returns the
/// number of whole cycles seen.
fn walk_ticks(
    checked: &CheckedManifest,
    ticks: &[Tick],
    mut each: impl FnMut(u64, &str, u64),
) -> Result<u64> {
    let m = &checked.manifest;
    let fit: Vec<(u32, u32)> = checked
        .order
        .iter()
        .map(|&i| (m.actors[i].ticks_per_cycle, m.actors[i].every_cycles))
        .collect();
    let table = build_table(m.runtime.cycle_ns, &fit);
    let mut at = 0;
    for cycle in 0u64.. {
        for slot in &table {
            if slot.every > 1 && !cycle.is_multiple_of(slot.every as u64) {
                continue;
            }
            let Some((name, ns)) = ticks.get(at) else {
                return Ok(cycle); // the run ended within this cycle
            };
            let want = &m.actors[checked.order[slot.actor]].name;
            if name != want {
                bail!(
                    "cycle {cycle}: tick of `{name}` where the table has `{want}` (did an actor fail or restart?)"
                );
            }
            each(cycle, name, *ns);
            at += 1;
        }
    }
    unreachable!("the loop returns when the ticks run out")
}

/// Sums the ticks of each whole cycle.
fn cycle_sums(checked: &CheckedManifest, ticks: &[Tick]) -> Result<Vec<u64>> {
    let mut sums: Vec<u64> = Vec::new();
    let whole = walk_ticks(checked, ticks, |cycle, _, ns| {
        if sums.len() as u64 <= cycle {
            sums.push(0);
        }
        sums[cycle as usize] += ns;
    })?;
    sums.truncate(whole as usize);
    Ok(sums)
}

pub fn run(a: PipelineArgs) -> Result<ExitCode> {
    let checked = Manifest::load(&a.manifest)
        .and_then(|m| m.check(&crate::registry()))
        .map_err(|d| anyhow!("{d}"))?;
    if a.cycles <= a.warmup {
        bail!(
            "--cycles ({}) must exceed --warmup ({})",
            a.cycles,
            a.warmup
        );
    }
    // Heap operations per tick come from this binary's counting allocator (installed in
    // main); they are read from the unobserved run only (the observed one's tracing
    // layer allocates in every tick). The cycles after the warm-up are counted apart.
    ambit_runtime::heap_probe::set_window(ambit_runtime::heap_probe::HeapWindow {
        warmup: a.warmup,
        cycles: a.cycles - a.warmup,
    });
    // Unobserved run first: the sim clock's speed-up over real time.
    let (plain, wall_s, cpu_s) = sim_run(&checked, a.cycles, a.seed, None)?;
    let sim_s = plain.duration_ns as f64 * 1e-9;
    let (observed, ticks) = sim_run_ticks(&checked, a.cycles, a.seed, Clock::Wall)?;
    let sums = cycle_sums(&checked, &ticks)?;
    let mut h = ns_histogram();
    for s in sums.iter().skip(a.warmup as usize) {
        let _ = h.record((*s).max(1));
    }
    if h.is_empty() {
        bail!(
            "the run ended after {} cycles, within the {}-cycle warm-up (does the task stop early?)",
            sums.len(),
            a.warmup
        );
    }
    let q = Quantiles::of(&h);
    let mut per_actor = Map::new();
    for act in &observed.actors {
        per_actor.insert(
            act.name.clone(),
            json!({"kind": act.kind, "ticks": act.ticks, "p50": act.tick_ns.p50, "p99": act.tick_ns.p99, "max": act.tick_ns.max}),
        );
    }
    let steady = (a.cycles - a.warmup) as f64;
    let split = |all: Option<HeapCounts>, window: Option<HeapCounts>| {
        all.zip(window).map(|(all, w)| {
            let set_up = all - w;
            json!({"warmup": {"allocations": set_up.allocations, "frees": set_up.frees},
                   "allocations_per_cycle": w.allocations as f64 / steady,
                   "frees_per_cycle": w.frees as f64 / steady})
        })
    };
    let mut heap = Map::new();
    for act in &plain.actors {
        heap.insert(act.name.clone(), json!(split(act.heap, act.heap_window)));
    }
    heap.insert(
        "scheduler".into(),
        json!(split(plain.scheduler_heap, plain.scheduler_heap_window)),
    );
    let raw_mujoco = raw_mujoco_baseline(&checked, &a, plain.window_time)?;
    let report = json!({
        "manifest": a.manifest.display().to_string(),
        "load_average": load_average(),
        "raw_mujoco": raw_mujoco,
        "cycle_ns": checked.manifest.runtime.cycle_ns,
        "cycles_measured": h.len(),
        "cycle_compute_ns": {"p50": q.p50, "p99": q.p99, "max": q.max, "mean": h.mean()},
        "cycle_budget_fraction_p99": q.p99 as f64 / checked.manifest.runtime.cycle_ns as f64,
        "per_actor_ns": per_actor,
        "heap": heap,
        "heap_note": "heap operations of the unobserved run: in the warm-up cycles (set-up; port connections are made on first use) and per cycle after it (episode restarts included); `scheduler` is the run loop outside ticks",
        "sim_speedup": sim_s / wall_s,
        "sim_speedup_cpu": sim_s / cpu_s,
        "sim_seconds": sim_s,
        "wall_seconds": wall_s,
        "cpu_seconds": cpu_s,
        "targets": {"cycle_compute_p50_ns": 400_000, "cycle_compute_p99_ns": 1_000_000, "sim_speedup": 50.0},
    });
    if !a.json {
        eprintln!(
            "{}: cycle compute p50 {} ns p99 {} ns max {} ns over {} cycles; sim {:.1} s in {:.2} s wall = {:.1}x",
            a.manifest.display(),
            q.p50,
            q.p99,
            q.max,
            h.len(),
            sim_s,
            wall_s,
            sim_s / wall_s
        );
    }
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(ExitCode::SUCCESS)
}

/// The machine's load average (1, 5, 15 min) from /proc/loadavg, `None` elsewhere.
fn load_average() -> Option<[f64; 3]> {
    let s = std::fs::read_to_string("/proc/loadavg").ok()?;
    let v: Vec<f64> = s
        .split_whitespace()
        .take(3)
        .filter_map(|x| x.parse().ok())
        .collect();
    v.try_into().ok()
}

/// On a graph with `sim.mujoco` (feature `mujoco`): MuJoCo's own stepping for the same
/// control sequence, replayed raw in this run (`super::pipeline_mujoco`), and Ambit's
/// overhead around it; `null` for other graphs. Three more runs of the graph, with the
/// tap that records the body's inputs, measure each actor's ticks in thread CPU (the
/// fastest kept); a plain run after them gives the scheduler's window times. `first` is
/// the first (unobserved) run's, reported beside them.
#[cfg(feature = "mujoco")]
fn raw_mujoco_baseline(
    checked: &CheckedManifest,
    a: &PipelineArgs,
    first: Option<ambit_runtime::heap_probe::WindowTime>,
) -> Result<serde_json::Value> {
    use super::pipeline_mujoco as pm;
    let Some(body) = pm::mujoco_body(checked) else {
        return Ok(serde_json::Value::Null);
    };
    let Some(tapped) = pm::tapped(checked, &a.manifest, &crate::registry())? else {
        return Ok(serde_json::Value::Null);
    };
    // The probe's own cost, part of each measured tick: the median of back-to-back reads.
    let mut probe: Vec<u64> = (0..1001)
        .map(|_| {
            let t = thread_cpu_ns();
            thread_cpu_ns().saturating_sub(t)
        })
        .collect();
    probe.sort_unstable();
    let probe_ns = probe[probe.len() / 2];
    // Three tapped runs, the one with the fastest body kept (as the replay keeps its
    // fastest: another process only ever slows a run down). They are identical runs, so
    // the tape is the last one's.
    let mut best = None::<TickSums>;
    for _ in 0..3 {
        pm::clear_tape()?;
        let sums = tapped_tick_sums(&tapped, a, &body.name, probe_ns)?;
        if best.is_none_or(|b| sums.body_ns < b.body_ns) {
            best = Some(sums);
        }
    }
    let TickSums {
        body_ns,
        physics_ns,
        controller_ns,
    } = best.ok_or_else(|| anyhow!("no tapped run"))?;
    // The scheduler's window times from a plain run after the tapped one, not from the
    // first run of this process: the first pays for memory the allocator gets from the
    // kernel and for cold caches, which the tapped run, measured warm, does not.
    let (warm, _, _) = sim_run(checked, a.cycles, a.seed, None)?;
    let mut v = pm::replay_baseline(
        checked,
        body.period_ns as f64 * 1e-9,
        a.warmup as usize,
        body_ns as f64 * 1e-9,
        controller_ns as f64 * 1e-9,
        warm.window_time,
    )?;
    v["tick_cpu_probe_ns"] = json!(probe_ns);
    let raw = v["cpu_seconds_min"].as_f64();
    let physics_s = physics_ns as f64 * 1e-9;
    v["body_physics_seconds"] = json!(physics_s);
    v["body_code_outside_physics_seconds"] = json!(body_ns as f64 * 1e-9 - physics_s);
    v["physics_in_graph_over_raw"] = json!(raw.map(|r| physics_s / r - 1.0));
    v["first_run_window_graph_cpu_seconds"] = json!(first.map(|w| w.cpu_ns as f64 * 1e-9));
    Ok(v)
}

/// Thread CPU of a tapped run's ticks in the window's cycles, ns.
#[cfg(feature = "mujoco")]
#[derive(Clone, Copy)]
struct TickSums {
    /// The body's ticks (the `physics` span's own clock reads taken off).
    body_ns: u64,
    /// The `physics` spans in them: MuJoCo's stepping alone.
    physics_ns: u64,
    /// Every other actor's ticks but the tap's.
    controller_ns: u64,
}

/// Runs the tapped graph once with tick and `physics` spans timed in thread CPU and sums
/// them over the window's cycles (the plain run's `window_time` covers the same cycles:
/// no set-up, no teardown on either side of the comparison); `probe_ns` is one clock
/// read's cost, taken off each span.
#[cfg(feature = "mujoco")]
fn tapped_tick_sums(
    tapped: &CheckedManifest,
    a: &PipelineArgs,
    body: &str,
    probe_ns: u64,
) -> Result<TickSums> {
    use super::pipeline_mujoco as pm;
    let (_, all) = sim_run_ticks(tapped, a.cycles, a.seed, Clock::ThreadCpu)?;
    // One physics span inside each body tick, closed before it: the k-th is the k-th
    // body tick's.
    let (physics, ticks): (Vec<Tick>, Vec<Tick>) =
        all.into_iter().partition(|(n, _)| n == PHYSICS_LABEL);
    let mut sums = TickSums {
        body_ns: 0,
        physics_ns: 0,
        controller_ns: 0,
    };
    let mut body_ticks = 0usize;
    walk_ticks(tapped, &ticks, |cycle, name, ns| {
        let ns = ns.saturating_sub(probe_ns);
        if name == body {
            let k = body_ticks;
            body_ticks += 1;
            if cycle >= a.warmup {
                // The physics span's own two reads are in the body tick: off with them.
                sums.body_ns += ns.saturating_sub(2 * probe_ns);
                sums.physics_ns += physics.get(k).map_or(0, |p| p.1.saturating_sub(probe_ns));
            }
        } else if name != pm::TAP_NAME && cycle >= a.warmup {
            sums.controller_ns += ns;
        }
    })?;
    if physics.len() != body_ticks {
        bail!(
            "{} physics spans for {body_ticks} ticks of `{body}`",
            physics.len()
        );
    }
    Ok(sums)
}

#[cfg(not(feature = "mujoco"))]
fn raw_mujoco_baseline(
    _: &CheckedManifest,
    _: &PipelineArgs,
    _: Option<ambit_runtime::heap_probe::WindowTime>,
) -> Result<serde_json::Value> {
    Ok(serde_json::Value::Null)
}
