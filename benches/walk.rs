//! One 20 ms WalkEngine tick (footstep queue, ZMP window of 41 samples, preview control
//! on both axes, swing trajectory, support polygon) under changing commands, and the
//! setup cost of the DARE + preview gains.

use std::hint::black_box;

use ambit_walk::{PreviewConfig, PreviewController, VelocityCommand, WalkConfig, WalkEngine};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench_tick(c: &mut Criterion) {
    let mut engine = WalkEngine::new(&WalkConfig::default()).expect("default walk config");
    // A command cycle with forward, lateral, turning and standing phases, so the bench
    // crosses every segment kind and step transition.
    let cmds = [
        VelocityCommand::new(0.1, 0.0, 0.0),
        VelocityCommand::new(0.05, 0.05, 0.3),
        VelocityCommand::new(0.0, -0.05, -0.5),
        VelocityCommand::default(),
    ];
    let mut k = 0usize;
    c.bench_function("walk_engine_tick", |b| {
        b.iter(|| {
            let cmd = &cmds[(k / 150) % cmds.len()];
            k += 1;
            let s = engine.tick(black_box(cmd)).expect("valid command");
            black_box(s.zmp)
        })
    });
}

fn bench_setup(c: &mut Criterion) {
    c.bench_function("preview_dare_and_gains", |b| {
        b.iter(|| PreviewController::new(black_box(PreviewConfig::default())).expect("solvable"))
    });
}

criterion_group!(benches, bench_tick, bench_setup);
criterion_main!(benches);
