//! One FQL(lambda) step (fire the partition at x', V(x'), delta, q update over the rules
//! with nonzero traces, per-rule epsilon-greedy choice, global action, trace update):
//! 81 rules x 2 actions (4 inputs x 3 terms) and 25 rules x 7 actions (2 inputs x 5
//! terms). Target <= 2 us. States cycle through 4096 pre-drawn points so the active
//! rules and the trace set change as in a real run.

use std::hint::black_box;

use ambit_learn::trainer::seeded_rng;
use ambit_learn::{Exploration, Fql, FqlConfig, FuzzyPartition, InputTerms, TraceKind, Transition};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::Rng;

fn learner(inputs: usize, terms: usize, actions: usize, trace: TraceKind) -> Fql {
    let p = FuzzyPartition::new(
        (0..inputs)
            .map(|d| InputTerms::uniform(format!("x{d}"), -1.0, 1.0, terms))
            .collect(),
    )
    .unwrap();
    let values: Vec<f64> = (0..actions)
        .map(|j| j as f64 - (actions as f64 - 1.0) / 2.0)
        .collect();
    let cfg = FqlConfig {
        gamma: 0.99,
        beta: 0.1,
        lambda: 0.9,
        trace,
        exploration: Exploration::EpsilonGreedy {
            epsilon: 0.1,
            decay: 1.0,
            min: 0.1,
        },
        initial_q: 1.0,
        trace_cutoff: 1e-6,
    };
    Fql::new(p, &values, cfg).unwrap()
}

fn bench_case(
    c: &mut Criterion,
    name: &str,
    inputs: usize,
    terms: usize,
    actions: usize,
    trace: TraceKind,
) {
    let mut fql = learner(inputs, terms, actions, trace);
    let mut rng = seeded_rng(7);
    // A smooth random walk in [-1.2, 1.2]^n (outside the last peaks too).
    let mut x = vec![0.0; inputs];
    let states: Vec<Vec<f64>> = (0..4096)
        .map(|_| {
            for v in &mut x {
                *v = (*v + rng.random_range(-0.1..0.1f64)).clamp(-1.2, 1.2);
            }
            x.clone()
        })
        .collect();
    fql.begin(&states[0], &mut rng).unwrap();
    // Warm up so the trace set reaches its steady size.
    for k in 1..2000 {
        fql.step(0.5, &states[k % 4096], Transition::Continue, &mut rng)
            .unwrap();
    }
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = (k + 1) % 4096;
            let r = fql
                .step(
                    black_box(0.5),
                    black_box(&states[k]),
                    Transition::Continue,
                    &mut rng,
                )
                .unwrap();
            black_box(r.action)
        })
    });
}

fn fql_step(c: &mut Criterion) {
    bench_case(
        c,
        "fql_step/81x2/accumulating",
        4,
        3,
        2,
        TraceKind::Accumulating,
    );
    bench_case(
        c,
        "fql_step/25x7/accumulating",
        2,
        5,
        7,
        TraceKind::Accumulating,
    );
    bench_case(c, "fql_step/25x7/replacing", 2, 5, 7, TraceKind::Replacing);
}

criterion_group!(benches, fql_step);
criterion_main!(benches);
