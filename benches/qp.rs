//! The balancer QP (NAO H25, 29 unknowns -> 17 after eliminating the fixed feet) over a
//! recorded closed-loop hula-hoop: `BalanceQp::solve` per control step (kinematics,
//! null space, assembly, clarabel). The same measurement with allocation counts is
//! `ambit bench qp --json`. `walk_step`: the same over a recorded 4 s walk (CoM task,
//! swing-foot equalities, support phases), replayed from a fresh balancer each pass.

use std::time::{Duration, Instant};

use ambit_actors::balance::{HulaRecording, HulaRunConfig, WalkRecording, WalkRunConfig};
use criterion::{Criterion, criterion_group, criterion_main};

fn qp(c: &mut Criterion) {
    let rec = HulaRecording::record(&HulaRunConfig::default()).expect("record the hula-hoop");
    let mut g = c.benchmark_group("balance_qp");
    g.bench_function("hula_step", |b| {
        let mut qp = rec.new_balancer().expect("balancer");
        let mut i = 0usize;
        b.iter(|| {
            // Replay in order (the working set carries over between steps); the path
            // ends where it started, so wrapping around is a continuous motion.
            let s = &rec.steps[i % rec.steps.len()];
            i += 1;
            let step = qp.solve(&s.base, &s.q, &s.target).expect("solve");
            assert!(step.velocity[0].is_finite());
            step.iterations
        })
    });
    let walk = WalkRecording::record(&WalkRunConfig::default()).expect("record the walk");
    g.bench_function("walk_step", |b| {
        b.iter_custom(|iters| {
            // The walk does not end where it started: each pass replays it in order from a
            // fresh balancer, built outside the timed region.
            let mut total = Duration::ZERO;
            let mut qp = walk.new_balancer().expect("balancer");
            let mut i = 0usize;
            for _ in 0..iters {
                if i == walk.steps.len() {
                    qp = walk.new_balancer().expect("balancer");
                    i = 0;
                }
                let s = &walk.steps[i];
                i += 1;
                let start = Instant::now();
                let step = qp.solve(&s.base, &s.q, &s.target).expect("solve");
                total += start.elapsed();
                assert!(step.velocity[0].is_finite());
            }
            total
        })
    });
    g.finish();
}

criterion_group!(benches, qp);
criterion_main!(benches);
