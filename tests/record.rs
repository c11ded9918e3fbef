//! Recording to MCAP: every published sample, one channel per topic with a JSON Schema,
//! across processes, readable by the official Python reader, and readable after kill -9.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::recorder::read_recording;
use ambit_runtime::{ClockKind, Manifest};

const AMBIT: &str = env!("CARGO_BIN_EXE_ambit");

const CHAIN: &str = "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"2s\"\n\
    [[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"demo/a\" }\nconfig = { payload_bytes = 256, burst = 3 }\n\
    [[actor]]\nname = \"fwd\"\nkind = \"core.relay\"\nrate_hz = 50\nprocess = \"edge\"\nsubscribe = { in = \"demo/a\" }\npublish = { out = \"demo/b\" }\nconfig = { payload_bytes = 256 }\n\
    [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = { in = \"demo/b\" }\nconfig = { payload_bytes = 256 }\n";

fn record(
    text: &str,
    clock: ClockKind,
    topics: Option<Vec<String>>,
    file: &std::path::Path,
) -> ambit_runtime::RunReport {
    let reg = ambit::registry();
    // Child processes re-read the manifest from its file.
    let path = file.with_extension("toml");
    std::fs::write(&path, text).unwrap();
    let checked = Manifest::load(&path)
        .and_then(|m| m.check(&reg))
        .unwrap_or_else(|d| panic!("{d}"));
    let opts = RunOptions {
        clock: Some(clock),
        record: Some(file.to_path_buf()),
        record_topics: topics,
        ..Default::default()
    };
    launcher::run(&checked, &reg, &opts, std::path::Path::new(AMBIT)).unwrap()
}

#[test]
fn every_published_sample_is_recorded_with_its_schema() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.mcap");
    let report = record(CHAIN, ClockKind::Sim, None, &file);
    let mut first_b = None;
    let info = read_recording(&file, |topic, t, data| {
        if topic == "demo/b" && first_b.is_none() {
            first_b = Some((
                t,
                serde_json::from_slice::<ambit_schemas::Blob256>(data).unwrap(),
            ));
        }
    })
    .unwrap();
    assert!(info.has_summary && info.truncated.is_none());
    for t in &report.topics {
        let c = info.channels.iter().find(|c| c.topic == t.name).unwrap();
        assert_eq!(c.messages, t.published, "{}", t.name);
        assert_eq!(c.schema, t.type_name);
        assert_eq!(c.encoding, "json");
    }
    assert_eq!(info.messages, 600); // 50 Hz x 3 per tick x 2 s, on two topics
    let rec = report.recording.unwrap();
    assert_eq!((rec.messages, rec.dropped), (600, 0));
    // Sim time: the first relayed sample is stamped at the first release, seq 1, intact.
    let (t, b) = first_b.unwrap();
    assert_eq!((t, b.header.seq, b.header.stamp_ns), (0, 1, 0));
    assert_eq!(
        ambit_actors::core::blob_port::check_pattern(&b.data[..b.len as usize]),
        Some(1)
    );
}

#[test]
fn a_topic_selection_records_only_those_topics() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sel.mcap");
    record(CHAIN, ClockKind::Sim, Some(vec!["demo/b".into()]), &file);
    let info = read_recording(&file, |_, _, _| {}).unwrap();
    assert_eq!(info.channels.len(), 1);
    assert_eq!(
        (info.channels[0].topic.as_str(), info.channels[0].messages),
        ("demo/b", 300)
    );
}

