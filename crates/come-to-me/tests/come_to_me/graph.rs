//! The come-to-me graph on the bus, sim clock, in process: the two manifests
//! parse and check; a short run of the real manifest ends itself after its episode
//! budget with `results.come_to_me` in the agreed shape; a hand-written fuzzy
//! controller (no learner: the world, not the learning, is under test) reaches the
//! human, judged on the true state, with drifting odometry and a small fusion error
//! with context, and the belief's visibility states without context; bad configs are
//! refused with the field named.

use ambit_runtime::launcher::RunOptions;
use ambit_runtime::{Manifest, Registry};
use serde_json::Value;

const CONTEXT: &str = include_str!("../../../../manifests/come-to-me.toml");
const NO_CONTEXT: &str = include_str!("../../../../manifests/come-to-me-no-context.toml");

fn registry() -> Registry {
    ambit_come_to_me::registry()
}

fn run(name: &str, text: &str, seed: u64) -> serde_json::Map<String, Value> {
    let opts = RunOptions {
        seed: Some(seed),
        ..Default::default()
    };
    ambit_testkit::run_manifest(name, text, &registry(), &opts)
        .unwrap()
        .results
}

/// The manifest's task config with `episodes` and extra task settings replaced.
fn shortened(text: &str, episodes: u64, task: &str) -> String {
    let out = text.replacen("episodes = 400", &format!("episodes = {episodes}"), 1);
    assert_ne!(out, text, "the manifest sets `episodes = 400`");
    out.replacen(
        "world = { kinect",
        &format!("task = {{ {task} }}\nworld = {{ kinect"),
        1,
    )
}

#[test]
fn both_manifests_parse_and_check() {
    for (name, text) in [
        (
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../manifests/come-to-me.toml"
            ),
            CONTEXT,
        ),
        (
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../manifests/come-to-me-no-context.toml"
            ),
            NO_CONTEXT,
        ),
    ] {
        let checked = Manifest::parse(name, text)
            .and_then(|m| m.check(&registry()))
            .unwrap_or_else(|d| panic!("{d}"));
        let kinds: Vec<&str> = checked
            .manifest
            .actors
            .iter()
            .map(|a| a.kind.as_str())
            .collect();
        for k in [
            "perception.kinect_sim",
            "fusion.pose",
            "task.human_belief",
            "fuzzy.engine",
            "task.fql",
            "walk.lipm",
            "balance.qp",
            "balance.sim_body",
            "task.come_to_me",
        ] {
            assert!(kinds.contains(&k), "{name} lacks {k}: {kinds:?}");
        }
    }
    // The two differ only in the condition.
    assert_eq!(
        CONTEXT
            .lines()
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n")
            .replace("\"context\"", "\"no_context\""),
        NO_CONTEXT
            .lines()
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n")
    );
}

#[test]
fn the_real_graph_stops_after_its_budget_with_the_report_shape() {
    // Three 2 s episodes (timeout 2 s): the whole graph, balancer QP included.
    let text = shortened(CONTEXT, 3, "timeout_s = 2.0");
    let r = run(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../manifests/come-to-me-short.toml"
        ),
        &text,
        4,
    );
    let c = &r["come_to_me"];
    for key in [
        "episodes",
        "successes",
        "episodes_to_criterion",
        "final_success_rate",
        "mean_time_to_goal_s",
        "time_to_goal_over_optimal",
        "falls",
        "sim_seconds",
        "wall_seconds",
        "episodes_to_criterion_success_only",
        "falls_after_criterion",
        "episode_log",
        "paths",
    ] {
        assert!(
            c.get(key).is_some(),
            "results.come_to_me.{key} missing: {c}"
        );
    }
    assert_eq!(c["episodes"], 3);
    let log = c["episode_log"].as_array().unwrap();
    assert_eq!(log.len(), 3);
    for (i, e) in log.iter().enumerate() {
        assert_eq!(e["index"], i as u64);
        for key in [
            "moving_human",
            "termination",
            "success",
            "time_s",
            "optimal_s",
            "time_limit_s",
            "return",
        ] {
            assert!(e.get(key).is_some(), "episode_log[{i}].{key}: {e}");
        }
        assert_eq!(e["in_radius_s"], Value::Null, "never within 0.35 m: {e}");
        // Nothing reaches a human 1-4 m away at 0.1 m/s within 2 s.
        assert_eq!(e["termination"], "timeout", "{e}");
        assert!((e["time_s"].as_f64().unwrap() - 2.0).abs() < 1e-9);
    }
    assert_eq!(c["final_settle_s"], Value::Null, "no episode reached");
    // The run ended itself: one START tick, 3 x 100 steps, one tick to stop.
    let sim = c["sim_seconds"].as_f64().unwrap();
    assert!((sim - 6.04).abs() < 0.03, "sim_seconds {sim}");
    assert!(c["wall_seconds"].as_f64().unwrap() > 0.0);
    let paths = c["paths"].as_array().unwrap();
    assert_eq!(paths[0]["episode"], 0);
    assert_eq!(paths.last().unwrap()["episode"], 2);
    let samples = paths[0]["samples"].as_array().unwrap();
    // Every 5th tick of 100, plus t = 0 and the last step.
    assert_eq!(samples.len(), 21, "{}", paths[0]);
    assert_eq!(samples[0].as_array().unwrap().len(), 7);
    // Every episode start restarted the walk, the fusion and the belief.
    assert_eq!(r["walk"]["episode_resets"], 3);
    assert_eq!(r["fusion"]["episode_restarts"], 3);
    assert_eq!(r["human_belief"]["episode_resets"], 3);
    assert!(
        r["balance"]["solves"].as_u64().unwrap() > 250,
        "{}",
        r["balance"]
    );
    assert_eq!(r["learner"]["episodes"], 3, "{}", r["learner"]);
}

