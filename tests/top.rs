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
    for b in &blocks {
        assert!(b.starts_with(&format!("domain={domain} ")), "{b}");
    }
    let line = |block: &str, prefix: &str| -> BTreeMap<String, String> {
        let l = block
            .lines()
            .find(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("no `{prefix}` line in {block}"));
        fields(l)
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    };
    let num = |f: &BTreeMap<String, String>, k: &str| -> u64 {
        f[k].parse().unwrap_or_else(|_| panic!("{k} in {f:?}"))
    };
    let last = blocks[2];
    let src = line(last, "actor src ");
    assert_eq!(src["process"], "main");
    assert!(src.contains_key("jitter_p99_ns") && src.contains_key("misses"));
    assert_eq!(src["restarts"], "0", "{src:?}");
    let (p50, p99) = (num(&src, "tick_p50_ns"), num(&src, "tick_p99_ns"));
    assert!(p50 > 0 && p99 >= p50, "{src:?}");
    assert_eq!(line(last, "actor sink ")["process"], "edge");
    // Counts, not rates: the counter publishes one sample per tick, and a snapshot counts
    // both at the same point of its thread's loop, so the topic's published count (summed
    // over the processes; the checker's process publishes none) is the source's ticks.
    // Snapshots only grow. (An early refresh may come before the main process's first
    // snapshot reached `top`: those blocks have no `actor src` line yet.)
    let mut published = Vec::new();
    for b in blocks.iter().filter(|b| b.contains("\nactor src ")) {
        let (src, topic) = (line(b, "actor src "), line(b, "topic demo/a "));
        assert_eq!(num(&topic, "published"), num(&src, "ticks"), "{b}");
        assert_eq!(topic["lost"], "0", "{b}");
        published.push(num(&topic, "published"));
    }
    assert!(published.windows(2).all(|w| w[0] <= w[1]), "{published:?}");
    assert!(
        published.last().is_some_and(|&p| p > 0),
        "the counter published: {published:?}"
    );
    let topic = line(last, "topic demo/a ");
    // The checker in the other process reads the stream too (its process snapshots on
    // its own second, so its count is not compared with the counter's).
    assert!(num(&topic, "received") > 0, "{topic:?}");
    // The rate is the published count over the time between snapshots: positive when
    // samples flow (its value depends on the machine, so it is not judged here).
    let rate: f64 = topic["rate_hz"].parse().unwrap();
    assert!(rate > 0.0, "{topic:?}");
    assert!(run.wait().unwrap().success());
}
