//! Replay of MCAP recordings: `ambit replay` into a live run, and deterministic
//! re-simulation with `ambit run M --replay F --replace A`.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ambit_runtime::Manifest;
use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::recorder::read_recording;
use ambit_runtime::replay::{TimeBase, replace_with_replay};

const AMBIT: &str = env!("CARGO_BIN_EXE_ambit");

/// A counter source and a downstream chain: two relays and a checker.
const CHAIN: &str = "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"1s\"\nseed = 11\n\
    [[actor]]\nname = \"source\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"demo/a\" }\nconfig = { payload_bytes = 256, burst = 2 }\n\
    [[actor]]\nname = \"fwd\"\nkind = \"core.relay\"\nrate_hz = 50\nsubscribe = { in = \"demo/a\" }\npublish = { out = \"demo/b\" }\nconfig = { payload_bytes = 256 }\n\
    [[actor]]\nname = \"fwd2\"\nkind = \"core.relay\"\nrate_hz = 100\nsubscribe = { in = \"demo/b\" }\npublish = { out = \"demo/c\" }\nconfig = { payload_bytes = 256 }\n\
    [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = { in = \"demo/c\" }\nconfig = { payload_bytes = 256 }\n";

fn write_manifest(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Every message of a recording by topic: (log time, decoded JSON), in file order.
fn messages(file: &Path) -> BTreeMap<String, Vec<(u64, serde_json::Value)>> {
    let mut out: BTreeMap<String, Vec<_>> = BTreeMap::new();
    read_recording(file, |topic, t, data| {
        out.entry(topic.to_string())
            .or_default()
            .push((t, serde_json::from_slice(data).unwrap()));
    })
    .unwrap();
    out
}

#[test]
fn re_simulation_with_the_source_replaced_is_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let m = write_manifest(dir.path(), "chain.toml", CHAIN);
    let reg = ambit::registry();
    let checked = Manifest::load(&m).and_then(|m| m.check(&reg)).unwrap();
    let first = dir.path().join("first.mcap");
    let opts = RunOptions {
        record: Some(first.clone()),
        ..Default::default()
    };
    let r1 = launcher::run(&checked, &reg, &opts, Path::new(AMBIT)).unwrap();
    assert_eq!(r1.recording.as_ref().unwrap().dropped, 0);

    // Second run through the CLI: the source is replaced by the recording.
    let second = dir.path().join("second.mcap");
    let report = dir.path().join("second.json");
    let out = Command::new(AMBIT)
        .arg("run")
        .arg(&m)
        .arg("--replay")
        .arg(&first)
        .args(["--replace", "source", "--record"])
        .arg(&second)
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r2: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let kinds: Vec<_> = r2["actors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| (a["name"].as_str().unwrap(), a["kind"].as_str().unwrap()))
        .collect();
    assert_eq!(
        kinds,
        vec![
            ("replay", "core.replay"),
            ("fwd", "core.relay"),
            ("fwd2", "core.relay"),
            ("sink", "core.checker")
        ]
    );
    // 50 Hz x burst 2 x 1 s, every sample re-stamped exactly as recorded.
    assert_eq!(
        r2["results"]["replay"]["topics"]["demo/a"]["published"],
        100
    );
    assert_eq!(r2["results"]["replay"]["restamped"], 0);
    assert_eq!(r2["results"]["replay"]["late_max_ns"], 0);

    let (a, b) = (messages(&first), messages(&second));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        vec!["demo/a", "demo/b", "demo/c"]
    );
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (topic, msgs) in &a {
        assert_eq!(msgs.len(), 100, "{topic}");
        assert_eq!(msgs, &b[topic], "topic {topic} differs between the runs");
    }
    // The checker downstream saw the same stream in both runs.
    assert_eq!(r1.results["sink"], r2["results"]["sink"]);
    assert_eq!(r2["results"]["sink"]["received"], 100);
    assert_eq!(r2["results"]["sink"]["corrupt"], 0);
}

