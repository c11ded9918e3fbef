//! Tabular Q-learning on the paper's six rooms against the converged Q of Fig. 3
//! (gamma 0.8), by exact value iteration and by learning from episodes.

#![allow(clippy::needless_range_loop)] // (s, a) indexes read as the paper writes them

use ambit_learn::six_rooms::{SIX_ROOMS_GOAL, SIX_ROOMS_R};
use ambit_learn::{Environment, QConfig, QLearner, SixRooms, q_value_iteration};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The paper's converged Q (rows s0..s5), from the oracle README.
const Q_STAR: [[f64; 6]; 6] = [
    [0.0, 0.0, 0.0, 0.0, 400.0, 0.0],
    [0.0, 0.0, 0.0, 320.0, 0.0, 500.0],
    [0.0, 0.0, 0.0, 320.0, 0.0, 0.0],
    [0.0, 400.0, 256.0, 0.0, 400.0, 0.0],
    [320.0, 0.0, 0.0, 320.0, 0.0, 500.0],
    [0.0, 400.0, 0.0, 0.0, 400.0, 500.0],
];

fn model(s: usize, a: usize) -> Option<(usize, f64)> {
    SixRooms::allowed(s, a).then(|| (a, SIX_ROOMS_R[s][a]))
}

fn learn(seed: u64, episodes: usize) -> QLearner {
    let config = QConfig {
        alpha: 1.0,
        gamma: 0.8,
        epsilon: 1.0,
        epsilon_decay: 1.0,
        epsilon_min: 0.0,
    };
    let mut q = QLearner::new(6, 6, config)
        .unwrap()
        .with_mask(SixRooms::allowed)
        .unwrap();
    let mut env = SixRooms::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    env.reset(Some(seed));
    for _ in 0..episodes {
        q.run_episode(&mut env, None, &mut rng).unwrap();
    }
    q
}

#[test]
fn value_iteration_gives_the_paper_q() {
    let (q, iters) = q_value_iteration(6, 6, model, 0.8, 1e-12, 10_000);
    assert!(iters > 10 && iters < 10_000);
    for s in 0..6 {
        for a in 0..6 {
            assert!(
                (q[s * 6 + a] - Q_STAR[s][a]).abs() < 1e-9,
                "Q[{s}][{a}] = {}",
                q[s * 6 + a]
            );
        }
    }
}

#[test]
fn episodes_converge_to_the_paper_q() {
    let q = learn(7, 5000);
    for s in 0..6 {
        for a in 0..6 {
            assert!(
                (q.q_value(s, a) - Q_STAR[s][a]).abs() < 1e-6,
                "Q[{s}][{a}] = {}",
                q.q_value(s, a)
            );
        }
    }
    // Normalised to 100 as the paper prints it.
    let max = q.q().iter().copied().fold(0.0, f64::max);
    assert!((q.q_value(3, 2) / max * 100.0 - 51.2).abs() < 1e-6);
    // Greedy path from room 2; state 3 ties between 1 and 4, the lowest index wins.
    let path = q.greedy_path(2, SIX_ROOMS_GOAL, 10, |_, a| a).unwrap();
    assert_eq!(path, vec![2, 3, 1, 5]);
    assert_eq!(q.greedy(3).unwrap().0, 1);
    assert_eq!(q.episodes(), 5000);
}

#[test]
fn learning_with_a_small_rate_and_decay_is_seeded_and_reproducible() {
    let config = QConfig {
        alpha: 0.5,
        gamma: 0.8,
        epsilon: 1.0,
        epsilon_decay: 0.999,
        epsilon_min: 0.1,
    };
    let run = |seed| {
        let mut q = QLearner::new(6, 6, config.clone())
            .unwrap()
            .with_mask(SixRooms::allowed)
            .unwrap();
        let mut env = SixRooms::default();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut eps = Vec::new();
        for k in 0..3000 {
            eps.push(q.run_episode(&mut env, Some(k), &mut rng).unwrap());
        }
        (q, eps)
    };
    let (a, ea) = run(11);
    let (b, eb) = run(11);
    assert_eq!(a.q(), b.q());
    assert_eq!(ea, eb);
    assert!((a.epsilon() - (0.999f64.powi(3000)).max(0.1)).abs() < 1e-12);
    // Still converges (deterministic MDP, alpha 0.5) to the same greedy policy.
    for s in 0..5 {
        let (act, v) = a.greedy(s).unwrap();
        let best = (0..6).map(|x| Q_STAR[s][x]).fold(0.0, f64::max);
        assert!(
            (Q_STAR[s][act] - best).abs() < 1e-9 && (v - best).abs() < 1e-3,
            "room {s}"
        );
    }
    assert!(
        QLearner::new(
            6,
            6,
            QConfig {
                alpha: 0.0,
                ..config
            }
        )
        .is_err()
    );
}
