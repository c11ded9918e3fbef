//! Heap operations per actor, counted by the scheduler through `ambit_runtime::heap_probe`
//! with a counting global allocator: an actor that allocates once a tick is credited with
//! exactly its ticks, a source -> relay -> checker chain on the bus with nothing that
//! grows with the run's length, and the scheduler's own share is reported apart. The
//! steady-state window's times (`window_time`) cover its cycles and no others.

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

/// The window of every run here (process-wide, so set before any run reads it).
const WINDOW: heap_probe::HeapWindow = heap_probe::HeapWindow {
    warmup: 10,
    cycles: 100,
};

/// Installs the probe and the window, whichever test runs first.
fn probe() {
    heap_probe::install(totals);
    heap_probe::set_window(WINDOW);
}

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

/// Burns this thread's CPU each tick: 5 ms in the window's warm-up cycles, 0.2 ms after.
struct Burner;

/// CPU a burner tick takes after the warm-up, ns.
const BURN_NS: u64 = 200_000;

impl Actor for Burner {
    const KIND: &'static str = "test.burner";
    type Config = Empty;
    fn new(_: Empty, _: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self)
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let burn = if ctx.tick_index() < WINDOW.warmup {
            25 * BURN_NS
        } else {
            BURN_NS
        };
        let t0 = ambit_runtime::clock::thread_cpu_ns();
        while ambit_runtime::clock::thread_cpu_ns() - t0 < burn {
            std::hint::spin_loop();
        }
        Ok(())
    }
}

fn run(duration: &str) -> RunReport {
    run_actors(
        duration,
        "[[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"a\" }\n\
         [[actor]]\nname = \"mid\"\nkind = \"core.relay\"\nrate_hz = 50\nsubscribe = { in = \"a\" }\npublish = { out = \"b\" }\n\
         [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = { in = \"b\" }\n\
         [[actor]]\nname = \"boxer\"\nkind = \"test.boxer\"\nrate_hz = 100\n",
    )
}

fn run_actors(duration: &str, actors: &str) -> RunReport {
    let mut registry: Registry = ambit_actors::registry();
    registry.register::<Boxer>();
    registry.register::<Burner>();
    let text = format!(
        "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"{duration}\"\n{actors}"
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
    probe();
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

#[test]
fn the_window_cpu_time_covers_the_window_cycles_and_no_others() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    probe();
    // 200 cycles: 10 of warm-up (5 ms each), the window's 100 (0.2 ms each), 90 after
    // it (0.2 ms each).
    let r = run_actors(
        "4s",
        "[[actor]]\nname = \"burner\"\nkind = \"test.burner\"\nrate_hz = 50\n",
    );
    assert_eq!(r.actors[0].ticks, 200);
    let time = r.window_time.expect("a window was set and entered");
    let cpu = time.cpu_ns;
    let window = WINDOW.cycles * BURN_NS;
    // At least the window's burn; less than the window's burn plus one warm-up tick or
    // the 90 cycles after it, which it must not contain (the run loop around the ticks
    // is a few us per cycle, far below either).
    assert!(
        cpu >= window,
        "window CPU {cpu} ns < the {window} ns burnt in it"
    );
    assert!(
        cpu < window + 25 * BURN_NS,
        "window CPU {cpu} ns: it contains cycles outside the window ({window} ns burnt in it)"
    );
    // The ticks' monotonic durations: the burn, within the window's wall time.
    assert!(
        time.ticks_ns >= window && time.ticks_ns <= time.wall_ns,
        "{time:?}"
    );
}
