//! The fixed-rate scheduler: a static table of releases within one major cycle, run
//! against absolute deadlines (real clock) or as fast as possible (sim clock).
//!
//! Within a release time, actors run in topological order of their topics, so a sample
//! written upstream is read downstream in the same cycle. A tick that could only start
//! after its deadline is skipped and counted; a tick that finishes late is counted.
//!
//! The table and the building of actors are here; the run loop is `scheduler/run_loop.rs`.

use std::cell::Cell;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use crate::actor::{DynActor, Ports};
use crate::bus::Bus;
use crate::error::RunError;
use crate::manifest::{CheckedManifest, ClockKind};
use crate::metrics::{ActorReport, TopicCounters, TopicReport};
use crate::registry::Registry;

mod run_loop;

pub use run_loop::run_group;

/// One release of one actor within the major cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slot {
    /// Index into the group's actors.
    pub actor: usize,
    /// Release offset from the cycle start, ns.
    pub offset_ns: u64,
    /// The slot runs in cycles where `cycle % every == 0`.
    pub every: u32,
}

/// Builds the release table for actors given as (ticks per cycle, every n cycles), in
/// topological order; sorted by offset, ties kept in that order.
pub fn build_table(cycle_ns: u64, actors: &[(u32, u32)]) -> Vec<Slot> {
    let mut slots = Vec::new();
    for (i, &(n, every)) in actors.iter().enumerate() {
        for j in 0..n as u64 {
            slots.push(Slot {
                actor: i,
                offset_ns: j * cycle_ns / n as u64,
                every: every.max(1),
            });
        }
    }
    slots.sort_by_key(|s| s.offset_ns); // stable: topological order within a release
    slots
}

/// What one scheduler group produced.
#[derive(Debug, Default)]
pub struct GroupOutcome {
    /// Per-actor lines.
    pub actors: Vec<ActorReport>,
    /// Per-topic counters of this group.
    pub topics: Vec<TopicReport>,
    /// Results contributed by actors.
    pub results: serde_json::Map<String, serde_json::Value>,
    /// Run time on the run's clock, ns.
    pub elapsed_ns: u64,
    /// Release time of cycle 0 on CLOCK_MONOTONIC, ns (real clock; 0 on the sim clock).
    pub start_ns: u64,
    /// Heap operations of the run loop outside every tick (restarts included), when a
    /// [`crate::heap_probe`] counts them.
    pub scheduler_heap: Option<crate::heap_probe::HeapCounts>,
    /// Its part inside the [`crate::heap_probe::HeapWindow`].
    pub scheduler_heap_window: Option<crate::heap_probe::HeapCounts>,
    /// Where the loop's time went inside the window, summed over the threads of a group.
    pub window_time: Option<crate::heap_probe::WindowTime>,
}

/// How a group runs.
#[derive(Debug, Clone)]
pub struct GroupOptions {
    /// Clock kind.
    pub clock: ClockKind,
    /// Run length, ns (`None`: until a signal or a stop request).
    pub duration_ns: Option<u64>,
    /// Seed.
    pub seed: u64,
    /// Bus domain.
    pub domain: String,
    /// Node name suffix (process name).
    pub who: String,
    /// Release time of cycle 0 on CLOCK_MONOTONIC (real clock), ns; 0 = as soon as
    /// the group's actors are built and started.
    pub start_ns: u64,
    /// Set by any actor's [`Context::request_stop`](crate::actor::Context::request_stop);
    /// shared by the threads of a run.
    pub stop: Arc<AtomicBool>,
    /// Safe mode of the run (this process): set by supervision policies or actors.
    pub safe_mode: Arc<AtomicBool>,
    /// Where published samples are recorded, if the run records.
    pub record: Option<Arc<crate::recorder::RecordingHub>>,
}

