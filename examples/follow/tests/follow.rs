//! The user's binary runs the user's kind: `follow run manifests/follow.toml` on the sim
//! clock computes the first-order lag exactly; `follow check` names what is wrong with
//! a bad manifest; and with the follower in a child process (`process = "edge"`) the
//! child, started from the same binary, knows the kind too.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const FOLLOW: &str = env!("CARGO_BIN_EXE_follow");

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn follow(args: &[&str]) -> Output {
    Command::new(FOLLOW)
        .current_dir(root())
        .args(args)
        .output()
        .unwrap()
}

/// `follow run <manifest> --report <tmp>`: the parsed report (asserts success).
fn run(manifest: &Path, dir: &Path) -> Value {
    let report = dir.join("report.json");
    let out = follow(&[
        "run",
        manifest.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap()
}

fn shipped() -> String {
    std::fs::read_to_string(root().join("manifests/follow.toml")).unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    1 + text
        .lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("no `{needle}` in the manifest"))
}

fn actor<'a>(r: &'a Value, name: &str) -> &'a Value {
    r["actors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["name"] == name)
        .unwrap_or_else(|| panic!("no actor {name} in {r}"))
}

fn topic<'a>(r: &'a Value, name: &str) -> &'a Value {
    r["topics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == name)
        .unwrap_or_else(|| panic!("no topic {name} in {r}"))
}

#[test]
fn the_follower_lags_the_counter_exactly_as_a_first_order_lag() {
    let dir = tempfile::tempdir().unwrap();
    let r = run(&root().join("manifests/follow.toml"), dir.path());
    assert_eq!(r["clock"], "sim");
    let f = &r["results"]["follower"];
    // 1 s at 50 Hz: the counter publishes origins 1..=50, one per tick, and the follower
    // (after it in topological order) reads each in the same cycle.
    assert_eq!(actor(&r, "follower")["kind"], "follow.follower");
    assert_eq!(actor(&r, "follower")["ticks"], 50);
    assert_eq!(
        (f["received"].as_u64(), f["corrupt"].as_u64()),
        (Some(50), Some(0))
    );
    assert_eq!(
        r["results"]["checker"]["received"], 50,
        "the built-in check agrees"
    );
    assert_eq!(
        topic(&r, "follow/pose")["published"],
        50,
        "one pose per tick"
    );

    // alpha = 1 - exp(-T / tau) with T = 20 ms, tau = 0.1 s.
    let alpha = 1.0 - (-0.02f64 / 0.1).exp();
    assert!((f["alpha"].as_f64().unwrap() - alpha).abs() < 1e-15, "{f}");
    // y_k = y_(k-1) + alpha (x_k - y_(k-1)), x_k = 0.01 k, y_0 = 0.
    let (step, mut y) = (0.01, 0.0f64);
    for k in 1..=50 {
        y += alpha * (k as f64 * step - y);
    }
    let (target, position) = (
        f["target_m"].as_f64().unwrap(),
        f["position_m"].as_f64().unwrap(),
    );
    assert!((target - 0.5).abs() < 1e-15, "{f}");
    assert!((position - y).abs() < 1e-12, "{position} vs {y}");
    // The same in closed form: behind a ramp of `step` per tick the lag after k ticks is
    // step (1 - alpha) / alpha (1 - (1 - alpha)^k), about 4.52 cm here.
    let lag = step * (1.0 - alpha) / alpha * (1.0 - (1.0 - alpha).powi(50));
    assert!(
        (target - position - lag).abs() < 1e-12,
        "lag {}",
        target - position
    );
    assert!((0.045..0.046).contains(&lag), "{lag}");
}

#[test]
fn the_binary_lists_the_users_kind_beside_the_built_in_ones() {
    let out = follow(&["kinds"]);
    assert!(out.status.success());
    let kinds = String::from_utf8_lossy(&out.stdout);
    for k in ["follow.follower", "core.counter", "core.checker"] {
        assert!(kinds.lines().any(|l| l.contains(k)), "{k} missing: {kinds}");
    }
}

#[test]
fn check_names_a_misspelt_kind_and_a_bad_config_of_the_users_kind() {
    let dir = tempfile::tempdir().unwrap();
    let m = shipped();
    assert!(m.contains("kind = \"follow.follower\"") && m.contains("tau_s = 0.1"));
    let p = write(
        dir.path(),
        "typo.toml",
        &m.replace("kind = \"follow.follower\"", "kind = \"follow.folower\""),
    );
    let out = follow(&["check", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let at = format!("typo.toml:{}:", line_of(&m, "kind = \"follow.follower\""));
    assert!(
        err.contains(&at) && err.contains("unknown actor kind `follow.folower`"),
        "{err}"
    );
    assert!(err.contains("did you mean `follow.follower`?"), "{err}");

    let p = write(
        dir.path(),
        "tau.toml",
        &m.replace("tau_s = 0.1", "tau_s = 0.0"),
    );
    let out = follow(&["check", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let at = format!("tau.toml:{}:", line_of(&m, "tau_s = 0.1"));
    assert!(
        err.contains(&at)
            && err.contains("config of actor `follower` (follow.follower)")
            && err.contains("tau_s = 0 must be a positive number of seconds"),
        "{err}"
    );
    // A run refuses what check refuses, before anything starts.
    let out = follow(&["run", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_follower_in_a_child_process_runs_the_users_kind_there() {
    let dir = tempfile::tempdir().unwrap();
    let m = shipped();
    // The real clock (a sim run keeps every group in the launcher), 2 s of it.
    let text = m
        .replace("clock = \"sim\"", "clock = \"real\"")
        .replace("duration = \"1s\"", "duration = \"2s\"")
        .replace(
            "kind = \"follow.follower\"\n",
            "kind = \"follow.follower\"\nprocess = \"edge\"\n",
        );
    assert_eq!(text.matches("real").count(), 1, "{text}");
    assert!(text.contains("duration = \"2s\"") && text.contains("process = \"edge\""));
    let r = run(&write(dir.path(), "edge.toml", &text), dir.path());
    let procs: Vec<&str> = r["processes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(procs, ["main", "edge"]);
    let a = actor(&r, "follower");
    assert_eq!(
        (a["kind"].as_str(), a["process"].as_str()),
        (Some("follow.follower"), Some("edge"))
    );
    let ticks = a["ticks"].as_u64().unwrap();
    assert!(ticks > 0, "{a}");
    // Its results came back from the child: what it received is intact, at most what
    // the counter published, and it publishes one pose per tick.
    let f = &r["results"]["follower"];
    let received = f["received"].as_u64().unwrap();
    assert!(received > 0, "{f}");
    assert!(received <= topic(&r, "follow/target")["published"].as_u64().unwrap());
    assert_eq!(f["corrupt"], 0, "{f}");
    assert_eq!(topic(&r, "follow/pose")["published"].as_u64(), Some(ticks));
    // Behind a rising target from 0, a first-order lag stays strictly between the two.
    let (target, position) = (
        f["target_m"].as_f64().unwrap(),
        f["position_m"].as_f64().unwrap(),
    );
    assert!(0.0 < position && position < target, "{f}");
}
