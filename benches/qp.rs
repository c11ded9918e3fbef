//! The balancer QP (NAO H25, 29 unknowns -> 17 after eliminating the fixed feet) over a
//! recorded closed-loop hula-hoop: `BalanceQp::solve` per control step (kinematics,
//! null space, assembly, clarabel). The same measurement with allocation counts is
//! `ambit bench qp --json`. `walk_step`: the same over a recorded 4 s walk (CoM task,
//! swing-foot equalities, support phases), replayed from a fresh balancer each pass.
//! The `*_clarabel_every_step` twins are the baseline: the same replays with
//! `unconstrained_first = false`, so clarabel runs on steps where no row binds too.

use std::time::{Duration, Instant};

use ambit_balance::{HulaRecording, HulaRunConfig, WalkRecording, WalkRunConfig};
use criterion::{Criterion, criterion_group, criterion_main};

fn qp(c: &mut Criterion) {
    let hula = HulaRecording::record(&HulaRunConfig::default()).expect("record the hula-hoop");
    let mut hula_base = hula.clone();
    hula_base.config.unconstrained_first = false;
    let walk = WalkRecording::record(&WalkRunConfig::default()).expect("record the walk");
    let mut walk_base = walk.clone();
    walk_base.config.unconstrained_first = false;
    let mut g = c.benchmark_group("balance_qp");
    for (name, rec) in [
        ("hula_step", &hula),
        ("hula_step_clarabel_every_step", &hula_base),
    ] {
        hula_bench(&mut g, name, rec);
    }
    for (name, rec) in [
        ("walk_step", &walk),
        ("walk_step_clarabel_every_step", &walk_base),
    ] {
        walk_bench(&mut g, name, rec);
    }
    g.finish();
}

type Group<'a> = criterion::BenchmarkGroup<'a, criterion::measurement::WallTime>;

fn hula_bench(g: &mut Group<'_>, name: &str, rec: &HulaRecording) {
    g.bench_function(name, |b| {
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
}

fn walk_bench(g: &mut Group<'_>, name: &str, walk: &WalkRecording) {
    g.bench_function(name, |b| {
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
}

criterion_group!(benches, qp);
criterion_main!(benches);
