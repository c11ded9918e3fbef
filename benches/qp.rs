//! The balancer QP (NAO H25, 29 unknowns -> 17 after eliminating the fixed feet) over a
//! recorded closed-loop hula-hoop: `BalanceQp::solve` per control step (kinematics,
//! null space, assembly, clarabel). The same measurement with allocation counts is
//! `ambit bench qp --json`.

use ambit_actors::balance::{HulaRecording, HulaRunConfig};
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
    g.finish();
}

criterion_group!(benches, qp);
criterion_main!(benches);