#[test]
fn the_rewrite_refuses_what_it_cannot_replay_and_keeps_the_manifest_order() {
    let dir = tempfile::tempdir().unwrap();
    let m = write_manifest(dir.path(), "chain.toml", CHAIN);
    let reg = ambit::registry();
    let checked = Manifest::load(&m).and_then(|m| m.check(&reg)).unwrap();
    let file = dir.path().join("only_c.mcap");
    let opts = RunOptions {
        record: Some(file.clone()),
        record_topics: Some(vec!["demo/c".into()]),
        ..Default::default()
    };
    launcher::run(&checked, &reg, &opts, Path::new(AMBIT)).unwrap();
    let err = replace_with_replay(&checked, &reg, &file, &["source".into()], TimeBase::Log)
        .err()
        .unwrap();
    assert!(
        err.contains("no topic `demo/a`") && err.contains("--record-topics demo/a"),
        "{err}"
    );
    let err = replace_with_replay(&checked, &reg, &file, &["nosuch".into()], TimeBase::Log)
        .err()
        .unwrap();
    assert!(
        err.contains("no actor `nosuch`") && err.contains("source, fwd"),
        "{err}"
    );
    let err = replace_with_replay(&checked, &reg, &file, &["sink".into()], TimeBase::Log)
        .err()
        .unwrap();
    assert!(err.contains("publish nothing"), "{err}");
    // Replacing fwd2 (publishes demo/c, which is recorded) works and removes it.
    let c = replace_with_replay(&checked, &reg, &file, &["fwd2".into()], TimeBase::Log).unwrap();
    let names: Vec<_> = c.manifest.actors.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, vec!["source", "fwd", "replay", "sink"]);
    assert_eq!(c.manifest.actors[2].rate_hz, 100.0);
}

#[test]
fn ambit_replay_into_a_live_checker_run_delivers_every_sample_intact() {
    let dir = tempfile::tempdir().unwrap();
    let src = write_manifest(
        dir.path(),
        "src.toml",
        "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"1s\"\n\
         [[actor]]\nname = \"source\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"demo/a\" }\nconfig = { payload_bytes = 256 }\n",
    );
    let reg = ambit::registry();
    let checked = Manifest::load(&src).and_then(|m| m.check(&reg)).unwrap();
    let file = dir.path().join("src.mcap");
    let opts = RunOptions {
        record: Some(file.clone()),
        ..Default::default()
    };
    launcher::run(&checked, &reg, &opts, Path::new(AMBIT)).unwrap();

    let chk = write_manifest(
        dir.path(),
        "chk.toml",
        // A deep buffer: a tick delayed by a loaded machine must not cost samples.
        "[runtime]\ncycle = \"20ms\"\nclock = \"real\"\nduration = \"4s\"\n\
         [[topic]]\nname = \"demo/a\"\nbuffer = 64\n\
         [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = { in = \"demo/a\" }\nconfig = { payload_bytes = 256 }\n",
    );
    let domain = format!("replaytest{}", std::process::id());
    let report = dir.path().join("chk.json");
    let mut run = Command::new(AMBIT)
        .arg("run")
        .arg(&chk)
        .args(["--domain", &domain, "--report"])
        .arg(&report)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Its subscriber exists once its scheduler runs.
    wait_live(&domain, "_metrics/main");
    let summary = dir.path().join("replay.json");
    let rep = Command::new(AMBIT)
        .arg("replay")
        .arg(&file)
        .args(["--domain", &domain, "--report"])
        .arg(&summary)
        .output()
        .unwrap();
    assert!(
        rep.status.success(),
        "{}",
        String::from_utf8_lossy(&rep.stderr)
    );
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    assert_eq!(s["topics"]["demo/a"]["published"], 50);
    // Recorded timing: samples are never early, so 50 samples 20 ms apart take at least
    // the recorded 980 ms (a lower bound: a loaded machine only makes it later).
    assert_eq!(s["recorded_span_ns"], 980_000_000u64);
    assert!(s["wall_ns"].as_u64().unwrap() >= 980_000_000, "{s}");
    assert!(run.wait().unwrap().success());
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let sink = &r["results"]["sink"];
    assert_eq!(sink["received"], 50, "{sink}");
    assert_eq!(sink["lost"], 0);
    assert_eq!(sink["lost_end_to_end"], 0); // origin numbers 1..=50 in order
    assert_eq!(sink["out_of_order"], 0);
    assert_eq!(sink["corrupt"], 0); // every payload's integrity pattern intact
}

