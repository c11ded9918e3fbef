//! Runs across processes through the real binary: cross-process delivery, refusal of a
//! mismatched type on a live bus, clean stop on SIGTERM, and a clean start after kill -9.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ambit_runtime::bus::live_topics;

const AMBIT: &str = env!("CARGO_BIN_EXE_ambit");

fn manifest(dir: &Path, duration: &str) -> PathBuf {
    let text = format!(
        "[runtime]\ncycle = \"20ms\"\nduration = \"{duration}\"\n\
         [[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = {{ out = \"demo/a\" }}\nconfig = {{ payload_bytes = 1024 }}\n\
         [[actor]]\nname = \"fwd\"\nkind = \"core.relay\"\nrate_hz = 50\nprocess = \"edge\"\nsubscribe = {{ in = \"demo/a\" }}\npublish = {{ out = \"demo/b\" }}\nconfig = {{ payload_bytes = 1024 }}\n\
         [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = {{ in = \"demo/b\" }}\nconfig = {{ payload_bytes = 1024 }}\n"
    );
    let p = dir.join("m.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs a manifest to its end in `domain`; returns the parsed report (asserts success).
fn run_to_report(m: &Path, domain: &str) -> serde_json::Value {
    let report = m.with_extension("report.json");
    let out = Command::new(AMBIT)
        .args([
            "run",
            m.to_str().unwrap(),
            "--domain",
            domain,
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
    serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap()
}

/// Starts `ambit run` in the background with a report file (stderr silenced).
fn spawn_run(m: &Path, domain: &str, report: &Path) -> std::process::Child {
    Command::new(AMBIT)
        .args([
            "run",
            m.to_str().unwrap(),
            "--domain",
            domain,
            "--report",
            report.to_str().unwrap(),
        ])
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Sends a signal with kill(1) (no `unsafe` in tests).
fn signal(sig: &str, target: &str) {
    let ok = Command::new("kill")
        .args([sig, "--", target])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig} {target} failed");
}

fn domain(tag: &str) -> String {
    format!("test{tag}{}", std::process::id())
}

fn wait_for_topics(domain: &str, n: usize) {
    let t0 = Instant::now();
    while live_topics(Some(domain)).unwrap().len() < n {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "topics of {domain} never appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits until `n` samples of `topic` (a 1 KiB blob stream) have reached this process,
/// as one more subscriber of the live run: the stream flows, whatever the machine's
/// speed (20 s is the limit for a stream that never starts). Leaves the run's domain
/// when it returns.
fn wait_for_samples(domain: &str, topic: &str, n: usize) {
    let bus = ambit_runtime::Bus::new(domain, &format!("probe{}", std::process::id())).unwrap();
    let t0 = Instant::now();
    let limit = Duration::from_secs(20);
    let mut sub = loop {
        match bus.join::<ambit_schemas::Blob1K>(topic, Default::default()) {
            Ok(s) => break s,
            Err(e) => assert!(t0.elapsed() < limit, "{e}"),
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut got = 0;
    while got < n {
        got += sub.drain(|_| {}).unwrap();
        assert!(
            t0.elapsed() < limit,
            "{got} of {n} samples of {topic} arrived"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn actor<'a>(r: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    r["actors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["name"] == name)
        .unwrap_or_else(|| panic!("no actor {name} in {r}"))
}

fn topic_counts(r: &serde_json::Value, name: &str) -> (u64, u64) {
    let t = r["topics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == name)
        .unwrap_or_else(|| panic!("no topic {name} in {r}"));
    assert_eq!(t["lost"], 0, "{t}");
    (
        t["published"].as_u64().unwrap(),
        t["received"].as_u64().unwrap(),
    )
}

/// The chain `src -> demo/a -> fwd (process edge) -> demo/b -> sink` of [`manifest`],
/// judged by counts that hold at any machine speed: one sample per tick of the source,
/// the relay forwards each sample it received, and the sink got a gapless, in-order,
/// intact run of what the relay published (the last cycle's may still be in flight when
/// the run stops).
fn assert_chain_intact(r: &serde_json::Value) {
    assert_eq!(r["processes"].as_array().unwrap().len(), 2, "{r}");
    let (a_pub, a_got) = topic_counts(r, "demo/a");
    let (b_pub, b_got) = topic_counts(r, "demo/b");
    assert_eq!(actor(r, "src")["ticks"].as_u64(), Some(a_pub), "{r}");
    assert_eq!(
        b_pub, a_got,
        "the relay forwards every sample it reads: {r}"
    );
    let fwd = actor(r, "fwd");
    assert_eq!(fwd["process"], "edge");
    assert!(fwd["ticks"].as_u64().unwrap() > 0, "{fwd}");
    let sink = &r["results"]["sink"];
    assert_eq!(sink["received"].as_u64(), Some(b_got), "{sink}");
    assert!(b_got > 0 && b_got <= b_pub, "{r}");
    assert_eq!(sink["corrupt"], 0, "{sink}");
    assert_eq!(sink["out_of_order"], 0, "{sink}");
    assert_eq!(sink["lost"], 0, "{sink}");
    assert_eq!(sink["lost_end_to_end"], 0, "{sink}");
}

#[test]
fn chain_across_two_processes_delivers_everything() {
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), "1s");
    let d = domain("x");
    let r = run_to_report(&m, &d);
    assert_chain_intact(&r);
    // Clean stop: no service of the domain is left behind.
    assert!(live_topics(Some(&d)).unwrap().is_empty());
}

#[test]
fn check_refuses_a_type_mismatch_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(
        &p,
        "[runtime]\ncycle = \"20ms\"\n[[actor]]\nname = \"a\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"t\" }\n\
         [[actor]]\nname = \"b\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = { in = \"t\" }\nconfig = { payload_bytes = 4096 }\n",
    )
    .unwrap();
    let out = Command::new(AMBIT)
        .args(["check", p.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml:12:"), "{err}");
    assert!(err.contains("published as ambit::Blob64"), "{err}");
    let run = Command::new(AMBIT)
        .args(["run", p.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2), "run refuses what check refuses");
}

#[test]
fn a_live_topic_of_another_type_is_refused_at_run_time() {
    // Another participant already owns demo/a with a different payload type.
    let d = domain("m");
    let bus = ambit_runtime::Bus::new(&d, "intruder").unwrap();
    let counters = std::rc::Rc::new(ambit_runtime::metrics::TopicCounters::default());
    let _p = bus
        .publisher::<ambit_schemas::Blob64>(
            "demo/a",
            &Default::default(),
            Default::default(),
            counters,
        )
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), "1s");
    let out = Command::new(AMBIT)
        .args(["run", m.to_str().unwrap(), "--domain", &d])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("another payload type than ambit::Blob1K"),
        "{err}"
    );
}

#[test]
fn sigterm_stops_every_process_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), "60s");
    let d = domain("t");
    let report = dir.path().join("r.json");
    let mut child = spawn_run(&m, &d, &report);
    // The sink reads demo/b a cycle after the relay publishes it: once 3 samples went
    // by, it has read some.
    wait_for_samples(&d, "demo/b", 3);
    signal("-TERM", &child.id().to_string());
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "run did not stop on SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "{status:?}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_chain_intact(&r);
    assert!(
        live_topics(Some(&d)).unwrap().is_empty(),
        "{:?}",
        live_topics(Some(&d))
    );
}

#[test]
fn a_run_after_kill_9_starts_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), "60s");
    let d = domain("k");
    let mut child = Command::new(AMBIT)
        .args(["run", m.to_str().unwrap(), "--domain", &d])
        .stderr(Stdio::null())
        .process_group(0)
        .spawn()
        .unwrap();
    wait_for_topics(&d, 2);
    // SIGKILL to the process group we just created (launcher and child).
    let group = format!("-{}", child.id());
    signal("-KILL", &group);
    let _ = child.wait();
    // Until the orphaned child is gone too (kill -0 fails for an empty group).
    let t0 = Instant::now();
    while Command::new("kill")
        .args(["-0", "--", &group])
        .stderr(Stdio::null())
        .status()
        .unwrap()
        .success()
    {
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "the child survived SIGKILL"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // kill -9 leaves the dead nodes' services behind (another test's run may already have
    // cleaned them: every node creation removes dead nodes machine-wide).
    let r = run_to_report(&manifest(dir.path(), "1s"), &d);
    assert_chain_intact(&r);
    assert!(
        live_topics(Some(&d)).unwrap().is_empty(),
        "stale services cleaned: {:?}",
        live_topics(Some(&d))
    );
}

#[test]
fn echo_and_hz_read_a_live_topic() {
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), "30s");
    let d = domain("e");
    let mut child = Command::new(AMBIT)
        .args(["run", m.to_str().unwrap(), "--domain", &d])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_topics(&d, 2);
    let topics = Command::new(AMBIT)
        .args(["topics", "--domain", &d, "--json"])
        .output()
        .unwrap();
    let list: serde_json::Value = serde_json::from_slice(&topics.stdout).unwrap();
    assert!(
        list.as_array()
            .unwrap()
            .iter()
            .any(|t| t["topic"] == "demo/b" && t["type_name"] == "ambit::Blob1K"),
        "{list}"
    );
    let echo = Command::new(AMBIT)
        .args(["echo", "demo/a", "--domain", &d, "-n", "3"])
        .output()
        .unwrap();
    assert!(
        echo.status.success(),
        "{}",
        String::from_utf8_lossy(&echo.stderr)
    );
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&echo.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3);
    let seqs: Vec<u64> = lines
        .iter()
        .map(|l| l["header"]["seq"].as_u64().unwrap())
        .collect();
    assert!(seqs.windows(2).all(|w| w[1] == w[0] + 1), "{seqs:?}");
    assert_eq!(lines[0]["len"], 1024);
    let hz = Command::new(AMBIT)
        .args(["hz", "demo/a", "--domain", &d, "--windows", "2"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&hz.stdout);
    let rates: Vec<f64> = text
        .lines()
        .filter_map(|l| l.split(": ").nth(1)?.trim_end_matches(" Hz").parse().ok())
        .collect();
    // Two windows, each a count over its measured time: positive while the counter
    // publishes (the value is the machine's; benches judge rates, tests do not).
    assert_eq!(rates.len(), 2, "{text}");
    assert!(rates.iter().all(|r| r.is_finite() && *r > 0.0), "{rates:?}");
    signal("-TERM", &child.id().to_string());
    assert!(child.wait().unwrap().success());
}

