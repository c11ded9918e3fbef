//! Ambit's JSON-LD context expands, under a standard processor (pyld), to W3C SOSA
//! observations; and the Rust checker accepts what pyld expands.
//!
//! The pyld test needs `pyld` in `$AMBIT_PYTHON` (default `python3`): it is ignored in
//! the default suite and run by `.ci/run` (`cargo test --workspace -- --ignored`, with its
//! venv), and names the fix when the package is missing.

use ambit_perception::context_doc::to_context_document;
use ambit_perception::context_document::{AMBIT_CONTEXT_IRI, ContextDocument};
use serde_json::{Value, json};
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

const SOSA: &str = "http://www.w3.org/ns/sosa/";

/// The workspace root (the Python scripts are under `examples/python/`).
fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// Ambit's JSON-LD context on disk (what the schemas crate embeds and serves).
fn context_file() -> PathBuf {
    root().join("crates/schemas/context/ambit.jsonld")
}

fn document() -> Value {
    json!({
        "@context": AMBIT_CONTEXT_IRI,
        "id": "urn:ambit:obs:42",
        "type": "Observation",
        "madeBySensor": "urn:ambit:kinect-1",
        "observedProperty": "ambit:gesture",
        "hasFeatureOfInterest": "urn:ambit:human:1",
        "hasSimpleResult": "beckon",
        "hasResult": {"type": "Pose", "frame": "map", "position": {"x": 1.5, "y": -0.25, "z": 0.0}},
        "resultTime": "2026-12-14T11:30:00.25Z",
        "stampNs": 1234567890
    })
}

#[test]
fn sosa_terms_of_the_context_are_real_sosa_terms() {
    // The SOSA core vocabulary (W3C Recommendation, 2017): classes and properties.
    let sosa_core = [
        "Observation",
        "Sensor",
        "Platform",
        "ObservableProperty",
        "FeatureOfInterest",
        "Result",
        "madeBySensor",
        "observedProperty",
        "hasFeatureOfInterest",
        "isHostedBy",
        "hasResult",
        "hasSimpleResult",
        "resultTime",
        "phenomenonTime",
    ];
    let ctx: Value =
        serde_json::from_str(&std::fs::read_to_string(context_file()).unwrap()).unwrap();
    let terms = ctx["@context"].as_object().unwrap();
    assert_eq!(terms["sosa"], SOSA);
    let mut seen = 0;
    for (term, def) in terms {
        let id = def.as_str().or_else(|| def["@id"].as_str()).unwrap_or("");
        if let Some(local) = id.strip_prefix("sosa:") {
            assert!(
                sosa_core.contains(&local),
                "{term} maps to sosa:{local}, which SOSA does not define"
            );
            assert_eq!(term, local, "Ambit uses SOSA's own names");
            seen += 1;
        }
    }
    assert_eq!(
        seen,
        sosa_core.len(),
        "every SOSA core term is in the context"
    );
}

#[test]
#[ignore = "needs Python with pyld: AMBIT_PYTHON; .ci/run runs it"]
fn pyld_expands_a_context_document_to_a_sosa_observation() {
    let py = ambit_testkit::python_with(&["pyld"]);
    let text = document().to_string();
    // Rust accepts it as a context document first.
    let mut ev = ContextDocument::default();
    to_context_document(&text, &mut ev).expect("a valid SOSA observation");

    let mut child = Command::new(&py)
        .arg(root().join("examples/python/ambit_jsonld_expand.py"))
        .arg(context_file())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(ev.as_str().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let expanded: Value = serde_json::from_slice(&out.stdout).unwrap();
    let obs = &expanded[0];
    let s = |local: &str| format!("{SOSA}{local}");
    assert_eq!(obs["@id"], "urn:ambit:obs:42");
    assert_eq!(obs["@type"], json!([s("Observation")]));
    assert_eq!(
        obs[s("madeBySensor")],
        json!([{"@id": "urn:ambit:kinect-1"}])
    );
    assert_eq!(
        obs[s("observedProperty")],
        json!([{"@id": "https://ambit.invalid/ns#gesture"}])
    );
    assert_eq!(
        obs[s("hasFeatureOfInterest")],
        json!([{"@id": "urn:ambit:human:1"}])
    );
    assert_eq!(obs[s("hasSimpleResult")], json!([{"@value": "beckon"}]));
    assert_eq!(
        obs[s("resultTime")],
        json!([{"@type": "http://www.w3.org/2001/XMLSchema#dateTime", "@value": "2026-12-14T11:30:00.25Z"}])
    );
    let result = &obs[s("hasResult")][0];
    assert_eq!(result["@type"], json!(["https://ambit.invalid/ns#Pose"]));
    assert_eq!(
        result["https://ambit.invalid/ns#frame"],
        json!([{"@id": "https://ambit.invalid/ns#MapFrame"}])
    );
    let x = &result["https://ambit.invalid/ns#position"][0]["https://ambit.invalid/ns#x"][0];
    assert_eq!(x["@value"], 1.5);
    assert_eq!(
        obs["https://ambit.invalid/ns#stampNs"][0]["@type"],
        "http://www.w3.org/2001/XMLSchema#unsignedLong"
    );
}
