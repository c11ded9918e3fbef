//! `ambit graph`: actors grouped by process, topics as labelled edges, feedback dashed.

use std::process::Command;

const AMBIT: &str = env!("CARGO_BIN_EXE_ambit");

/// counter -> relay1 -> relay2 (process edge) -> relay1 (feedback), counter -> checker,
/// and a topic (`demo/z`) nobody reads.
const LOOP: &str = "[runtime]\ncycle = \"20ms\"\n\
    [[actor]]\nname = \"counter\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"demo/a\" }\n\
    [[actor]]\nname = \"relay1\"\nkind = \"core.relay\"\nrate_hz = 50\nsubscribe = { in = { topic = \"demo/c\", feedback = true } }\npublish = { out = \"demo/b\" }\n\
    [[actor]]\nname = \"relay2\"\nkind = \"core.relay\"\nrate_hz = 50\nprocess = \"edge\"\nsubscribe = { in = \"demo/b\" }\npublish = { out = \"demo/c\" }\n\
    [[actor]]\nname = \"checker\"\nkind = \"core.checker\"\nrate_hz = 100\nsubscribe = { in = \"demo/a\" }\n\
    [[actor]]\nname = \"lonely\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"demo/z\" }\n";

fn graph(format: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("loop.toml");
    std::fs::write(&m, LOOP).unwrap();
    let out = Command::new(AMBIT)
        .arg("graph")
        .arg(&m)
        .args(["--format", format])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The lines between `open` and the next line equal to `close`.
fn block<'a>(text: &'a str, open: &str, close: &str) -> Vec<&'a str> {
    text.lines()
        .skip_while(|l| !l.contains(open))
        .skip(1)
        .take_while(|l| l.trim() != close)
        .collect()
}

#[test]
fn dot_groups_actors_by_process_and_dashes_feedback() {
    let g = graph("dot");
    assert!(g.starts_with("digraph ambit {"), "{g}");
    let main = block(&g, "subgraph cluster_main {", "}");
    let edge = block(&g, "subgraph cluster_edge {", "}");
    assert_eq!(main.iter().filter(|l| l.contains("[label=")).count(), 4);
    assert!(
        edge.iter()
            .any(|l| l.contains("a2 [label=\"relay2\\ncore.relay @ 50 Hz\"]")),
        "{edge:?}"
    );
    assert!(!main.iter().any(|l| l.contains("relay2")));
    let edges: Vec<&str> = g
        .lines()
        .filter(|l| l.contains("->"))
        .map(str::trim)
        .collect();
    assert_eq!(
        edges,
        vec![
            "a0 -> a3 [label=\"demo/a: ambit::Blob64\"];",
            "a1 -> a2 [label=\"demo/b: ambit::Blob64\"];",
            "a2 -> a1 [label=\"demo/c: ambit::Blob64\", style=dashed];",
            "a4 -> t_demo_z [label=\"demo/z: ambit::Blob64\"];",
        ]
    );
    assert!(g.contains("t_demo_z [shape=ellipse, label=\"demo/z\"];"));
}

#[test]
fn mermaid_has_the_same_graph() {
    let g = graph("mermaid");
    assert!(g.starts_with("flowchart LR\n"), "{g}");
    let edge = block(&g, "subgraph edge[\"process edge\"]", "end");
    assert_eq!(edge, vec!["    a2[\"relay2<br/>core.relay @ 50 Hz\"]"]);
    let edges: Vec<&str> = g
        .lines()
        .filter(|l| l.contains("|\""))
        .map(str::trim)
        .collect();
    assert_eq!(
        edges,
        vec![
            "a0 -->|\"demo/a: ambit::Blob64\"| a3",
            "a1 -->|\"demo/b: ambit::Blob64\"| a2",
            "a2 -.->|\"demo/c: ambit::Blob64\"| a1",
            "a4 -->|\"demo/z: ambit::Blob64\"| t_demo_z([\"demo/z\"])",
        ]
    );
}

#[test]
fn a_bad_manifest_is_reported_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("bad.toml");
    std::fs::write(&m, "[runtime]\ncycle = \"20ms\"\n[[actor]]\nname = \"x\"\nkind = \"core.countr\"\nrate_hz = 50\n").unwrap();
    let out = Command::new(AMBIT).arg("graph").arg(&m).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("core.counter"));
}