/// A 1 s real-clock recording of [`CHAIN`] with `fwd` in the child process `edge`: the
/// file and the number of `demo/b` messages in it, checked against the run's counters.
fn multi_process_recording(dir: &std::path::Path) -> (std::path::PathBuf, u64) {
    let file = dir.join("mp.mcap");
    let real = CHAIN
        .replace("clock = \"sim\"", "clock = \"real\"")
        .replace("duration = \"2s\"", "duration = \"1s\"");
    let report = record(&real, ClockKind::Real, None, &file);
    assert_eq!(report.processes.len(), 2);
    let info = read_recording(&file, |_, _, _| {}).unwrap();
    assert!(info.has_summary && info.truncated.is_none());
    assert_eq!(info.channels.len(), 2, "{info:?}");
    for t in &report.topics {
        let c = info
            .channels
            .iter()
            .find(|c| c.topic == t.name)
            .unwrap_or_else(|| panic!("no channel {} (the child's topic is merged in)", t.name));
        assert_eq!(c.messages, t.published, "{}", t.name);
        assert!(c.messages > 0, "{}", t.name);
    }
    let b = info.channels.iter().find(|c| c.topic == "demo/b").unwrap();
    (file, b.messages)
}

#[test]
fn a_multi_process_recording_is_one_file() {
    let dir = tempfile::tempdir().unwrap();
    multi_process_recording(dir.path());
}

#[test]
#[ignore = "needs Python with mcap: AMBIT_PYTHON; .ci/run runs it"]
fn a_multi_process_recording_is_read_by_the_official_python_reader() {
    let dir = tempfile::tempdir().unwrap();
    let (file, b_messages) = multi_process_recording(dir.path());
    let py = ambit_testkit::python_with(&["mcap"]);
    let script = r#"
import json, sys
from mcap.reader import make_reader
with open(sys.argv[1], "rb") as f:
    r = make_reader(f)
    s = r.get_summary()
    counts = {c.topic: s.statistics.channel_message_counts[i] for i, c in s.channels.items()}
    schemas = {c.topic: s.schemas[c.schema_id].name for c in s.channels.values()}
    enc = {s.schemas[c.schema_id].encoding for c in s.channels.values()}
    first = None
    for schema, channel, message in r.iter_messages(topics=["demo/b"]):
        first = json.loads(message.data); break
print(json.dumps({"counts": counts, "schemas": schemas, "encodings": sorted(enc), "first": first}))
"#;
    let out = Command::new(py)
        .args(["-c", script])
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["counts"]["demo/b"], b_messages);
    assert_eq!(v["schemas"]["demo/a"], "ambit::Blob256");
    assert_eq!(v["encodings"], serde_json::json!(["jsonschema"]));
    assert_eq!(v["first"]["len"], 256);
    assert!(v["first"]["header"]["seq"].as_u64().unwrap() >= 1);
}

#[test]
fn a_recording_cut_by_kill_9_is_readable_up_to_its_last_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.toml");
    // Big samples at 1 kHz fill 256 KiB chunks quickly.
    std::fs::write(&m, "[runtime]\ncycle = \"20ms\"\n[[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 1000\npublish = { out = \"big\" }\nconfig = { payload_bytes = 4096 }\n").unwrap();
    let file = dir.path().join("cut.mcap");
    let mut child = Command::new(AMBIT)
        .args([
            "run",
            m.to_str().unwrap(),
            "--record",
            file.to_str().unwrap(),
        ])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0) < 2_000_000 {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "recording never grew"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill().unwrap(); // SIGKILL: no summary is written
    child.wait().unwrap();
    let info = read_recording(&file, |_, _, _| {}).unwrap();
    assert!(!info.has_summary);
    assert!(info.messages > 50, "{info:?}");
    assert_eq!(info.channels[0].topic, "big");
}

#[test]
fn a_sim_run_records_everything_even_when_it_outruns_the_writer() {
    // 20,000 samples in one burst-heavy second: far more than a port's queue holds, and the
    // sim clock runs as fast as the CPU: the taps wait for the writer instead of dropping.
    let text = "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"1s\"\n\
        [[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 1000\npublish = { out = \"burst\" }\nconfig = { payload_bytes = 64, burst = 20 }\n";
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("burst.mcap");
    let report = record(text, ClockKind::Sim, None, &file);
    let rec = report.recording.unwrap();
    assert_eq!((rec.messages, rec.dropped), (20_000, 0));
    let info = read_recording(&file, |_, _, _| {}).unwrap();
    assert_eq!(info.messages, 20_000);
}
