//! The balancer's unconstrained path (`BalanceConfig::unconstrained_first`, on by
//! default) against clarabel on every step: the same inputs (recorded walk and
//! hula-hoop, and the walk with its CoM target pushed past the soles so that rows
//! bind) through two balancers give the same velocities, both meet the KKT conditions,
//! and both paths are taken where they should be.

use ambit_balance::{
    BalanceQp, BalanceRecording, BalanceStatus, HulaRunConfig, RecordedStep, WalkRunConfig,
};
use nalgebra::Vector3;

/// Largest velocity difference allowed between the paths, m/s or rad/s. clarabel stops
/// at a 1e-8 duality gap, so its multipliers of inactive rows are ~1e-8 rather than 0,
/// which moves its answer by about that over the smallest curvature of `P` (the 1e-4
/// posture and damping weights).
const SAME: f64 = 1e-5;

struct Outcome {
    steps: usize,
    unconstrained: usize,
    /// Steps where a bound was active (status `TaskLimited`).
    limited: usize,
    worst_diff: f64,
}

fn compare(steps: &[RecordedStep], mut fast: BalanceQp, mut exact: BalanceQp) -> Outcome {
    assert!(fast.config().unconstrained_first && !exact.config().unconstrained_first);
    let mut out = Outcome {
        steps: steps.len(),
        unconstrained: 0,
        limited: 0,
        worst_diff: 0.0,
    };
    for (i, s) in steps.iter().enumerate() {
        let a = fast.solve(&s.base, &s.q, &s.target).unwrap().clone();
        let kkt = fast.last_kkt();
        assert!(kkt.worst() < 1e-6, "step {i}, unconstrained path: {kkt:?}");
        let b = exact.solve(&s.base, &s.q, &s.target).unwrap().clone();
        let kkt = exact.last_kkt();
        assert!(kkt.worst() < 1e-6, "step {i}, clarabel: {kkt:?}");
        assert_eq!(a.status, b.status, "step {i}");
        out.unconstrained += usize::from(a.unconstrained);
        out.limited += usize::from(a.status == BalanceStatus::TaskLimited);
        let d = (&a.velocity - &b.velocity).amax();
        out.worst_diff = out.worst_diff.max(d);
    }
    out
}

fn walk_pair(rec: &BalanceRecording) -> (BalanceQp, BalanceQp) {
    let mut exact = rec.clone();
    exact.config.unconstrained_first = false;
    (rec.new_qp().unwrap(), exact.new_qp().unwrap())
}

#[test]
fn hula_hoop_is_solved_without_clarabel_and_identically() {
    let rec = BalanceRecording::hula_hoop(&HulaRunConfig::default()).unwrap();
    let mut exact = rec.clone();
    exact.config.unconstrained_first = false;
    let o = compare(&rec.steps, rec.new_qp().unwrap(), exact.new_qp().unwrap());
    // Standing with a few mm torso motion: nothing binds.
    assert_eq!(o.unconstrained, o.steps);
    assert!(o.worst_diff < SAME, "{}", o.worst_diff);
}

#[test]
fn walking_takes_both_paths_and_they_agree() {
    let rec = BalanceRecording::walk(&WalkRunConfig::default()).unwrap();
    let (fast, exact) = walk_pair(&rec);
    let o = compare(&rec.steps, fast, exact);
    assert!(o.worst_diff < SAME, "{}", o.worst_diff);
    // Most walking steps bind nothing; the CoM rows bind near lift-off and touchdown.
    assert!(
        o.unconstrained * 10 >= o.steps * 8,
        "{} of {}",
        o.unconstrained,
        o.steps
    );
    assert!(o.unconstrained < o.steps, "no step needed clarabel");

    // The CoM target 6 cm to the side and tasks allowed 3 m/s (6 cm a step): the CoM
    // rows stop the CoM at the soles' edge, and fast joints reach their velocity limits.
    let mut pushed = rec.clone();
    pushed.config.max_task_linear_m_s = 3.0;
    for s in &mut pushed.steps {
        if let Some(c) = s.target.com.as_mut() {
            c.position += Vector3::new(0.0, 0.06, 0.0);
        }
    }
    let (fast, exact) = walk_pair(&pushed);
    let o = compare(&pushed.steps, fast, exact);
    assert!(o.worst_diff < SAME, "{}", o.worst_diff);
    assert!(
        o.unconstrained * 2 < o.steps,
        "{} of {} unconstrained with the CoM pushed out",
        o.unconstrained,
        o.steps
    );
    // ... and there the rows bind: the answers compared above are constrained optima.
    assert!(
        o.limited * 2 > o.steps,
        "{} of {} limited",
        o.limited,
        o.steps
    );
}