/// A 1 s sim recording of a 50 Hz, 256 B counter on `demo/a` (50 samples, 980 ms apart
/// first to last).
fn record_source(dir: &Path) -> std::path::PathBuf {
    let src = write_manifest(
        dir,
        "src.toml",
        "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"1s\"\n\
         [[actor]]\nname = \"source\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"demo/a\" }\nconfig = { payload_bytes = 256 }\n",
    );
    let reg = ambit::registry();
    let checked = Manifest::load(&src).and_then(|m| m.check(&reg)).unwrap();
    let file = dir.join("src.mcap");
    let opts = RunOptions {
        record: Some(file.clone()),
        ..Default::default()
    };
    launcher::run(&checked, &reg, &opts, Path::new(AMBIT)).unwrap();
    file
}

/// A real-clock checker of `demo/a` whose `[[topic]]` table is not the defaults: a
/// blocking topic with a 64-sample buffer.
const BLOCKING_CHECKER: &str = "[runtime]\ncycle = \"20ms\"\nclock = \"real\"\nduration = \"4s\"\n\
    [[topic]]\nname = \"demo/a\"\nbuffer = 64\noverflow = \"block\"\n\
    [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = { in = \"demo/a\" }\nconfig = { payload_bytes = 256 }\n";

fn wait_live(domain: &str, topic: &str) {
    let t0 = Instant::now();
    while !ambit_runtime::bus::live_topics(Some(domain))
        .unwrap()
        .iter()
        .any(|t| t.topic == topic)
    {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "`{topic}` never went live in `{domain}`"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn ambit_replay_joins_a_topic_with_its_runs_limits_at_ten_times_speed() {
    let dir = tempfile::tempdir().unwrap();
    let file = record_source(dir.path());
    let chk = write_manifest(dir.path(), "chk.toml", BLOCKING_CHECKER);
    let domain = format!("replayspeed{}", std::process::id());
    let report = dir.path().join("chk.json");
    let mut run = Command::new(AMBIT)
        .arg("run")
        .arg(&chk)
        .args(["--domain", &domain, "--report"])
        .arg(&report)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Its subscriber exists once its scheduler runs.
    wait_live(&domain, "_metrics/main");
    // Default limits (a drop-oldest topic with an 8-sample buffer) would not open this
    // topic: the replay must take the live run's.
    let summary = dir.path().join("replay.json");
    let rep = Command::new(AMBIT)
        .arg("replay")
        .arg(&file)
        .args(["--domain", &domain, "--speed", "10", "--report"])
        .arg(&summary)
        .output()
        .unwrap();
    assert!(
        rep.status.success(),
        "{}",
        String::from_utf8_lossy(&rep.stderr)
    );
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    assert_eq!(s["recorded_span_ns"], 980_000_000u64);
    assert_eq!(s["topics"]["demo/a"]["published"], 50);
    // At 10x, the 980 ms span takes at least 98 ms: samples are never early. (That the
    // speed divides the recorded times is judged from below too, at 0.5x, in
    // `ambit_replay_started_first_creates_the_topic_with_the_manifests_limits`: an upper
    // bound on wall time would judge the machine.)
    assert_eq!(s["speed"], 10.0);
    assert!(s["wall_ns"].as_u64().unwrap() >= 98_000_000, "{s}");
    assert!(run.wait().unwrap().success());
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let sink = &r["results"]["sink"];
    assert_eq!(sink["received"], 50, "{sink}");
    assert_eq!(sink["lost"], 0);
    assert_eq!(sink["out_of_order"], 0);
    assert_eq!(sink["corrupt"], 0);
}

#[test]
fn ambit_replay_started_first_creates_the_topic_with_the_manifests_limits() {
    let dir = tempfile::tempdir().unwrap();
    let file = record_source(dir.path());
    let chk = write_manifest(dir.path(), "chk.toml", BLOCKING_CHECKER);
    let domain = format!("replayfirst{}", std::process::id());
    // Half speed: 2 s of replay, so the run below joins while it is still publishing.
    let summary = dir.path().join("replay.json");
    let mut rep = Command::new(AMBIT)
        .arg("replay")
        .arg(&file)
        .args(["--domain", &domain, "--speed", "0.5", "--manifest"])
        .arg(&chk)
        .arg("--report")
        .arg(&summary)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_live(&domain, "demo/a");
    let limits = ambit_runtime::replay::live_limits(&domain).unwrap()["demo/a"];
    assert_eq!(
        (limits.buffer, limits.overflow),
        (64, ambit_runtime::Overflow::Block)
    );
    let report = dir.path().join("chk.json");
    let run = Command::new(AMBIT)
        .arg("run")
        .arg(&chk)
        .args(["--domain", &domain, "--duration", "3s", "--report"])
        .arg(&report)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "the run could not join the replayed topic: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(rep.wait().unwrap().success());
    // At half speed the 980 ms span takes at least 1.96 s: the speed stretches the
    // recorded times (never early, so a lower bound only).
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    assert_eq!(s["topics"]["demo/a"]["published"], 50, "{s}");
    assert!(s["wall_ns"].as_u64().unwrap() >= 1_960_000_000, "{s}");
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let sink = &r["results"]["sink"];
    assert!(sink["received"].as_u64().unwrap() > 0, "{sink}");
    assert_eq!(sink["lost"], 0, "{sink}");
    assert_eq!(sink["corrupt"], 0);
}

#[test]
fn replace_across_processes_feeds_the_other_process_from_the_recording() {
    let dir = tempfile::tempdir().unwrap();
    let file = record_source(dir.path());
    // The replaced source lives in process `edge`, its consumer chain spans both.
    let m = write_manifest(
        dir.path(),
        "mp.toml",
        // Deep buffers and a second of slack: a loaded machine delays ticks, never drops.
        "[runtime]\ncycle = \"20ms\"\nclock = \"real\"\nduration = \"3s\"\n\
         [[topic]]\nname = \"demo/a\"\nbuffer = 64\n\
         [[topic]]\nname = \"demo/b\"\nbuffer = 64\n\
         [[actor]]\nname = \"source\"\nkind = \"core.counter\"\nrate_hz = 50\nprocess = \"edge\"\npublish = { out = \"demo/a\" }\nconfig = { payload_bytes = 256 }\n\
         [[actor]]\nname = \"fwd\"\nkind = \"core.relay\"\nrate_hz = 50\nsubscribe = { in = \"demo/a\" }\npublish = { out = \"demo/b\" }\nconfig = { payload_bytes = 256 }\n\
         [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nprocess = \"edge\"\nsubscribe = { in = \"demo/b\" }\nconfig = { payload_bytes = 256 }\n",
    );
    let report = dir.path().join("mp.json");
    let out = Command::new(AMBIT)
        .arg("run")
        .arg(&m)
        .arg("--replay")
        .arg(&file)
        .args(["--replace", "source", "--report"])
        .arg(&report)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let procs: Vec<_> = r["processes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(procs, vec!["main", "edge"]);
    let actors: Vec<_> = r["actors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| (a["name"].as_str().unwrap(), a["kind"].as_str().unwrap()))
        .collect();
    assert_eq!(
        actors,
        vec![
            ("replay", "core.replay"),
            ("fwd", "core.relay"),
            ("sink", "core.checker")
        ]
    );
    // The child ran the replay: all 50 recorded samples, through `fwd` in the launcher
    // and back to the checker in the child, intact and in order.
    assert_eq!(r["results"]["replay"]["topics"]["demo/a"]["published"], 50);
    let sink = &r["results"]["sink"];
    assert_eq!(sink["received"], 50, "{sink}");
    assert_eq!(sink["lost"], 0);
    assert_eq!(sink["lost_end_to_end"], 0);
    assert_eq!(sink["out_of_order"], 0);
    assert_eq!(sink["corrupt"], 0);
}