/// The graph without learner and balancer: a hand-written fuzzy controller drives the
/// walk (turn toward the human or, unseen, to the left; walk when facing; stop near).
fn controlled(condition: &str, episodes: u64) -> String {
    let start = CONTEXT.find("[[actor]]").unwrap();
    let end = CONTEXT.find("[[actor]]\nname = \"balancer\"").unwrap();
    let graph = CONTEXT[start..end]
        .replace("\"context\"", &format!("\"{condition}\""))
        .replacen("episodes = 400", &format!("episodes = {episodes}"), 1);
    format!("[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nseed = 1\n\n{graph}{CONTROLLER}")
}

const CONTROLLER: &str = r#"
[[actor]]
name = "fuzzy"
kind = "fuzzy.engine"
rate_hz = 50
subscribe = { human = "robot/human" }
publish = { activation = "fuzzy/activation", command = "walk/command" }
[actor.config]
inputs = { distance = "human.distance", bearing = "human.bearing", visibility = "human.visible" }
outputs = { vx = "vx", vtheta = "vtheta" }
[actor.config.engine]
name = "come_to_me_controller"
[[actor.config.engine.input]]
name = "distance"
range = [0.0, 10.0]
terms = [{ name = "near", kind = "Ramp", params = [0.5, 0.25] }, { name = "far", kind = "Ramp", params = [0.25, 0.5] }]
[[actor.config.engine.input]]
name = "bearing"
range = [-3.1416, 3.1416]
terms = [{ name = "right", kind = "Ramp", params = [-0.15, -0.6] }, { name = "ahead", kind = "Triangle", params = [-0.3, 0.0, 0.3] }, { name = "left", kind = "Ramp", params = [0.15, 0.6] }]
[[actor.config.engine.input]]
name = "visibility"
range = [0.0, 3.0]
terms = [{ name = "seen", kind = "Rectangle", params = [-0.5, 0.5] }, { name = "never", kind = "Rectangle", params = [0.5, 1.5] }, { name = "lost_left", kind = "Rectangle", params = [1.5, 2.5] }, { name = "lost_right", kind = "Rectangle", params = [2.5, 3.5] }]
[[actor.config.engine.output]]
name = "vx"
range = [0.0, 0.2]
defuzzifier = "WeightedAverage TakagiSugeno"
default = 0.0
terms = [{ name = "stop", kind = "Constant", params = [0.0] }, { name = "go", kind = "Constant", params = [0.1] }]
[[actor.config.engine.output]]
name = "vtheta"
range = [-1.0, 1.0]
defuzzifier = "WeightedAverage TakagiSugeno"
default = 0.0
terms = [{ name = "right", kind = "Constant", params = [-0.5] }, { name = "zero", kind = "Constant", params = [0.0] }, { name = "left", kind = "Constant", params = [0.5] }]
[[actor.config.engine.rule_block]]
conjunction = "Minimum"
rules = [
  "if visibility is never then vtheta is left",
  "if visibility is never then vx is stop",
  "if visibility is lost_left then vtheta is left",
  "if visibility is lost_right then vtheta is right",
  "if visibility is lost_left then vx is stop",
  "if visibility is lost_right then vx is stop",
  "if visibility is seen and bearing is left then vtheta is left",
  "if visibility is seen and bearing is right then vtheta is right",
  "if visibility is seen and bearing is ahead then vtheta is zero",
  "if visibility is seen and bearing is ahead and distance is far then vx is go",
  "if visibility is seen and distance is near then vx is stop",
  "if visibility is seen and bearing is left then vx is stop",
  "if visibility is seen and bearing is right then vx is stop",
]
"#;

