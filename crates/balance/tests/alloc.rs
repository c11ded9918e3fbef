//! Allocation budget of the balancer hot path, counted by a counting global allocator.
//!
//! Our code allocates nothing per solve after the first. clarabel 0.11 by itself
//! allocates once per `solve()` (its timer tree: `reset_timer("solve")` drops the nested
//! sub-timer maps, rebuilt on the next solve); `park_timers` (a root timer started once
//! through clarabel's public `timers` API) removes that, so the balancer's budget is 0,
//! standing (hula-hoop) and walking (swing feet, contact changes, CoM task) alike. The
//! bare-clarabel case pins the upstream behaviour and the workaround's effect.

use ambit_balance::{
    HulaRecording, HulaRunConfig, RecordedStep, WalkRecording, WalkRunConfig, park_timers,
};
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
    let hula = HulaRecording::record(&HulaRunConfig::default()).unwrap();
    balancer_allocates_nothing_after_the_first_solve(&hula.steps, hula.new_balancer().unwrap());
    let walk = WalkRecording::record(&WalkRunConfig::default()).unwrap();
    balancer_allocates_nothing_after_the_first_solve(&walk.steps, walk.new_balancer().unwrap());
    bare_clarabel_allocates_once_per_solve_unless_its_timers_are_parked();
}

fn balancer_allocates_nothing_after_the_first_solve(
    steps: &[RecordedStep],
    mut qp: ambit_balance::BalanceQp,
) {
    let first = &steps[0];
    qp.solve(&first.base, &first.q, &first.target).unwrap();
    for s in &steps[1..] {
        let region = Region::new(&INSTRUMENTED_SYSTEM);
        let step = qp.solve(&s.base, &s.q, &s.target).unwrap();
        let solves = step.solves;
        let n = region.change().allocations;
        assert_eq!(
            n, 0,
            "{n} allocations in a step of {solves} clarabel solves"
        );
    }
}

fn bare_clarabel_allocates_once_per_solve_unless_its_timers_are_parked() {
    let p = CscMatrix::new(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]);
    let a = CscMatrix::new(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]);
    let settings = DefaultSettingsBuilder::<f64>::default()
        .verbose(false)
        .presolve_enable(false)
        .build()
        .unwrap();
    let cones = [SupportedConeT::NonnegativeConeT(2)];
    let q = vec![2.0, -1.0];
    let mut answers = Vec::new();
    for parked in [false, true] {
        let mut s = DefaultSolver::new(&p, &[1.0, -1.0], &a, &[1.0, 1.0], &cones, settings.clone())
            .unwrap();
        if parked {
            park_timers(&mut s);
        }
        s.solve();
        for _ in 0..3 {
            let region = Region::new(&INSTRUMENTED_SYSTEM);
            s.update_q(&q).unwrap();
            s.solve();
            assert_eq!(region.change().allocations, usize::from(!parked));
            // min 1/2 |x|^2 + q'x s.t. x <= 1 (A = I, b = 1, s >= 0) is x = -q = (-2, 1),
            // on the bound in x_1 (interior point: within the default tolerances).
            let x = &s.solution.x;
            assert!(
                (x[0] + 2.0).abs() < 1e-4 && (x[1] - 1.0).abs() < 1e-4,
                "{x:?}"
            );
        }
        answers.push(s.solution.x.clone());
    }
    // Parking the timers changes no arithmetic: the same iterates, bit for bit.
    assert_eq!(answers[0], answers[1]);
}