fn name_hash(s: &str) -> u64 {
    // FNV-1a: stable across runs and platforms (std's hasher is not).
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Builds one actor with live ports; its topic counters are appended to `counters`,
/// its port declarations (in the same order) are returned with it.
fn build(
    checked: &CheckedManifest,
    registry: &Registry,
    spec_idx: usize,
    bus: &Bus,
    now: &Rc<Cell<u64>>,
    opts: &GroupOptions,
    counters: &mut Vec<Rc<TopicCounters>>,
) -> Result<(Box<dyn DynActor>, Vec<crate::actor::PortDecl>), RunError> {
    let m = &checked.manifest;
    let spec = &m.actors[spec_idx];
    if spec.python.is_some() {
        return build_python(checked, spec_idx, bus, opts, counters);
    }
    let factory = registry
        .get(&spec.kind)
        .ok_or_else(|| RunError::Manifest(format!("unknown kind {}", spec.kind)))?;
    let limits = |t: &str| m.limits(t);
    let base = m.base_dir();
    let mut ports = Ports::standalone(
        Some(bus),
        &spec.publish,
        &spec.subscribe,
        &limits,
        now.clone(),
    );
    ports.set_base_dir(&base);
    if let Some(hub) = &opts.record {
        ports.record_into(hub);
    }
    let actor = factory(spec.config.clone(), &mut ports).map_err(|source| RunError::Actor {
        actor: spec.name.clone(),
        source,
    })?;
    counters.append(&mut ports.counters);
    Ok((actor, std::mem::take(&mut ports.declared)))
}

/// Builds a `kind = "python"` actor: its control ports here, its ports' declarations
/// and counters as the check makes them (the child process opens the ports).
fn build_python(
    checked: &CheckedManifest,
    spec_idx: usize,
    bus: &Bus,
    opts: &GroupOptions,
    counters: &mut Vec<Rc<TopicCounters>>,
) -> Result<(Box<dyn DynActor>, Vec<crate::actor::PortDecl>), RunError> {
    let m = &checked.manifest;
    let spec = &m.actors[spec_idx];
    let err = |source| RunError::Actor {
        actor: spec.name.clone(),
        source,
    };
    let actor = crate::python::PythonActor::new(
        m,
        spec,
        bus,
        opts.clock,
        opts.seed ^ name_hash(&spec.name),
    )
    .map_err(err)?;
    let mut declared = Vec::new();
    for b in checked.bindings.iter().filter(|b| b.actor == spec_idx) {
        let size = crate::manifest::schema_type(b.type_name).map_or(0, |t| t.size);
        declared.push(crate::actor::PortDecl {
            port: b.port.clone(),
            topic: b.topic.clone(),
            type_name: b.type_name,
            size,
            direction: b.direction,
        });
        counters.push(Rc::new(TopicCounters {
            topic: b.topic.clone(),
            type_name: b.type_name,
            ..Default::default()
        }));
    }
    Ok((Box::new(actor), declared))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_spreads_ticks_evenly_and_keeps_topological_ties() {
        // 100 ms cycle: actor 0 at 30 Hz (3 per cycle), actor 1 at 50 Hz (5), actor 2 every 5 cycles.
        let t = build_table(100_000_000, &[(3, 1), (5, 1), (1, 5)]);
        let offsets: Vec<(usize, u64)> = t.iter().map(|s| (s.actor, s.offset_ns)).collect();
        assert_eq!(
            offsets,
            vec![
                (0, 0),
                (1, 0),
                (2, 0),
                (1, 20_000_000),
                (0, 33_333_333),
                (1, 40_000_000),
                (1, 60_000_000),
                (0, 66_666_666),
                (1, 80_000_000)
            ]
        );
        assert_eq!(t.iter().find(|s| s.actor == 2).unwrap().every, 5);
    }

    #[test]
    fn name_hash_is_stable() {
        // FNV-1a of "a" (published test vector).
        assert_eq!(name_hash("a"), 0xaf63dc4c8601ec8c);
    }
}
