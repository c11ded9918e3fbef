//! Allocation budget of the balancer hot path, counted by a counting global allocator.
//!
//! Our code allocates nothing per period after the first: `Balancer::step`, what
//! `balance.qp` runs each tick (goal, secant, base estimate, QP solve, commanded joints,
//! statistics and the LfD torso path). clarabel 0.11 by itself allocates once per
//! `solve()` (its timer tree: `reset_timer("solve")` drops the nested sub-timer maps,
//! rebuilt on the next solve); `park_timers` (a root timer started once through
//! clarabel's public `timers` API) removes that, so the balancer's budget is 0, standing
//! (hula-hoop) and walking (swing feet, contact changes, CoM task) alike. The
//! bare-clarabel case pins the upstream behaviour and the workaround's effect.

use ambit_balance::{BalanceRecording, HulaRunConfig, WalkRunConfig, park_timers};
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
    let hula = BalanceRecording::hula_hoop(&HulaRunConfig::default()).unwrap();
    balancer_allocates_nothing_after_the_first_period(&hula);
    let walk = BalanceRecording::walk(&WalkRunConfig::default()).unwrap();
    balancer_allocates_nothing_after_the_first_period(&walk);
    bare_clarabel_allocates_once_per_solve_unless_its_timers_are_parked();
}

fn balancer_allocates_nothing_after_the_first_period(rec: &BalanceRecording) {
    let dt = rec.config.dt_s;
    let periods = &rec.periods;
    // The torso path recorded too, as the hula-hoop manifest has it.
    let mut balancer = rec.new_balancer().unwrap().with_torso_paths(periods.len());
    balancer
        .step(&periods[0].q, periods[0].command(), dt)
        .unwrap();
    for p in &periods[1..] {
        let region = Region::new(&INSTRUMENTED_SYSTEM);
        let out = balancer.step(&p.q, p.command(), dt).unwrap().unwrap();
        let solves = out.step.solves;
        let n = region.change().allocations;
        assert_eq!(
            n, 0,
            "{n} allocations in a period of {solves} clarabel solves"
        );
    }
    assert_eq!(balancer.stats().solves, periods.len() as u64);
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
