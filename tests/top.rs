//! Live metrics: each scheduler thread publishes `_metrics/<process>` once a second, and
//! `ambit top` shows them; piped, it prints plain `key=value` lines.

use std::collections::BTreeMap;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const AMBIT: &str = env!("CARGO_BIN_EXE_ambit");

/// key=value fields of a line after its first two words.
fn fields(line: &str) -> BTreeMap<&str, &str> {
    line.split_whitespace()
        .skip(2)
        .filter_map(|kv| kv.split_once('='))
        .collect()
}

#[test]
fn top_shows_live_actor_and_topic_metrics_as_plain_lines_when_piped() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.toml");
    // 50 Hz source in main, its checker in a child process (two metrics topics).
    std::fs::write(
        &m,
        "[runtime]\ncycle = \"20ms\"\nclock = \"real\"\nduration = \"6s\"\n\
         [[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"demo/a\" }\n\
         [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nprocess = \"edge\"\nsubscribe = { in = \"demo/a\" }\n",
    )
    .unwrap();
    let domain = format!("toptest{}", std::process::id());
    let mut run = Command::new(AMBIT)
        .arg("run")
        .arg(&m)
        .args(["--domain", &domain])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        let live = ambit_runtime::bus::live_topics(Some(&domain)).unwrap();
        let n = live
            .iter()
            .filter(|t| t.topic.starts_with("_metrics/"))
            .count();
        if n == 2 {
            assert!(
                live.iter()
                    .any(|t| t.topic == "_metrics/edge" && t.type_name == "ambit::RunMetrics")
            );
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "no metrics topics: {live:?}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = Command::new(AMBIT)
        .args(["top", "--domain", &domain, "-n", "3"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        !text.contains('\x1b'),
        "no terminal codes on a pipe: {text:?}"
    );
    let blocks: Vec<&str> = text.split("refresh ").skip(1).collect();
    assert_eq!(blocks.len(), 3, "{text}");
    let last = blocks[2];
    assert!(last.starts_with(&format!("domain={domain} ")), "{last}");
    let line = |prefix: &str| {
        last.lines()
            .find(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("no `{prefix}` line in {last}"))
    };
    let src = fields(line("actor src "));
    assert_eq!(src["process"], "main");
    let ticks: u64 = src["ticks"].parse().unwrap();
    assert!(ticks >= 50, "{src:?}"); // at least a second at 50 Hz
    let p50: u64 = src["tick_p50_ns"].parse().unwrap();
    let p99: u64 = src["tick_p99_ns"].parse().unwrap();
    assert!(p50 > 0 && p99 >= p50 && p99 < 20_000_000, "{src:?}");
    assert!(src.contains_key("jitter_p99_ns") && src.contains_key("misses"));
    assert_eq!(src["restarts"], "0", "{src:?}");
    assert_eq!(fields(line("actor sink "))["process"], "edge");
    let topic = fields(line("topic demo/a "));
    let rate: f64 = topic["rate_hz"].parse().unwrap();
    assert!(
        (35.0..=65.0).contains(&rate),
        "50 Hz topic measured at {rate} Hz"
    );
    let published: u64 = topic["published"].parse().unwrap();
    let received: u64 = topic["received"].parse().unwrap();
    // Each process snapshots on its own second: the checker may lag by up to one.
    assert!(
        published >= 50 && received > 0 && received + 60 >= published,
        "{topic:?}"
    );
    assert_eq!(topic["lost"], "0");
    assert!(run.wait().unwrap().success());
}