#[test]
fn a_fuzzy_controller_reaches_the_human_with_context_judged_on_the_truth() {
    let r = run(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../manifests/come-to-me-controller.toml"
        ),
        &controlled("context", 3),
        3,
    );
    let c = &r["come_to_me"];
    let log = c["episode_log"].as_array().unwrap();
    assert_eq!(c["episodes"], 3);
    assert_eq!(log.len(), 3);
    let reached: Vec<&Value> = log
        .iter()
        .filter(|e| e["termination"] == "reached")
        .collect();
    assert!(reached.len() >= 2, "{log:?}");
    let mut settle = Vec::new();
    for e in &reached {
        // The referee's predicate on the TRUE pose: within the 0.35 m success radius.
        assert!(e["final_distance_m"].as_f64().unwrap() <= 0.35, "{e}");
        // It got within the radius before (or when) it was judged stopped there.
        let (t_in, t_end) = (
            e["in_radius_s"].as_f64().unwrap(),
            e["time_s"].as_f64().unwrap(),
        );
        assert!(t_in > 0.0 && t_in <= t_end, "{e}");
        settle.push(t_end - t_in);
    }
    // final_settle_s: the mean of those over the final window (50 > 3: all reached).
    let mean = settle.iter().sum::<f64>() / settle.len() as f64;
    assert!(
        (c["final_settle_s"].as_f64().unwrap() - mean).abs() < 1e-9,
        "{} vs {mean}",
        c["final_settle_s"]
    );
    // Success = reached within the time limit.
    for e in log {
        let ok = e["termination"] == "reached"
            && e["time_s"].as_f64().unwrap() <= e["time_limit_s"].as_f64().unwrap() + 1e-9;
        assert_eq!(e["success"].as_bool().unwrap(), ok, "{e}");
    }
    assert_eq!(
        c["successes"].as_u64().unwrap() as usize,
        log.iter().filter(|e| e["success"] == true).count()
    );
    let loc = &c["localisation"];
    // The legs slip: dead reckoning drifts by centimetres over 1-4 m walks...
    let drift = loc["odometry_drift_m_mean"].as_f64().unwrap();
    assert!(drift > 0.01, "{loc}");
    // ...while the fused pose stays within a few cm of the truth (Kinect 1 cm noise).
    let fused = loc["fusion_error_m_mean"].as_f64().unwrap();
    assert!(fused < 0.03 && fused < drift / 3.0, "{loc}");
    // With context the human is visible most of the time.
    let t = &r["human_belief"]["ticks"];
    let visible = t["visible"].as_u64().unwrap();
    let total: u64 = ["visible", "never_seen", "lost_left", "lost_right"]
        .iter()
        .map(|k| t[*k].as_u64().unwrap())
        .sum();
    assert!(visible as f64 > 0.8 * total as f64, "{t}");
    assert!(r["kinect_sim"]["dropped_frames"].as_u64().unwrap() > 0);
}

#[test]
fn without_context_the_belief_starts_never_seen_and_turns_until_seen() {
    let r = run(
        "come-to-me-controller-nc.toml",
        &controlled("no_context", 2),
        3,
    );
    let t = &r["human_belief"]["ticks"];
    assert_eq!(r["human_belief"]["condition"], "no_context");
    // Humans at any bearing, a 61 deg camera: most episodes start unseen.
    assert!(t["never_seen"].as_u64().unwrap() > 50, "{t}");
    assert!(t["visible"].as_u64().unwrap() > 500, "{t}");
    let c = &r["come_to_me"];
    assert_eq!(c["condition"], "no_context");
    let reached = c["episode_log"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["termination"] == "reached")
        .count();
    assert!(reached >= 1, "{c}");
    // The paths carry the belief's visibility index (0..3; -1 before the belief's
    // first sample, at the run's first tick).
    let samples = c["paths"][0]["samples"].as_array().unwrap();
    let vis: Vec<f64> = samples.iter().map(|s| s[6].as_f64().unwrap()).collect();
    assert!(vis[1..].iter().all(|v| (0.0..=3.0).contains(v)), "{vis:?}");
    assert!(vis.contains(&0.0) && vis.contains(&1.0), "{vis:?}");
}

#[test]
fn bad_configs_are_refused_naming_the_field() {
    let check = |text: String| -> String {
        match Manifest::parse("bad.toml", &text).and_then(|m| m.check(&registry())) {
            Ok(_) => panic!("accepted"),
            Err(d) => d.to_string(),
        }
    };
    let e = check(CONTEXT.replacen("episodes = 400", "episodes = 0", 1));
    assert!(e.contains("episodes = 0"), "{e}");
    let e = check(shortened(CONTEXT, 5, "seed = 3"));
    assert!(e.contains("task.seed = 3"), "{e}");
    let e = check(shortened(CONTEXT, 5, "timeout_s = 0.5"));
    assert!(e.contains("task.timeout_s"), "{e}");
    let e = check(CONTEXT.replacen("condition = \"context\"", "condition = \"both\"", 1));
    assert!(e.contains("condition") || e.contains("both"), "{e}");
    let e = check(CONTEXT.replacen("latency_s = 0.05", "latency_s = 2.0", 1));
    assert!(e.contains("latency_s"), "{e}");
    let e = check(CONTEXT.replacen(
        "config = { condition = \"context\" }",
        "config = { condition = \"context\", fresh_s = -1.0 }",
        1,
    ));
    assert!(e.contains("fresh_s"), "{e}");
}
