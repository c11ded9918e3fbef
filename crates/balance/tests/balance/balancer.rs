//! `Balancer`, the controller `balance.qp` runs: a replay of a recorded walk gives its QP
//! exactly the recorded inputs (so the benches time what ran), refused postures and
//! targets are counted without disturbing the command, and safe mode holds a
//! double-support stance.

use ambit_balance::{BalanceCommand, BalanceRecording, WalkRunConfig};

fn walk(seconds: f64) -> BalanceRecording {
    BalanceRecording::walk(&WalkRunConfig {
        seconds,
        ..WalkRunConfig::default()
    })
    .unwrap()
}

#[test]
fn a_replay_repeats_the_recorded_qp_inputs_bit_for_bit() {
    let rec = walk(2.0);
    let mut b = rec.new_balancer().unwrap();
    for (p, s) in rec.periods.iter().zip(&rec.steps) {
        let out = b.step(&p.q, p.command(), rec.config.dt_s).unwrap();
        assert!(out.is_some());
        assert_eq!(b.base(), &s.base);
        assert_eq!(b.qp_target(), &s.target);
    }
    let st = b.stats();
    assert_eq!(st.solves, rec.periods.len() as u64);
    assert_eq!((st.refused_inputs, st.solve_errors), (0, 0));
    // The walk swings its feet and sets them down again.
    assert!(st.single_support_ticks > 20 && st.touchdowns >= 2, "{st:?}");
}

#[test]
fn refused_postures_and_targets_are_counted() {
    let rec = walk(0.4);
    let dt = rec.config.dt_s;
    let mut b = rec.new_balancer().unwrap();
    let (p0, p1) = (&rec.periods[0], &rec.periods[1]);
    b.step(&p0.q, p0.command(), dt).unwrap().unwrap();
    let mut nan = p1.q.clone();
    nan[3] = f64::NAN;
    assert!(b.step(&nan, p1.command(), dt).unwrap().is_none());
    assert_eq!((b.stats().refused_inputs, b.stats().solves), (1, 1));
    // A target with a NaN is refused; the balancer keeps to the goal due.
    let mut bad = p1.target.unwrap();
    bad.com.x = f64::NAN;
    let out = b
        .step(&p1.q, BalanceCommand::Follow(Some(&bad)), dt)
        .unwrap();
    assert!(out.unwrap().velocities.iter().all(|v| v.is_finite()));
    assert_eq!((b.stats().refused_inputs, b.stats().solves), (2, 2));
    assert!(b.step(&p1.q[1..], p1.command(), dt).is_err());
}

#[test]
fn safe_mode_holds_both_feet_down() {
    let rec = walk(1.0);
    let dt = rec.config.dt_s;
    let mut b = rec.new_balancer().unwrap();
    for p in &rec.periods {
        b.step(&p.q, p.command(), dt).unwrap().unwrap();
    }
    // The body holds the last posture while the balancer asks for its stance.
    let q = &rec.periods.last().unwrap().q;
    for i in 0..10 {
        let out = b.step(q, BalanceCommand::SafeStance, dt).unwrap().unwrap();
        assert!(out.safe_mode);
        // The first period still scores the last walking command; then nothing is due.
        if i > 0 {
            assert_eq!((out.torso_error_m, out.torso_error_rad), (0.0, 0.0));
        }
    }
    let s = b.summary();
    assert_eq!(s.safe_mode_ticks, 10);
    assert_eq!(s.last_stance, [true, true]);
    assert!(s.safe_stance_error_m < 0.01, "{s:?}");
}
