//! One full 20 ms control cycle of the come-to-me graph (kinect_sim, fusion, belief,
//! fuzzy engine, FQL, walk, balancer QP, body, task): 250 cycles (5 s simulated) on the
//! sim clock per iteration, reported per cycle (throughput = cycles). Setup (building
//! the actors and the bus) is timed separately so the cycle figure is compute.
//! `ambit bench pipeline --json` reports the same cycle's p50/p99 and per-actor times.

use std::path::Path;

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{ClockKind, Manifest};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const CYCLES: u64 = 250;

fn run(checked: &ambit_runtime::CheckedManifest, registry: &ambit_runtime::Registry, cycles: u64) {
    let opts = RunOptions {
        clock: Some(ClockKind::Sim),
        duration_ns: Some(cycles * checked.manifest.runtime.cycle_ns),
        seed: Some(1),
        ..Default::default()
    };
    let r = launcher::run(checked, registry, &opts, Path::new("/nonexistent")).unwrap();
    assert!(
        r.actors.iter().all(|a| a.ticks >= cycles.min(1)),
        "every actor of the graph ticked"
    );
}

fn benches(c: &mut Criterion) {
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    let registry = ambit_actors::registry();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("manifests/come-to-me.toml");
    let checked = Manifest::load(&file)
        .and_then(|m| m.check(&registry))
        .unwrap_or_else(|d| panic!("{d}"));
    let mut g = c.benchmark_group("pipeline");
    g.sample_size(10);
    // Building and starting the graph, and one cycle: what the cycle figure below excludes.
    g.bench_function("come_to_me_setup_and_1_cycle", |b| {
        b.iter(|| run(&checked, &registry, 1))
    });
    g.throughput(Throughput::Elements(CYCLES));
    g.bench_function("come_to_me_250_cycles", |b| {
        b.iter(|| run(&checked, &registry, CYCLES))
    });
    g.finish();
}

criterion_group!(pipeline, benches);
criterion_main!(pipeline);
