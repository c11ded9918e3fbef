//! Allocation budget of the balancer hot path, counted by a counting global allocator.
//!
//! Our code allocates nothing per solve after the first. clarabel 0.11 itself allocates
//! once per `solve()` (its timer tree: `reset_timer("solve")` clears a nested HashMap of
//! sub-timers, which is rebuilt on the next solve); the second test pins that upstream
//! behaviour so the budget here can be tightened to 0 when clarabel stops doing it.

use ambit_actors::balance::{HulaRecording, HulaRunConfig};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

// One test per concern, run one after another inside a single #[test] so no other test
// thread allocates while a region is open.
#[test]
fn allocation_budget() {
    balancer_allocates_only_clarabels_timer_after_the_first_solve();
    bare_clarabel_solve_allocates_once();
}

fn balancer_allocates_only_clarabels_timer_after_the_first_solve() {
    let rec = HulaRecording::record(&HulaRunConfig::default()).unwrap();
    let mut qp = rec.new_balancer().unwrap();
    let first = &rec.steps[0];
    qp.solve(&first.base, &first.q, &first.target).unwrap();
    let mut worst = 0;
    let mut total = 0;
    for s in &rec.steps[1..] {
        let region = Region::new(&INSTRUMENTED_SYSTEM);
        let step = qp.solve(&s.base, &s.q, &s.target).unwrap();
        let solves = step.solves as usize;
        let n = region.change().allocations;
        // clarabel's one allocation per solve() call (re-solves included), nothing else.
        assert!(n <= solves, "{n} allocations for {solves} clarabel solves");
        worst = worst.max(n);
        total += n;
    }
    assert!(
        worst >= 1,
        "if clarabel stopped allocating, tighten this budget to 0"
    );
    assert!(total <= rec.steps.len() - 1 + 10);
}

fn bare_clarabel_solve_allocates_once() {
    let p = CscMatrix::new(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]);
    let a = CscMatrix::new(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]);
    let settings = DefaultSettingsBuilder::<f64>::default()
        .verbose(false)
        .presolve_enable(false)
        .build()
        .unwrap();
    let cones = [SupportedConeT::NonnegativeConeT(2)];
    let mut s = DefaultSolver::new(&p, &[1.0, -1.0], &a, &[1.0, 1.0], &cones, settings).unwrap();
    s.solve();
    let q = vec![2.0, -1.0];
    for _ in 0..3 {
        let region = Region::new(&INSTRUMENTED_SYSTEM);
        s.update_q(&q).unwrap();
        s.solve();
        assert_eq!(region.change().allocations, 1);
    }
}
