//! Criterion tracking on hand-built outcome sequences.

use ambit_come_to_me::{Condition, CriterionTracker, EpisodeOutcome, Termination};

fn outcome(index: u64, termination: Termination, time_s: f64, limit_s: f64) -> EpisodeOutcome {
    EpisodeOutcome {
        index,
        condition: Condition::Context,
        moving_human: false,
        termination,
        time_s,
        optimal_s: 10.0,
        time_limit_s: limit_s,
        return_sum: 0.0,
        steps: 0,
        walked_m: 0.0,
        final_distance_m: 0.0,
        final_bearing_rad: 0.0,
        odometry_error_m: 0.0,
    }
}

const S: (Termination, f64) = (Termination::Reached, 12.0); // in time (limit 17)
const LATE: (Termination, f64) = (Termination::Reached, 20.0);
const T: (Termination, f64) = (Termination::Timeout, 60.0);
const F: (Termination, f64) = (Termination::Fell, 3.0);

fn track(seq: &[(Termination, f64)]) -> CriterionTracker {
    let mut t = CriterionTracker::new(20, 0.9, 50);
    for (i, &(term, time)) in seq.iter().enumerate() {
        t.push(outcome(i as u64, term, time, 17.0));
    }
    t
}

#[test]
fn criterion_is_the_first_window_at_ninety_percent() {
    // 3 failures then 19 successes: window at 20 holds 17/20, at 21 holds 18/20.
    let mut seq = vec![T, T, T];
    seq.extend([S; 19]);
    let r = track(&seq).report();
    assert_eq!(r.episodes_to_criterion, Some(21));
    assert_eq!(r.episodes_to_criterion_success_only, Some(21));
    assert_eq!(r.successes, 19);
    // Fewer than 20 episodes never meet it.
    assert_eq!(track(&[S; 19]).report().episodes_to_criterion, None);
    assert_eq!(track(&[S; 20]).report().episodes_to_criterion, Some(20));
}

#[test]
fn late_arrivals_count_only_for_the_success_only_criterion() {
    let mut seq = vec![S; 10];
    seq.extend([LATE; 10]);
    let r = track(&seq).report();
    assert_eq!(r.episodes_to_criterion, None);
    assert_eq!(r.episodes_to_criterion_success_only, Some(20));
    assert_eq!((r.successes, r.successes_only), (10, 20));
    assert!((r.final_success_rate - 0.5).abs() < 1e-12);
    assert!((r.final_success_only_rate - 1.0).abs() < 1e-12);
    // Mean time to goal and ratio over in-time successes only: 12 s, 12/10.
    assert!((r.mean_time_to_goal_s.unwrap() - 12.0).abs() < 1e-12);
    assert!((r.time_to_goal_over_optimal.unwrap() - 1.2).abs() < 1e-12);
}

#[test]
fn falls_are_counted_before_and_after_the_criterion() {
    let mut seq = vec![F, S, S];
    seq.extend([S; 18]);
    seq.extend([F, S, F]);
    let t = track(&seq);
    let r = t.report();
    // Window ending at episode 20 (indices 0..19): 1 fall, 19 successes -> 0.95.
    assert_eq!(r.episodes_to_criterion, Some(20));
    assert_eq!(r.falls, 3);
    assert_eq!(r.falls_after_criterion, 2);
    assert_eq!(r.episodes, 24);
    assert!((r.sim_seconds - (3.0 * 3.0 + 21.0 * 12.0)).abs() < 1e-9);
    // Final window is shorter than 50: all 24 episodes, 21 successes.
    assert!((r.final_success_rate - 21.0 / 24.0).abs() < 1e-12);
    assert!((t.window_success_rate() - 18.0 / 20.0).abs() < 1e-12);
}

#[test]
fn final_success_rate_splits_static_and_walking_humans() {
    // 60 episodes; the final 50 are indices 10..59. Odd indices have a walking human;
    // every walking-human episode in the window from index 40 on is late.
    let mut t = CriterionTracker::new(20, 0.9, 50);
    for i in 0..60u64 {
        let moving = i % 2 == 1;
        let (term, time) = if moving && i >= 40 { LATE } else { S };
        let mut o = outcome(i, term, time, 17.0);
        o.moving_human = moving;
        t.push(o);
    }
    let r = t.report();
    // Window: 25 static, all successes; 25 walking, 15 in time (11..39) and 10 late.
    assert_eq!(r.final_success_rate_static, Some(1.0));
    assert!((r.final_success_rate_moving.unwrap() - 15.0 / 25.0).abs() < 1e-12);
    assert!((r.final_success_rate - 40.0 / 50.0).abs() < 1e-12);
    // A window without walking humans has no walking-human rate.
    assert_eq!(track(&[S; 30]).report().final_success_rate_moving, None);
}
