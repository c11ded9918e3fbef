//! The come-to-me expert written in Python (`examples/python/come_to_me_expert.py`) in
//! the learner's place: its manifest is the Rust expert's but for that one actor, and on
//! the same seed the two runs' results are equal (the logic is the same and the run is
//! deterministic, the Python actor included).
//!
//! Needs a Python with `iceoryx2==0.10.0` and the `ambit` package: `$AMBIT_PYTHON`, as
//! `.ci/run` makes it; ignored in the default suite, run by its `--ignored` pass.

use ambit_runtime::launcher::RunOptions;

const RUST: &str = include_str!("../manifests/come-to-me-expert.toml");
const PYTHON: &str = include_str!("../manifests/come-to-me-expert-python.toml");
const EXPERT: &str = "[[actor]]\nname = \"expert\"";

/// The text from `[runtime]` up to the expert's actor table.
fn above_the_expert(text: &str) -> &str {
    let start = text.find("[runtime]").unwrap();
    &text[start..text.find(EXPERT).unwrap()]
}

#[test]
fn the_python_expert_manifest_is_the_rust_one_but_for_the_expert() {
    assert_eq!(above_the_expert(RUST), above_the_expert(PYTHON));
    assert!(PYTHON[PYTHON.find(EXPERT).unwrap()..].contains("kind = \"python\""));
    // It checks without Python: the file, the class and the port types.
    ambit_runtime::CheckedManifest::load(
        std::path::Path::new("manifests/come-to-me-expert-python.toml"),
        &ambit::registry(),
    )
    .unwrap();
}

/// Wall-clock measurements (they differ from run to run whatever runs the expert).
const TIMING: [&str; 3] = ["wall_seconds", "sim_speedup", "solve_ns"];

/// `v` without its timing fields, at any depth.
fn without_timing(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|k, _| !TIMING.contains(&k.as_str()));
            m.values_mut().for_each(without_timing);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(without_timing),
        _ => {}
    }
}

fn results(file: &str, text: &str, episodes: u32) -> serde_json::Value {
    let text = text.replacen("episodes = 200", &format!("episodes = {episodes}"), 1);
    let opts = RunOptions {
        seed: Some(1),
        ..Default::default()
    };
    let mut v = serde_json::Value::Object(
        ambit_testkit::run_manifest(file, &text, &ambit::registry(), &opts)
            .unwrap()
            .results,
    );
    without_timing(&mut v);
    v
}

#[test]
#[ignore = "needs Python with iceoryx2 0.10 and the ambit package: AMBIT_PYTHON; .ci/run runs it"]
fn the_python_expert_gives_the_rust_experts_results_on_the_same_seed() {
    let _ = ambit_testkit::python_with(&["iceoryx2", "ambit.actor"]);
    const EPISODES: u32 = 4;
    let rust = results("manifests/come-to-me-expert.toml", RUST, EPISODES);
    let python = results("manifests/come-to-me-expert-python.toml", PYTHON, EPISODES);
    let c = &rust["come_to_me"];
    assert_eq!(c["episodes"], EPISODES, "{c}");
    assert!(
        c["successes"].as_u64().unwrap() >= 1,
        "a run that does something: {c}"
    );
    // Everything else: every episode's outcome, path samples, the walk's, balancer's,
    // fusion's and belief's counters.
    assert!(c["paths"].as_array().is_some_and(|p| !p.is_empty()), "{c}");
    assert_eq!(rust, python);
}
