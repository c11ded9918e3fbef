//! Environments against outside numbers: every row of Gymnasium 1.4.0's CartPole-v1
//! transitions (tests/fixtures/cartpole_v1_steps.csv), Pendulum-v1 steps computed by hand
//! from Gymnasium's formulas, and the six rooms of the paper's Fig. 3.

use ambit_learn::{CartPole, EnvError, Environment, Pendulum, SixRooms, Space};

fn fixture_rows() -> Vec<Vec<f64>> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/cartpole_v1_steps.csv"
    );
    let text = std::fs::read_to_string(path).expect("fixture present");
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    assert_eq!(
        header,
        "x,x_dot,theta,theta_dot,action,next_x,next_x_dot,next_theta,next_theta_dot,terminated"
    );
    lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().expect("number"))
                .collect()
        })
        .collect()
}

#[test]
fn cartpole_matches_every_gymnasium_row() {
    let rows = fixture_rows();
    assert_eq!(rows.len(), 200);
    let mut env = CartPole::new();
    let mut terminated_rows = 0;
    for (k, r) in rows.iter().enumerate() {
        env.set_state([r[0], r[1], r[2], r[3]]).unwrap();
        let step = env.step(r[4] as usize).unwrap();
        for d in 0..4 {
            let err = (step.observation[d] - r[5 + d]).abs();
            assert!(
                err <= 1e-6,
                "row {k} dim {d}: {} vs {} (err {err})",
                step.observation[d],
                r[5 + d]
            );
        }
        assert_eq!(step.terminated, r[9] == 1.0, "row {k} terminated");
        assert_eq!(step.reward, 1.0);
        terminated_rows += step.terminated as usize;
    }
    assert_eq!(terminated_rows, 8);
}

#[test]
fn cartpole_truncates_at_500_and_refuses_bad_use() {
    let mut env = CartPole::new();
    assert!(matches!(env.step(0), Err(EnvError::NeedsReset { .. })));
    let obs = env.reset(Some(3));
    assert!(obs.iter().all(|v| v.abs() <= 0.05));
    assert!(matches!(env.step(2), Err(EnvError::InvalidAction { .. })));
    assert_eq!(env.action_space(), Space::Discrete { n: 2 });
    // Balance by a hand-made PD law until the time limit.
    let mut x = obs;
    for t in 1..=500 {
        let a = usize::from(x[2] + 0.5 * x[3] + 0.01 * x[0] + 0.1 * x[1] > 0.0);
        let s = env.step(a).unwrap();
        assert!(!s.terminated, "fell at step {t}");
        assert_eq!(s.truncated, t == 500);
        x = s.observation;
    }
    assert!(matches!(env.step(0), Err(EnvError::NeedsReset { .. })));
    // Same seed, same start.
    assert_eq!(env.reset(Some(3)), obs);
}

#[test]
fn pendulum_matches_hand_computed_steps() {
    let mut env = Pendulum::new();
    env.set_state(0.5, 0.2).unwrap();
    let s = env.step(1.0).unwrap();
    let (th, thd) = env.state();
    assert!((th - 0.5354784576976577).abs() < 1e-12);
    assert!((thd - 0.7095691539531523).abs() < 1e-12);
    assert!((s.reward + 0.255).abs() < 1e-12);
    assert!((s.observation[0] - th.cos()).abs() < 1e-6);
    // Torque clipped to -2 N m; speed under the 8 rad/s clip.
    env.set_state(3.0, 7.9).unwrap();
    let s = env.step(-5.0).unwrap();
    let (th, thd) = env.state();
    assert!((th - 3.385292000302245).abs() < 1e-12);
    assert!((thd - 7.705840006044901).abs() < 1e-12);
    assert!((s.reward + 15.245).abs() < 1e-12);
    assert!(matches!(
        env.step(f64::NAN),
        Err(EnvError::InvalidAction { .. })
    ));
    // 200-step time limit, never terminated.
    env.reset(Some(1));
    for t in 1..=200 {
        let s = env.step(0.0).unwrap();
        assert!(!s.terminated);
        assert_eq!(s.truncated, t == 200);
    }
}

#[test]
fn six_rooms_follow_fig3() {
    let mut env = SixRooms::default();
    env.reset_to(2).unwrap();
    assert!(matches!(env.step(0), Err(EnvError::InvalidAction { .. })));
    let s = env.step(3).unwrap();
    assert_eq!((s.observation, s.reward, s.done()), (3, 0.0, false));
    let s = env.step(1).unwrap();
    assert_eq!((s.observation, s.reward), (1, 0.0));
    let s = env.step(5).unwrap();
    assert_eq!(
        (s.observation, s.reward, s.terminated, s.truncated),
        (5, 100.0, false, true)
    );
    assert!(env.reset_to(6).is_err());
    // Random starts cover every room, the goal included.
    let mut seen = [false; 6];
    for k in 0..200 {
        seen[env.reset(Some(k))] = true;
    }
    assert!(seen.iter().all(|&b| b));
}
