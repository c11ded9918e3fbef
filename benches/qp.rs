//! The balancer (NAO H25, its QP 29 unknowns -> 17 after eliminating the fixed feet) over
//! a recorded closed-loop hula-hoop: `Balancer::step` per control period, what
//! `balance.qp` runs each tick (goal and secant target, base estimate, kinematics, null
//! space, assembly, clarabel, the commanded joints, statistics). The same measurement
//! with allocation counts is `ambit-lab bench qp --json`. `walk_step`: the same over a
//! recorded 4 s walk (CoM task, swing-foot equalities, support phases), replayed from a
//! fresh balancer each pass. The `*_clarabel_every_step` twins are the baseline: the
//! same replays with `unconstrained_first = false`, so clarabel runs on steps where no
//! row binds too.

use std::time::{Duration, Instant};

use ambit_balance::{BalanceRecording, Balancer, HulaRunConfig, WalkRunConfig};
use criterion::{Criterion, criterion_group, criterion_main};

fn qp(c: &mut Criterion) {
    let hula =
        BalanceRecording::hula_hoop(&HulaRunConfig::default()).expect("record the hula-hoop");
    let mut hula_base = hula.clone();
    hula_base.config.unconstrained_first = false;
    let walk = BalanceRecording::walk(&WalkRunConfig::default()).expect("record the walk");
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

/// A fresh balancer of `rec` with its QP built on the first posture (the one-off setup
/// outside the timed region).
fn started(rec: &BalanceRecording) -> Balancer {
    let mut b = rec.new_balancer().expect("balancer");
    b.start(&rec.periods[0].q, rec.config.dt_s).expect("QP");
    b
}

fn hula_bench(g: &mut Group<'_>, name: &str, rec: &BalanceRecording) {
    g.bench_function(name, |b| {
        let mut balancer = started(rec);
        let mut i = 0usize;
        b.iter(|| {
            // Replay in order (the working set carries over between steps); the path
            // ends where it started, so wrapping around is a continuous motion.
            let p = &rec.periods[i % rec.periods.len()];
            i += 1;
            let out = balancer.step(&p.q, p.command(), rec.config.dt_s);
            let step = out.expect("step").expect("a command").step;
            assert!(step.velocity[0].is_finite());
            step.iterations
        })
    });
}

fn walk_bench(g: &mut Group<'_>, name: &str, walk: &BalanceRecording) {
    g.bench_function(name, |b| {
        b.iter_custom(|iters| {
            // The walk does not end where it started: each pass replays it in order from a
            // fresh balancer, built outside the timed region.
            let mut total = Duration::ZERO;
            let mut balancer = started(walk);
            let mut i = 0usize;
            for _ in 0..iters {
                if i == walk.periods.len() {
                    balancer = started(walk);
                    i = 0;
                }
                let p = &walk.periods[i];
                i += 1;
                let start = Instant::now();
                let out = balancer.step(&p.q, p.command(), walk.config.dt_s);
                total += start.elapsed();
                let step = out.expect("step").expect("a command").step;
                assert!(step.velocity[0].is_finite());
            }
            total
        })
    });
}

criterion_group!(benches, qp);
criterion_main!(benches);
