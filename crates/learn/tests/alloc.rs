//! The FQL(lambda) step allocates nothing after set-up, counted by a wrapping global
//! allocator. `harness = false` (root Cargo.toml): libtest's own threads allocate now
//! and then, which a global counter would see; a plain `main` has no other thread.

use ambit_learn::trainer::seeded_rng;
use ambit_learn::{Exploration, Fql, FqlConfig, FuzzyPartition, InputTerms, TraceKind, Transition};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn main() {
    for (trace, exploration) in [
        (
            TraceKind::Accumulating,
            Exploration::EpsilonGreedy {
                epsilon: 0.2,
                decay: 0.9,
                min: 0.0,
            },
        ),
        (
            TraceKind::Replacing,
            Exploration::Directed {
                theta: 1.0,
                noise: 0.1,
            },
        ),
    ] {
        let p = FuzzyPartition::new(
            (0..4)
                .map(|d| InputTerms::uniform(format!("x{d}"), -1.0, 1.0, 3))
                .collect(),
        )
        .unwrap();
        let cfg = FqlConfig {
            trace,
            exploration,
            ..FqlConfig::default()
        };
        let mut fql = Fql::new(p.clone(), &[-1.0, 1.0], cfg).unwrap();
        let mut engine_firing = p.firing_buffer();
        let mut rng = seeded_rng(1);
        let xs: Vec<[f64; 4]> = (0..500)
            .map(|k| {
                [
                    (k as f64 * 0.01).sin(),
                    (k as f64 * 0.02).cos(),
                    0.3,
                    -0.7 + k as f64 * 0.003,
                ]
            })
            .collect();

        let mut total = 0.0;
        let region = Region::new(GLOBAL);
        for episode in 0..3 {
            fql.begin(&xs[0], &mut rng).unwrap();
            for (k, x) in xs.iter().enumerate().skip(1) {
                let end = if k == xs.len() - 1 {
                    Transition::Terminated
                } else {
                    Transition::Continue
                };
                let s = if k % 2 == 0 {
                    fql.step(1.0, x, end, &mut rng).unwrap()
                } else {
                    // The engine-fed path.
                    p.fire(x, &mut engine_firing).unwrap();
                    fql.step_firing(1.0, &engine_firing, end, &mut rng).unwrap()
                };
                total += s.delta;
            }
            fql.end_episode();
            assert_eq!(fql.episodes(), episode + 1);
        }
        let stats = region.change();
        assert!(total.is_finite());
        assert_eq!(
            (stats.allocations, stats.reallocations),
            (0, 0),
            "{trace:?}: {stats:?}"
        );
        eprintln!(
            "learning_alloc: {trace:?}: {} steps, 0 allocations",
            3 * (xs.len() - 1)
        );
    }
}
