//! The pipeline demo with a Python actor (`manifests/pipeline-demo-python.toml`: relay2
//! is `examples/python/relay.py`), run through the real binary across its two processes
//! on the real clock.
//!
//! The run needs a Python with `iceoryx2==0.10.0` and the `ambit` package
//! (`$AMBIT_PYTHON`, as `.ci/run` makes it): ignored in the default suite, run by its
//! `--ignored` pass.

use std::path::Path;
use std::process::Command;

const DEMO: &str = include_str!("../manifests/pipeline-demo.toml");
const PYTHON: &str = include_str!("../manifests/pipeline-demo-python.toml");

/// The manifest from `[runtime]` on, with relay2's table cut out.
fn without_relay2(text: &str) -> String {
    let body = &text[text.find("[runtime]").unwrap()..];
    let start = body.find("[[actor]]\nname = \"relay2\"").unwrap();
    let end = start + 1 + body[start + 1..].find("[[actor]]").unwrap();
    format!("{}{}", &body[..start], &body[end..])
}

#[test]
fn the_python_pipeline_is_the_pipeline_demo_but_for_relay2() {
    assert_eq!(without_relay2(DEMO), without_relay2(PYTHON));
    ambit_runtime::CheckedManifest::load(
        Path::new("manifests/pipeline-demo-python.toml"),
        &ambit::registry(),
    )
    .unwrap();
}

#[test]
#[ignore = "needs Python with iceoryx2 0.10 and the ambit package: AMBIT_PYTHON; .ci/run runs it"]
fn a_python_relay_carries_the_pipeline_across_processes_intact() {
    let _ = ambit_testkit::python_with(&["iceoryx2", "ambit.actor"]);
    let dir = std::env::temp_dir().join(format!("ambit-python-pipeline-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let report = dir.join("report.json");
    let out = Command::new(env!("CARGO_BIN_EXE_ambit"))
        .args([
            "run",
            "manifests/pipeline-demo-python.toml",
            "--duration",
            "3s",
            "--report",
            report.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let forwarded = r["results"]["relay2"]["forwarded"].as_u64().unwrap();
    let checker = &r["results"]["checker"];
    let received = checker["received"].as_u64().unwrap();
    // Every sample the Python relay forwarded crossed to the other process intact
    // (samples still in flight when the run stopped excepted).
    assert!(
        forwarded >= 100,
        "3 s at 50 Hz, minus the start-up: {forwarded}"
    );
    assert!(
        received + 3 >= forwarded && received <= forwarded,
        "{received} of {forwarded}"
    );
    assert_eq!(checker["corrupt"], 0);
    assert_eq!(checker["out_of_order"], 0);
}
