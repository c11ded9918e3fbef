//! The paper's six-room toy problem (Fig. 1-3) solved by tabular Q-learning (eq. 5,
//! gamma 0.8, alpha 1, random exploration): prints the converged Q raw and normalised to
//! 100, and the greedy path from every room.
//!
//! `cargo run --release --example q_toy`

use ambit_learn::six_rooms::{SIX_ROOMS_GOAL, SIX_ROOMS_R};
use ambit_learn::{Environment, QConfig, QLearner, SixRooms, q_value_iteration};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn print_matrix(title: &str, q: &[f64], scale: f64) {
    println!("{title}");
    println!("        a0      a1      a2      a3      a4      a5");
    for s in 0..6 {
        let row: Vec<String> = (0..6)
            .map(|a| format!("{:7.1}", q[s * 6 + a] * scale))
            .collect();
        println!("s{s} [{}]", row.join(" "));
    }
}

fn main() {
    let config = QConfig {
        alpha: 1.0,
        gamma: 0.8,
        epsilon: 1.0,
        epsilon_decay: 1.0,
        epsilon_min: 0.0,
    };
    let mut q = QLearner::new(6, 6, config)
        .and_then(|q| q.with_mask(SixRooms::allowed))
        .expect("valid config");
    let mut env = SixRooms::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    env.reset(Some(1));
    let episodes = 5000;
    for _ in 0..episodes {
        q.run_episode(&mut env, None, &mut rng)
            .expect("allowed actions only");
    }
    println!("Q-learning, six rooms, gamma 0.8, alpha 1, {episodes} random-start episodes\n");
    print_matrix("Q (raw):", q.q(), 1.0);
    let max = q.q().iter().copied().fold(0.0, f64::max);
    println!();
    print_matrix("Q (normalised to 100):", q.q(), 100.0 / max);
    let (vi, iters) = q_value_iteration(
        6,
        6,
        |s, a| SixRooms::allowed(s, a).then(|| (a, SIX_ROOMS_R[s][a])),
        0.8,
        1e-12,
        10_000,
    );
    let gap = q
        .q()
        .iter()
        .zip(&vi)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("\nmax |Q - Q*(value iteration, {iters} sweeps)| = {gap:.3e}");
    println!("\ngreedy paths (ties to the lowest room index):");
    for start in 0..6 {
        let path = q
            .greedy_path(start, SIX_ROOMS_GOAL, 10, |_, a| a)
            .expect("rooms exist");
        let p: Vec<String> = path.iter().map(|r| r.to_string()).collect();
        let tie = if path.contains(&3) {
            "   (at 3: 1 and 4 tie)"
        } else {
            ""
        };
        println!("  from {start}: {}{tie}", p.join(" -> "));
    }
}
