//! FQL(lambda) against the worked example of the oracle README (to 1e-6, both steps),
//! hand-computed exploration / trace / prior-knowledge cases, seeded reproducibility, and
//! CartPole-v1 solved for one fixed seed.

use ambit_learn::prior::DemoAction;
use ambit_learn::recipes::{
    CARTPOLE_SOLVED_RETURN, CartPoleGrid, SOLVE_WINDOW, cartpole_config, cartpole_fql,
};
use ambit_learn::{
    CartPole, Exploration, Fql, FqlConfig, FuzzyPartition, InputTerms, TraceKind, Transition,
    episodes_to_solve, run_fql_episode, stays_solved,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn one_input(peaks: Vec<f64>) -> FuzzyPartition {
    FuzzyPartition::new(vec![InputTerms::new("x", peaks)]).unwrap()
}

fn greedy(gamma: f64, beta: f64, lambda: f64, trace: TraceKind) -> FqlConfig {
    FqlConfig {
        gamma,
        beta,
        lambda,
        trace,
        exploration: Exploration::EpsilonGreedy {
            epsilon: 0.0,
            decay: 1.0,
            min: 0.0,
        },
        initial_q: 0.0,
        trace_cutoff: 0.0,
    }
}

fn assert_q(fql: &Fql, want: [[f64; 3]; 2]) {
    for (i, row) in want.iter().enumerate() {
        for (j, w) in row.iter().enumerate() {
            let got = fql.q()[i * 3 + j];
            assert!(close(got, *w, 1e-6), "q[{i}][{j}] = {got}, want {w}");
        }
    }
}

#[test]
fn worked_example_two_steps() {
    // Low = 1 - x, High = x on [0, 1]; actions {-1, 0, +1}.
    let mut fql = Fql::new(
        one_input(vec![0.0, 1.0]),
        &[-1.0, 0.0, 1.0],
        greedy(0.9, 0.1, 0.5, TraceKind::Accumulating),
    )
    .unwrap();
    fql.q_mut().copy_from_slice(&[0.1, 0.5, 0.2, 0.4, 0.0, 0.3]);
    let mut rng = ChaCha8Rng::seed_from_u64(0);

    // Step 0.
    let a = fql.begin(&[0.3], &mut rng).unwrap();
    assert_eq!(fql.firing().rules(), &[0, 1]);
    assert!(close(fql.firing().phi()[0], 0.7, 1e-12) && close(fql.firing().phi()[1], 0.3, 1e-12));
    assert!(close(a.value, -0.3, 1e-12), "a(x) = {}", a.value);
    assert!(close(fql.q_chosen(), 0.47, 1e-12));
    assert!(close(fql.value(&[0.6]).unwrap(), 0.44, 1e-12));
    let s = fql
        .step(1.0, &[0.6], Transition::Continue, &mut rng)
        .unwrap();
    assert!(close(s.delta, 0.926, 1e-12), "delta = {}", s.delta);
    assert_q(&fql, [[0.1, 0.56482, 0.2], [0.42778, 0.0, 0.3]]);

    // Step 1: the next action was chosen at x = 0.6 inside step().
    let a1 = s.action.unwrap();
    assert!(close(a1.value, -0.6, 1e-12));
    assert!(close(fql.q_chosen(), 0.482596, 1e-6));
    let e = fql.traces();
    assert!(close(e[1], 0.715, 1e-12) && close(e[3], 0.735, 1e-12));
    assert!(e[0] == 0.0 && e[2] == 0.0 && e[4] == 0.0 && e[5] == 0.0);
    assert!(close(fql.value(&[0.9]).unwrap(), 0.441484, 1e-6));
}

/// Step 1's update (the README's numbers bootstrap from V(x' = 0.9)).
#[test]
fn worked_example_step_one_update() {
    let mut fql = Fql::new(
        one_input(vec![0.0, 1.0]),
        &[-1.0, 0.0, 1.0],
        greedy(0.9, 0.1, 0.5, TraceKind::Accumulating),
    )
    .unwrap();
    fql.q_mut().copy_from_slice(&[0.1, 0.5, 0.2, 0.4, 0.0, 0.3]);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    fql.begin(&[0.3], &mut rng).unwrap();
    fql.step(1.0, &[0.6], Transition::Continue, &mut rng)
        .unwrap();
    let s = fql
        .step(0.0, &[0.9], Transition::Continue, &mut rng)
        .unwrap();
    assert!(close(s.delta, -0.085260, 1e-6), "delta = {}", s.delta);
    assert_q(&fql, [[0.1, 0.558724, 0.2], [0.421513, 0.0, 0.3]]);
    // A terminal next state drops V(x'): delta = r - Q.
    let q_sa = fql.q_chosen();
    let s = fql
        .step(2.0, &[0.1], Transition::Terminated, &mut rng)
        .unwrap();
    assert!(close(s.delta, 2.0 - q_sa, 1e-12));
    assert!(s.action.is_none());
    assert!(
        fql.step(0.0, &[0.1], Transition::Continue, &mut rng)
            .is_err(),
        "no episode after the end"
    );
}

#[test]
fn replacing_traces_cap_at_phi_and_clear_other_actions() {
    let run = |trace| {
        let mut fql = Fql::new(
            one_input(vec![0.0, 1.0]),
            &[0.0, 1.0],
            greedy(0.9, 0.1, 0.5, trace),
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        fql.begin(&[0.3], &mut rng).unwrap();
        // Reward 0 and q = 0 keep every q at 0, so the choice stays action 0.
        fql.step(0.0, &[0.3], Transition::Continue, &mut rng)
            .unwrap();
        fql.traces().to_vec()
    };
    let acc = run(TraceKind::Accumulating);
    assert!(close(acc[0], 0.45 * 0.7 + 0.7, 1e-12) && close(acc[2], 0.45 * 0.3 + 0.3, 1e-12));
    let rep = run(TraceKind::Replacing);
    assert!(close(rep[0], 0.7, 1e-12) && close(rep[2], 0.3, 1e-12));
    assert_eq!((rep[1], rep[3]), (0.0, 0.0));
}

#[test]
fn directed_exploration_prefers_untried_actions() {
    // One rule (a single term), theta = 1, no noise: score_j = q_j + 1 / exp(n_j).
    let cfg = FqlConfig {
        exploration: Exploration::Directed {
            theta: 1.0,
            noise: 0.0,
        },
        ..greedy(0.9, 0.1, 0.5, TraceKind::Accumulating)
    };
    let mut fql = Fql::new(one_input(vec![0.0]), &[10.0, 20.0, 30.0], cfg).unwrap();
    fql.q_mut().copy_from_slice(&[0.5, 0.4, 0.1]);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    // Scores 1.5, 1.4, 1.1 -> action 0 (value 10).
    assert_eq!(fql.begin(&[0.0], &mut rng).unwrap().value, 10.0);
    // r chosen so delta = 0 keeps q: r = Q - gamma V = 0.5 - 0.9 * 0.5.
    let s = fql
        .step(0.05, &[0.0], Transition::Continue, &mut rng)
        .unwrap();
    assert!(close(s.delta, 0.0, 1e-12));
    // Now 0.5 + 1/e = 0.868 < 1.4 -> action 1 (value 20).
    assert_eq!(s.action.unwrap().value, 20.0);
}

#[test]
fn epsilon_decays_per_episode_and_votes_break_ties_low() {
    let cfg = FqlConfig {
        exploration: Exploration::EpsilonGreedy {
            epsilon: 0.5,
            decay: 0.9,
            min: 0.2,
        },
        ..greedy(0.9, 0.1, 0.5, TraceKind::Accumulating)
    };
    let mut fql = Fql::new(one_input(vec![0.0, 1.0]), &[0.0, 1.0], cfg).unwrap();
    for _ in 0..3 {
        fql.end_episode();
    }
    assert!(close(fql.epsilon(), 0.5 * 0.9f64.powi(3), 1e-12));
    for _ in 0..20 {
        fql.end_episode();
    }
    assert_eq!(fql.epsilon(), 0.2);
    // Equal q everywhere: every rule picks action 0; the vote is 0.
    assert_eq!(fql.greedy_action(&[0.5]).unwrap().index, 0);
    // Rule 1 (High) prefers action 1: at x = 0.8 it outweighs rule 0.
    fql.q_mut().copy_from_slice(&[1.0, 0.0, 0.0, 1.0]);
    assert_eq!(fql.greedy_action(&[0.8]).unwrap().index, 1);
    assert_eq!(fql.greedy_action(&[0.2]).unwrap().index, 0);
    assert!(fql.greedy_action(&[f64::NAN]).is_err());
}

#[test]
fn prior_knowledge_from_expert_rules_and_demonstrations() {
    // distance: near / mid / far; heading: left / right. Actions: stop, forward.
    let p = FuzzyPartition::new(vec![
        InputTerms::new("distance", vec![0.0, 1.0, 2.0]),
        InputTerms::new("heading", vec![-1.0, 1.0]),
    ])
    .unwrap();
    let mut fql = Fql::new(
        p,
        &[0.0, 0.1],
        greedy(0.9, 0.1, 0.5, TraceKind::Accumulating),
    )
    .unwrap();
    // "if distance is far then forward": rules (far, left) = 4 and (far, right) = 5.
    assert_eq!(fql.apply_expert_rule(&[Some(2), None], 1, 3.0).unwrap(), 2);
    assert_eq!(fql.q()[4 * 2 + 1], 3.0);
    assert_eq!(fql.q()[5 * 2 + 1], 3.0);
    assert_eq!(fql.q().iter().filter(|&&v| v != 0.0).count(), 2);
    assert_eq!(fql.greedy_action(&[2.5, 0.0]).unwrap().value, 0.1);
    assert!(fql.apply_expert_rule(&[Some(3), None], 1, 1.0).is_err());
    // A demonstrated stop at (0.25, -1): phi(near, left) = 0.75, phi(mid, left) = 0.25.
    let x = [0.25, -1.0];
    assert_eq!(
        fql.apply_demonstrations([(&x[..], DemoAction::Value(0.02))], 2.0)
            .unwrap(),
        1
    );
    assert!(close(fql.q()[0], 1.5, 1e-12) && close(fql.q()[2 * 2], 0.5, 1e-12));
    assert_eq!(fql.greedy_action(&x).unwrap().value, 0.0);
}

fn cartpole_run(seed: u64, episodes: usize) -> (Fql, Vec<f64>) {
    let mut fql = cartpole_fql(&CartPoleGrid::default(), cartpole_config()).unwrap();
    let mut env = CartPole::new();
    let rets = (0..episodes)
        .map(|_| run_fql_episode(&mut fql, &mut env, seed).unwrap().ret)
        .collect();
    (fql, rets)
}

#[test]
fn seeded_learning_is_bit_reproducible() {
    let (a, ra) = cartpole_run(3, 15);
    let (b, rb) = cartpole_run(3, 15);
    assert_eq!(ra, rb);
    assert_eq!(a.q(), b.q());
    let (c, _) = cartpole_run(4, 15);
    assert_ne!(a.q(), c.q(), "another seed learns differently");
}

#[test]
fn cartpole_is_solved_by_fql_for_seed_0() {
    // The target: solved (mean return >= 475 over 100 episodes) by episode 150,
    // and no 100-episode window below 475 in the 200 episodes after.
    let (_, rets) = cartpole_run(0, 350);
    let solved = episodes_to_solve(&rets[..150], SOLVE_WINDOW, CARTPOLE_SOLVED_RETURN);
    assert!(
        solved.is_some_and(|k| k <= 150),
        "episodes to solve: {solved:?}"
    );
    let k = solved.unwrap();
    assert!(stays_solved(
        &rets,
        k,
        200,
        SOLVE_WINDOW,
        CARTPOLE_SOLVED_RETURN
    ));
    assert!(
        !stays_solved(
            &rets[..k + 100],
            k,
            200,
            SOLVE_WINDOW,
            CARTPOLE_SOLVED_RETURN
        ),
        "too short to tell"
    );
    // Before learning, the greedy optimistic policy falls within a few dozen steps.
    assert!(rets[0] < 100.0, "first return {}", rets[0]);
}

#[test]
fn pendulum_continuous_action_improves() {
    use ambit_learn::Pendulum;
    use ambit_learn::recipes::{PendulumGrid, pendulum_config, pendulum_fql};
    let mut fql = pendulum_fql(&PendulumGrid::default(), pendulum_config()).unwrap();
    let mut env = Pendulum::new();
    let rets: Vec<f64> = (0..400)
        .map(|_| run_fql_episode(&mut fql, &mut env, 0).unwrap().ret)
        .collect();
    let mean = |r: &[f64]| r.iter().sum::<f64>() / r.len() as f64;
    // A random or untrained policy scores about -1200 (Gymnasium's pendulum lore);
    // 400 episodes of FQL swing the pendulum up in most of them.
    assert!(
        mean(&rets[..50]) < -1000.0,
        "first 50: {}",
        mean(&rets[..50])
    );
    assert!(
        mean(&rets[300..]) > -700.0,
        "last 100: {}",
        mean(&rets[300..])
    );
}

#[test]
fn one_demonstration_makes_a_pessimistic_learner_solve_cartpole() {
    use ambit_learn::prior::DemoAction;
    use ambit_learn::recipes::cartpole_demonstrations;
    // Without optimistic values (q0 = 0) greedy FQL never balances CartPole (the target's
    // prototype found the same); one episode of a PD demonstrator (500 state-action
    // pairs, bonus 1) is enough prior knowledge.
    let config = FqlConfig {
        initial_q: 0.0,
        ..cartpole_config()
    };
    let run = |demos: u64| {
        let mut fql = cartpole_fql(&CartPoleGrid::default(), config.clone()).unwrap();
        let pairs = cartpole_demonstrations(demos, 1_004_000).unwrap();
        assert_eq!(
            pairs.len(),
            500 * demos as usize,
            "the demonstrator balances"
        );
        fql.apply_demonstrations(
            pairs.iter().map(|(x, a)| (&x[..], DemoAction::Index(*a))),
            1.0,
        )
        .unwrap();
        let mut env = CartPole::new();
        (0..100)
            .map(|_| run_fql_episode(&mut fql, &mut env, 4).unwrap().ret)
            .collect::<Vec<f64>>()
    };
    let blind = run(0);
    assert!(
        blind.iter().all(|&r| r < 500.0),
        "no episode balances without prior knowledge"
    );
    assert!(blind.iter().sum::<f64>() / 100.0 < 100.0);
    let taught = run(1);
    assert_eq!(
        episodes_to_solve(&taught, SOLVE_WINDOW, CARTPOLE_SOLVED_RETURN),
        Some(100)
    );
}
