//! The headless come-to-me trainer (`task::learn::train`): seeded and deterministic.
//! On seed 4 (`ambit learn come-to-me --seeds 10` measured the same numbers in release)
//! the context learner meets the criterion at episode 38, the no-context one at 62.
//! Both start from the very same demonstrations.

use ambit_come_to_me::learn::{LearnConfig, train};
use ambit_come_to_me::{Condition, TaskConfig, WorldConfig};

fn run(condition: Condition, episodes: u64) -> ambit_come_to_me::learn::LearnReport {
    let cfg = LearnConfig {
        episodes,
        ..LearnConfig::default()
    };
    train(
        &TaskConfig::default(),
        &WorldConfig::default(),
        condition,
        4,
        &cfg,
    )
    .unwrap()
}

#[test]
fn context_learns_come_to_me_before_no_context_on_seed_4() {
    let context = run(Condition::Context, 120);
    assert_eq!(
        context.summary.episodes_to_criterion,
        Some(38),
        "{context:?}"
    );
    assert!(context.max_abs_q.is_finite() && context.max_abs_q < 100.0);
    assert_eq!(context.summary.falls, 0);
    let no_context = run(Condition::NoContext, 120);
    assert_eq!(no_context.summary.episodes_to_criterion, Some(62));
    assert_eq!(
        context.demonstration_pairs, no_context.demonstration_pairs,
        "both conditions start from the same demonstrations"
    );
    // Seeded: the same run twice is the same run.
    let again = run(Condition::Context, 120);
    assert_eq!(again.successes, context.successes);
}
