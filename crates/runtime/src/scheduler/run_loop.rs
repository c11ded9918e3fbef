//! The run loop of one scheduler group: start, release every slot, supervise, stop, report.

use std::cell::Cell;
use std::collections::BTreeMap;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{GroupOptions, GroupOutcome, build, build_table, name_hash};
use crate::actor::{Context, DynActor};
use crate::bus::Bus;
use crate::clock;
use crate::error::RunError;
use crate::manifest::{CheckedManifest, ClockKind};
use crate::metrics::{ActorReport, ActorStats, MissRecord, Quantiles, TopicCounters, TopicReport};
use crate::registry::Registry;
use crate::signals;
use crate::supervisor::{GiveUp, Health, MissPolicy, Supervisor, Verdict};
use crate::watchdog::{Trip, Watchdog};

/// Stack a real-time scheduler thread touches once its memory is locked, bytes.
const RT_STACK_BYTES: usize = 256 * 1024;

struct Running {
    spec: usize,
    /// `None` while the actor is down (failed, waiting for its restart) or given up.
    actor: Option<Box<dyn DynActor>>,
    supervisor: Supervisor,
    stats: ActorStats,
    rng: ChaCha8Rng,
    ticks: u64,
    period_ns: u64,
    deadline_ns: u64,
    /// Safe mode on consecutive misses or stale inputs, when the manifest asks.
    watchdog: Option<Watchdog>,
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".into())
}

