//! Heap operations per actor, counted by the scheduler through `ambit_runtime::heap_probe`
//! with a counting global allocator: an actor that allocates once a tick is credited with
//! exactly its ticks, a source -> relay -> checker chain on the bus with nothing that
//! grows with the run's length, and the scheduler's own share is reported apart.

use ambit_runtime::heap_probe::{self, HeapCounts};
use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{Actor, ActorError, Context, Manifest, Ports, Registry, RunReport};
use serde::Deserialize;
use stats_alloc::{INSTRUMENTED_SYSTEM, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// The allocator's counts are process-wide: runs go one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn totals() -> HeapCounts {
    let s = INSTRUMENTED_SYSTEM.stats();
    HeapCounts {
        allocations: (s.allocations + s.reallocations) as u64,
        frees: s.deallocations as u64,
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Empty {}

/// Allocates and frees one 64-byte buffer every tick.
struct Boxer {
    sum: u64,
}

impl Actor for Boxer {
    const KIND: &'static str = "test.boxer";
    type Config = Empty;
    fn new(_: Empty, _: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self { sum: 0 })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let b = std::hint::black_box(Box::new([ctx.now_ns() as u8; 64]));
        self.sum += b[0] as u64;
        Ok(())
    }
}

fn run(duration: &str) -> RunReport {
    let mut registry: Registry = ambit_actors::registry();
    registry.register::<Boxer>();
    let text = format!(
        "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"{duration}\"\n\
         [[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = {{ out = \"a\" }}\n\
         [[actor]]\nname = \"mid\"\nkind = \"core.relay\"\nrate_hz = 50\nsubscribe = {{ in = \"a\" }}\npublish = {{ out = \"b\" }}\n\
         [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = {{ in = \"b\" }}\n\
         [[actor]]\nname = \"boxer\"\nkind = \"test.boxer\"\nrate_hz = 100\n"
    );
    let checked = Manifest::parse("heap.toml", &text)
        .and_then(|m| m.check(&registry))
        .unwrap_or_else(|d| panic!("{d}"));
    launcher::run(
        &checked,
        &registry,
        &RunOptions::default(),
        std::path::Path::new("/nonexistent"),
    )
    .unwrap()
}

fn heap(r: &RunReport, name: &str) -> (u64, HeapCounts) {
    let a = r.actors.iter().find(|a| a.name == name).unwrap();
    (a.ticks, a.heap.expect("counted: a probe is installed"))
}

#[test]
fn each_actor_is_credited_with_its_own_heap_operations() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    heap_probe::install(totals);
    let short = run("1s");
    let long = run("3s");

    let (ticks, b) = heap(&long, "boxer");
    assert_eq!(ticks, 300);
    assert_eq!(
        b,
        HeapCounts {
            allocations: 300,
            frees: 300
        }
    );
    // The bus chain: port connections are set up on first use, then nothing per message,
    // so three times the run is no more heap work.
    for name in ["src", "mid", "sink"] {
        let (t_short, h_short) = heap(&short, name);
        let (t_long, h_long) = heap(&long, name);
        assert_eq!((t_short, t_long), (50, 150), "{name}");
        assert_eq!(h_long, h_short, "{name}: heap work grew with the run");
    }
    assert_eq!(long.results["sink"]["received"], 150);
    let s = long.scheduler_heap.expect("the scheduler's own share");
    let s_short = short.scheduler_heap.unwrap();
    assert!(
        s.allocations <= s_short.allocations,
        "the run loop's own allocations grew with the run: {s_short:?} -> {s:?}"
    );
}