#[test]
fn a_child_killed_with_sigkill_is_restarted_and_its_topics_reconnect() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.toml");
    let text = std::fs::read_to_string(manifest(dir.path(), "4s"))
        .unwrap()
        .replace(
            "process = \"edge\"\n",
            "process = \"edge\"\nrestart = \"on-failure\"\n",
        );
    std::fs::write(&m, text).unwrap();
    let d = domain("r");
    let report = dir.path().join("r.json");
    let mut run = spawn_run(&m, &d, &report);
    // The first incarnation of the child relays.
    wait_for_samples(&d, "demo/b", 10);
    let pgrep = Command::new("pgrep")
        .args(["-P", &run.id().to_string()])
        .output()
        .unwrap();
    let child: i32 = String::from_utf8_lossy(&pgrep.stdout)
        .lines()
        .next()
        .expect("the edge child")
        .trim()
        .parse()
        .unwrap();
    signal("-KILL", &child.to_string());
    assert!(run.wait().unwrap().success());
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let edge = &r["processes"][1];
    assert_eq!(edge["restarts"], 1, "{r}");
    assert!(edge["failure"].is_null(), "{edge}");
    assert_ne!(edge["pid"], child, "a new incarnation");
    // Counts and order, whatever the machine's speed. The report's topic counters are
    // the second incarnation's: it forwards every sample it reads ...
    let (a_pub, a_got) = topic_counts(&r, "demo/a");
    let (b_pub, b_got) = topic_counts(&r, "demo/b");
    assert_eq!(actor(&r, "src")["ticks"].as_u64(), Some(a_pub), "{r}");
    assert_eq!(b_pub, a_got, "{r}");
    let fwd = actor(&r, "fwd");
    assert!(
        fwd["ticks"].as_u64().unwrap() > 0 && b_pub > 0,
        "the second incarnation relays and reports its ticks: {fwd}"
    );
    // ... while the sink, never restarted, got the first incarnation's samples too
    // (more than the second one published) ...
    let sink = &r["results"]["sink"];
    assert_eq!(sink["received"].as_u64(), Some(b_got), "{sink}");
    assert!(b_got > b_pub, "{r}");
    // ... and the second one's: its port numbers demo/b from 1 again, so the sink sees
    // sequence numbers it saw before (out of order), then new ones without a gap.
    let ooo = sink["out_of_order"].as_u64().unwrap();
    assert!(ooo > 0 && ooo <= b_pub, "{sink}");
    assert_eq!(sink["lost"], 0, "{sink}");
    assert_eq!(sink["corrupt"], 0, "{sink}");
}