/// Builds, starts and runs the actors `members` (indices into the manifest, any order)
/// on this thread until the duration ends, a signal arrives or an actor asks to stop.
/// Failures and deadline misses are handled by each actor's supervision policy.
pub fn run_group(
    checked: &CheckedManifest,
    registry: &Registry,
    members: &[usize],
    opts: &GroupOptions,
) -> Result<GroupOutcome, RunError> {
    let m = &checked.manifest;
    crate::tick_panics::install();
    let bus = Bus::new(&opts.domain, &opts.who).map_err(RunError::Bus)?;
    let now = Rc::new(Cell::new(0u64));
    let ordered: Vec<usize> = checked
        .order
        .iter()
        .copied()
        .filter(|i| members.contains(i))
        .collect();
    let mut running = Vec::with_capacity(ordered.len());
    let mut counters: Vec<Rc<TopicCounters>> = Vec::new();
    for &i in &ordered {
        let spec = &m.actors[i];
        let first = counters.len();
        let (actor, declared) = build(checked, registry, i, &bus, &now, opts, &mut counters)?;
        let mut watchdog = spec.watchdog.clone().map(Watchdog::new);
        if let Some(w) = watchdog.as_mut() {
            w.watch(&declared, &counters[first..], 0); // age origin set at start below
        }
        running.push(Running {
            spec: i,
            actor: Some(actor),
            supervisor: Supervisor::new(spec.supervision),
            stats: ActorStats::default(),
            rng: ChaCha8Rng::seed_from_u64(opts.seed ^ name_hash(&spec.name)),
            ticks: 0,
            period_ns: spec.period_ns,
            deadline_ns: spec.deadline_ns,
            watchdog,
        });
    }
    let (stop, safe) = (&*opts.stop, &*opts.safe_mode);
    let sim = opts.clock == ClockKind::Sim;
    let start_ns = match (sim, opts.start_ns) {
        (true, _) => 0,
        (false, 0) => clock::mono_ns() + 1_000_000,
        (false, t) => t,
    };
    for r in running.iter_mut() {
        let spec = &m.actors[r.spec];
        now.set(start_ns);
        if let Some(w) = r.watchdog.as_mut() {
            w.started(start_ns);
        }
        let mut ctx = Context {
            now_ns: start_ns,
            period_ns: r.period_ns,
            tick: 0,
            rng: &mut r.rng,
            stop,
            safe,
            name: &spec.name,
        };
        if let Some(a) = r.actor.as_mut() {
            a.start(&mut ctx).map_err(|source| RunError::Actor {
                actor: spec.name.clone(),
                source,
            })?;
        }
    }
    let cycle_ns = m.runtime.cycle_ns;
    let fit: Vec<(u32, u32)> = running
        .iter()
        .map(|r| {
            (
                m.actors[r.spec].ticks_per_cycle,
                m.actors[r.spec].every_cycles,
            )
        })
        .collect();
    let table = build_table(cycle_ns, &fit);
    if !sim {
        if let Err(e) = clock::minimise_timer_slack() {
            tracing::warn!("timer slack not set: {e}");
        }
        if let Some(p) = m.runtime.realtime.fifo_priority {
            if let Err(e) = clock::set_fifo(p) {
                tracing::warn!("SCHED_FIFO {p} not set: {e}");
            }
            // A real-time loop takes no page fault (and so never waits for the memory
            // map's lock held by a normal-priority thread of this process).
            if let Err(e) = clock::lock_memory(RT_STACK_BYTES) {
                tracing::warn!("memory not locked: {e}");
            }
        }
        if !m.runtime.realtime.cpus.is_empty()
            && let Err(e) = clock::pin_to(&m.runtime.realtime.cpus)
        {
            tracing::warn!("CPU pinning not applied: {e}");
        }
    }
    // A process that joins after cycle 0 starts at its first whole cycle still ahead.
    let mut cycle: u64 = if sim {
        0
    } else {
        let now_ns = clock::mono_ns() + 1_000_000;
        if now_ns > start_ns {
            (now_ns - start_ns).div_ceil(cycle_ns)
        } else {
            0
        }
    };
    let end_ns = opts.duration_ns.map(|d| start_ns + d);
    let mut live =
        crate::live_metrics::LiveMetrics::open(&bus, &opts.who, now.clone(), clock::mono_ns());
    let mut failure = None;
    let mut last_release = start_ns;
    // Everything the loop allocates outside the ticks is the scheduler's own.
    let loop_heap0 = crate::heap_probe::read();
    // The steady-state window: counted apart, and flagged for a trapping allocator.
    let mut window = crate::heap_probe::LoopWindow::new();
    'run: loop {
        let cycle_start = start_ns + cycle * cycle_ns;
        if end_ns.is_some_and(|e| cycle_start >= e) {
            break;
        }
        window.cycle(cycle);
        if let Some(l) = live.as_mut() {
            let names = running.iter().map(|r| {
                let restarts = r.supervisor.restarts() as u64;
                (m.actors[r.spec].name.as_str(), &r.stats, restarts)
            });
            l.maybe_publish(clock::mono_ns(), names, &counters);
        }
        for slot in &table {
            if slot.every > 1 && !cycle.is_multiple_of(slot.every as u64) {
                continue;
            }
            let release = cycle_start + slot.offset_ns;
            if end_ns.is_some_and(|e| release >= e)
                || stop.load(Ordering::Relaxed)
                || signals::stop_requested()
            {
                break 'run;
            }
            let r = &mut running[slot.actor];
            let spec = &m.actors[r.spec];
            let down = match r.supervisor.health {
                Health::GaveUp => true,
                Health::Down { until_ns } => release < until_ns,
                Health::Up => false,
            };
            if down {
                // A watched actor that is down misses its cycles too.
                if let Some(t) = r.watchdog.as_mut().and_then(Watchdog::missed) {
                    trip(&spec.name, &t, safe);
                }
                continue;
            }
            match r.supervisor.health {
                Health::GaveUp => continue,
                Health::Down { .. } => {
                    now.set(release);
                    let first = counters.len();
                    let rebuilt = build(checked, registry, r.spec, &bus, &now, opts, &mut counters)
                        .and_then(|(mut a, declared)| {
                            if let Some(w) = r.watchdog.as_mut() {
                                w.watch(&declared, &counters[first..], release);
                            }
                            let mut ctx = Context {
                                now_ns: release,
                                period_ns: r.period_ns,
                                tick: r.ticks,
                                rng: &mut r.rng,
                                stop,
                                safe,
                                name: &spec.name,
                            };
                            a.start(&mut ctx).map_err(|source| RunError::Actor {
                                actor: spec.name.clone(),
                                source,
                            })?;
                            Ok(a)
                        });
                    match rebuilt {
                        Ok(a) => {
                            r.actor = Some(a);
                            r.supervisor.restarted();
                            tracing::warn!(
                                actor = spec.name.as_str(),
                                restarts = r.supervisor.restarts(),
                                "actor restarted"
                            );
                        }
                        Err(e) => {
                            tracing::error!(actor = spec.name.as_str(), "restart failed: {e}");
                            if let Some(f) = give_up_or_retry(
                                &mut r.supervisor,
                                release,
                                &spec.name,
                                e.to_string(),
                                safe,
                            ) {
                                failure = Some(f);
                                break 'run;
                            }
                            continue;
                        }
                    }
                }
                Health::Up => {}
            }
            let started = if sim {
                release
            } else {
                clock::sleep_until(release, m.runtime.spin_ns);
                clock::mono_ns()
            };
            last_release = release;
            let _ = r.stats.start_jitter_ns.record((started - release).max(1));
            let late_start = !sim && started > release + r.deadline_ns;
            if late_start {
                r.stats.miss(MissRecord {
                    release_ns: release - start_ns,
                    late_ns: started - release - r.deadline_ns,
                    late_start: true,
                });
                if let Some(t) = r.watchdog.as_mut().and_then(Watchdog::missed) {
                    trip(&spec.name, &t, safe);
                }
                match spec.supervision.on_miss {
                    MissPolicy::Skip => continue, // never start late silently
                    MissPolicy::Warn => tracing::warn!(
                        actor = spec.name.as_str(),
                        late_ns = started - release,
                        "deadline missed; running late"
                    ),
                    MissPolicy::SafeMode => {
                        safe.store(true, Ordering::Relaxed);
                        continue;
                    }
                    MissPolicy::Stop => {
                        failure = Some(RunError::Deadline {
                            actor: spec.name.clone(),
                            late_ns: started - release - r.deadline_ns,
                        });
                        break 'run;
                    }
                }
            }
            now.set(started);
            let _span = tracing::trace_span!("tick", actor = spec.name.as_str()).entered();
            let t0 = clock::mono_ns();
            let mut ctx = Context {
                now_ns: started,
                period_ns: r.period_ns,
                tick: r.ticks,
                rng: &mut r.rng,
                stop,
                safe,
                name: &spec.name,
            };
            let Some(actor) = r.actor.as_mut() else {
                continue;
            };
            let heap0 = crate::heap_probe::read();
            let result = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                crate::tick_panics::in_tick(|| actor.tick(&mut ctx))
            })) {
                Ok(r) => r.map_err(|e| e.to_string()),
                Err(p) => Err(format!("panicked: {}", panic_message(p))),
            };
            if let (Some(a), Some(b)) = (heap0, crate::heap_probe::read()) {
                r.stats.heap += b - a;
                if window.inside() {
                    r.stats.heap_window += b - a;
                }
            }
            let t1 = clock::mono_ns();
            let _ = r.stats.tick_ns.record((t1 - t0).max(1));
            window.ticked(t1 - t0);
            r.ticks += 1;
            r.stats.ticks += 1;
            let late_finish = !sim && t1 > release + r.deadline_ns;
            if let Some(w) = r.watchdog.as_mut() {
                // A late start was counted above; a late finish is one more miss.
                let t = match (late_start, late_finish) {
                    (false, true) => w.missed(),
                    (false, false) => {
                        w.on_time();
                        None
                    }
                    (true, _) => None,
                };
                if let Some(t) = t.or_else(|| w.check_inputs(started)) {
                    trip(&spec.name, &t, safe);
                }
            }
            if late_finish {
                r.stats.miss(MissRecord {
                    release_ns: release - start_ns,
                    late_ns: t1 - release - r.deadline_ns,
                    late_start: false,
                });
                match spec.supervision.on_miss {
                    MissPolicy::Skip | MissPolicy::Warn => {}
                    MissPolicy::SafeMode => safe.store(true, Ordering::Relaxed),
                    MissPolicy::Stop => {
                        failure = Some(RunError::Deadline {
                            actor: spec.name.clone(),
                            late_ns: t1 - release - r.deadline_ns,
                        });
                        break 'run;
                    }
                }
            }
            if let Err(reason) = result {
                tracing::error!(actor = spec.name.as_str(), "tick failed: {reason}");
                r.actor = None; // isolated: a failed actor is never ticked again
                if let Some(f) =
                    give_up_or_retry(&mut r.supervisor, release, &spec.name, reason, safe)
                {
                    failure = Some(f);
                    break 'run;
                }
            }
        }
        cycle += 1;
    }
    let elapsed_ns = if sim {
        end_ns
            .map(|e| e.min(start_ns + cycle * cycle_ns))
            .unwrap_or(last_release + 1)
            .saturating_sub(start_ns)
    } else {
        clock::mono_ns().saturating_sub(start_ns)
    };
    let window_heap = window.finish();
    let loop_end = crate::heap_probe::read();
    let scheduler_heap = loop_heap0.zip(loop_end).map(|(a, b)| {
        let ticks = running.iter().fold(Default::default(), |mut s, r| {
            s += r.stats.heap;
            s
        });
        (b - a) - ticks
    });
    let scheduler_heap_window = window_heap.map(|all| {
        let ticks = running.iter().fold(Default::default(), |mut s, r| {
            s += r.stats.heap_window;
            s
        });
        all - ticks
    });
    let mut out = GroupOutcome {
        elapsed_ns,
        start_ns: if sim { 0 } else { start_ns },
        scheduler_heap,
        scheduler_heap_window,
        window_time: window.time(),
        ..Default::default()
    };
    for r in running.iter_mut() {
        let spec = &m.actors[r.spec];
        let mut ctx = Context {
            now_ns: start_ns + elapsed_ns,
            period_ns: r.period_ns,
            tick: r.ticks,
            rng: &mut r.rng,
            stop,
            safe,
            name: &spec.name,
        };
        if let Some(a) = r.actor.as_mut() {
            a.stop(&mut ctx);
            if let Some(serde_json::Value::Object(map)) = a.results() {
                out.results.extend(map);
            }
        }
    }
    for r in &running {
        let spec = &m.actors[r.spec];
        out.actors.push(ActorReport {
            name: spec.name.clone(),
            kind: spec.kind.clone(),
            process: spec.process.clone(),
            rate_hz: spec.rate_hz,
            ticks: r.stats.ticks,
            deadline_misses: r.stats.deadline_misses,
            restarts: r.supervisor.restarts() as u64,
            tick_ns: Quantiles::of(&r.stats.tick_ns),
            start_jitter_ns: Quantiles::of(&r.stats.start_jitter_ns),
            first_misses: r.stats.first_misses.clone(),
            heap: loop_heap0.map(|_| r.stats.heap),
            heap_window: window_heap.map(|_| r.stats.heap_window),
        });
    }
    let mut topics: BTreeMap<String, TopicReport> = BTreeMap::new();
    for c in &counters {
        let t = topics
            .entry(c.topic.clone())
            .or_insert_with(|| TopicReport {
                name: c.topic.clone(),
                type_name: c.type_name.to_string(),
                published: 0,
                received: 0,
                lost: 0,
            });
        t.published += c.published.get();
        t.received += c.received.get();
        t.lost += c.lost.get();
    }
    out.topics = topics.into_values().collect();
    drop(live);
    drop(running);
    drop(bus);
    match failure {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

/// A watchdog tripped: the run (this process) enters safe mode.
fn trip(name: &str, why: &Trip, safe: &AtomicBool) {
    tracing::error!(actor = name, "watchdog: {why}; the run enters safe mode");
    safe.store(true, Ordering::Relaxed);
}

/// Applies the supervision verdict for a failure; returns the run's error when the
/// policy ends the run.
fn give_up_or_retry(
    sup: &mut Supervisor,
    now_ns: u64,
    name: &str,
    reason: String,
    safe: &AtomicBool,
) -> Option<RunError> {
    match sup.failed(now_ns) {
        Verdict::RestartAt(_) => None,
        Verdict::GiveUp(GiveUp::StopRun) => Some(RunError::Actor {
            actor: name.to_string(),
            source: crate::ActorError::Other(reason),
        }),
        Verdict::GiveUp(GiveUp::SafeMode) => {
            tracing::error!(actor = name, "actor given up: the run enters safe mode");
            safe.store(true, Ordering::Relaxed);
            None
        }
        Verdict::GiveUp(GiveUp::Continue) => {
            tracing::error!(actor = name, "actor given up: the run continues without it");
            None
        }
    }
}
