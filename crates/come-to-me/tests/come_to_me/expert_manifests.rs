//! The expert baseline on the bus (`task.expert` in the learner's place): its manifests
//! are the learner's manifests above the learner (so the baseline cannot drift from the
//! experiment's world), and a short run of each reaches the human in time, judged by the
//! task's referee on the true state, with context more often than without.

use ambit_runtime::launcher::RunOptions;
use serde_json::Value;

const PAIRS: [(&str, &str, &str); 2] = [
    (
        "come-to-me.toml",
        include_str!("../../../../manifests/come-to-me.toml"),
        include_str!("../../../../manifests/come-to-me-expert.toml"),
    ),
    (
        "come-to-me-no-context.toml",
        include_str!("../../../../manifests/come-to-me-no-context.toml"),
        include_str!("../../../../manifests/come-to-me-expert-no-context.toml"),
    ),
];

/// The text from `[runtime]` up to (not including) the fuzzy engine / expert actor.
fn shared(text: &str, end: &str) -> String {
    let start = text.find("[runtime]").expect("a [runtime] table");
    let stop = text.find(end).expect("the controller's actor");
    text[start..stop].replacen("episodes = 400", "episodes = 200", 1)
}

#[test]
fn expert_manifests_are_the_learner_manifests_above_the_learner() {
    for (name, learner, expert) in PAIRS {
        assert_eq!(
            shared(learner, "[[actor]]\nname = \"fuzzy\""),
            shared(expert, "[[actor]]\nname = \"expert\""),
            "the expert's copy of {name} has drifted"
        );
    }
}

fn run(text: &str, episodes: u64) -> serde_json::Map<String, Value> {
    let text = text.replacen("episodes = 200", &format!("episodes = {episodes}"), 1);
    let opts = RunOptions {
        seed: Some(1),
        ..Default::default()
    };
    ambit_testkit::run_manifest("expert.toml", &text, &ambit_come_to_me::registry(), &opts)
        .unwrap()
        .results
}

#[test]
fn the_expert_reaches_the_human_in_time_on_the_bus_in_both_conditions() {
    const EPISODES: u64 = 10;
    let mut successes = Vec::new();
    for (name, _, expert) in PAIRS {
        let r = run(expert, EPISODES);
        let c = &r["come_to_me"];
        assert_eq!(c["episodes"], EPISODES, "{name}: {c}");
        assert_eq!(c["falls"], 0, "{name}: {c}");
        // Every episode is reached; late ones are allowed here.
        assert_eq!(c["successes_only"], EPISODES, "{name}: {c}");
        assert_eq!(r["expert"]["refused_beliefs"], 0);
        successes.push(c["successes"].as_u64().unwrap());
    }
    // Seed 1's 200 episodes (README): 196 in time with context, 171 without; its
    // first 10: 10 and 7.
    assert!(successes[0] >= EPISODES - 1, "{successes:?}");
    assert!(successes[0] > successes[1], "{successes:?}");
}

/// The config table of the actor named `name` in a manifest.
fn actor_config(manifest: &toml::Table, name: &str) -> toml::Value {
    let actors = manifest["actor"].as_array().expect("[[actor]] tables");
    let actor = actors
        .iter()
        .find(|a| a["name"].as_str() == Some(name))
        .unwrap_or_else(|| panic!("no actor {name}"));
    actor["config"].clone()
}

#[test]
fn the_demonstrations_are_walked_on_the_manifests_walk_the_same_in_both_conditions() {
    let mut priors = Vec::new();
    for (name, learner, _) in PAIRS {
        let m: toml::Table = learner.parse().unwrap();
        let prior = actor_config(&m, "learner")["prior"].clone();
        // The demonstrator's walk is walk.lipm's table, so the demonstrations move as
        // the learner's own commands will.
        assert_eq!(
            prior["legged"]["walk"],
            actor_config(&m, "walk"),
            "{name}: prior.legged.walk differs from the walk actor's config"
        );
        priors.push(prior);
    }
    assert_eq!(
        priors[0], priors[1],
        "the two conditions' demonstrations differ"
    );
}
