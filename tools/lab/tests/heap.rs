//! `ambit-lab heap`: after a 500-cycle warm-up, 10,000 cycles of a graph make no heap
//! operation, in any actor's tick or in the scheduler loops, in every process.
//!
//! The lab binary runs with `ambit_testkit::heap`'s trapping counting allocator; child
//! processes are the lab binary too and count their own. The come-to-me graph runs on
//! the sim clock in both conditions (its episode restarts fall inside the window and
//! are counted with the rest: none allocates after the first set-up), and on the real
//! clock with its scheduler threads; the two-process pipeline demo runs on the real
//! clock (it is a real-clock manifest). A negative control shows that an allocating
//! actor in a child process is caught, named and located.

use std::process::{Command, Output};

use serde_json::Value;

const LAB: &str = env!("CARGO_BIN_EXE_ambit-lab");
const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
const MANIFESTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../manifests");

fn heap(manifest: &str, extra: &[&str]) -> (Output, Value) {
    // From the workspace root: backtraces print source paths relative to it.
    let out = Command::new(LAB)
        .current_dir(ROOT)
        .arg("heap")
        .arg(manifest)
        .args(extra)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let v: Value = serde_json::from_str(stdout.trim()).unwrap_or_else(|e| {
        panic!(
            "{e}: {stdout}\nstderr:\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    (out, v)
}

/// Asserts that nothing in the window touched the heap; the failure message carries
/// the offenders and the backtraces of the first operations (from every process).
///
/// `min_ticks`: what each actor must have ticked. The sim clock runs every release; on
/// the real clock a late release is skipped (a busy machine's deadline misses), so
/// there it is only asked that each actor ticked through the window at all.
fn assert_steady_state_is_heap_free(
    manifest: &str,
    extra: &[&str],
    actors: usize,
    min_ticks: u64,
) -> Value {
    let (out, v) = heap(manifest, extra);
    let why = || {
        format!(
            "offenders: {}\n{}",
            v["offenders"],
            String::from_utf8_lossy(&out.stderr)
        )
    };
    assert!(out.status.success(), "{}", why());
    assert_eq!(v["window"]["cycles"], 10_000);
    assert!(v["cycles_run"].as_u64().unwrap() >= 10_500, "{v}");
    let map = v["actors"].as_object().unwrap();
    assert_eq!(map.len(), actors, "{v}");
    for (name, a) in map {
        assert_eq!(a["window"]["allocations"], 0, "{name}: {}", why());
        assert_eq!(a["window"]["frees"], 0, "{name}: {}", why());
        // Each actor ticked through the window (a down actor counts nothing).
        assert!(a["ticks"].as_u64().unwrap() >= min_ticks, "{name}: {v}");
    }
    assert_eq!(v["scheduler"]["window"]["allocations"], 0, "{}", why());
    assert_eq!(v["scheduler"]["window"]["frees"], 0, "{}", why());
    assert!(v["offenders"].as_array().unwrap().is_empty());
    v
}

fn come_to_me_sim(manifest: &str) {
    let path = format!("{MANIFESTS}/{manifest}");
    let v = assert_steady_state_is_heap_free(&path, &["--seed", "1"], 9, 10_500);
    // Episodes restart inside the window (about one per 30-60 s of sim time).
    let restarts = v["episode_restarts_in_window"].as_u64().unwrap();
    assert!(restarts >= 3, "{v}");
    // The set-up does allocate (actors built, ports connected): the warm-up saw it.
    assert!(
        v["actors"]["balancer"]["warmup"]["allocations"]
            .as_u64()
            .unwrap()
            > 0
    );
}

#[test]
fn come_to_me_with_context_touches_no_heap_after_warm_up() {
    come_to_me_sim("come-to-me.toml");
}

#[test]
fn come_to_me_without_context_touches_no_heap_after_warm_up() {
    come_to_me_sim("come-to-me-no-context.toml");
}

#[test]
#[ignore = "10,500 cycles of 20 ms on the real clock (210 s); .ci/run runs it"]
fn come_to_me_on_the_real_clock_touches_no_heap_after_warm_up() {
    let path = format!("{MANIFESTS}/come-to-me.toml");
    let v = assert_steady_state_is_heap_free(&path, &["--clock", "real", "--seed", "1"], 9, 1_000);
    assert_eq!(v["clock"], "real");
}

#[test]
#[ignore = "10,500 cycles of 20 ms on the real clock (210 s), two processes; .ci/run runs it"]
fn the_two_process_pipeline_demo_touches_no_heap_after_warm_up() {
    let path = format!("{MANIFESTS}/pipeline-demo.toml");
    let v = assert_steady_state_is_heap_free(&path, &[], 7, 1_000);
    assert_eq!(v["processes"], serde_json::json!(["main", "edge"]));
    assert_eq!(v["actors"]["checker"]["process"], "edge");
}

#[test]
fn an_allocating_actor_in_a_child_process_is_named_with_its_call_site() {
    let dir = std::env::temp_dir().join(format!("ambit-heap-neg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let manifest = dir.join("leaky.toml");
    std::fs::write(
        &manifest,
        "[runtime]\ncycle = \"20ms\"\nclock = \"real\"\n\
         [[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"a\" }\n\
         [[actor]]\nname = \"quiet\"\nkind = \"core.checker\"\nrate_hz = 50\nprocess = \"edge\"\nsubscribe = { in = \"a\" }\n\
         [[actor]]\nname = \"leaky\"\nkind = \"heap.allocating\"\nrate_hz = 50\nprocess = \"edge\"\n",
    )
    .unwrap();
    let (out, v) = heap(
        manifest.to_str().unwrap(),
        &["--warmup", "50", "--cycles", "50"],
    );
    std::fs::remove_dir_all(&dir).ok();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{v}\n{stderr}");
    let offenders = v["offenders"].as_array().unwrap();
    assert_eq!(offenders.len(), 1, "{v}");
    let o = offenders[0].as_str().unwrap();
    assert!(o.starts_with("actor `leaky` (process `edge`)"), "{o}");
    // The child process's trap located the allocation in the actor's tick.
    assert!(stderr.contains("allocation of 64 B"), "{stderr}");
    assert!(stderr.contains("tools/lab/src/heap.rs"), "{stderr}");
    assert!(stderr.contains("DynActor>::tick"), "{stderr}");
    // Its neighbours stay clean.
    assert_eq!(v["actors"]["quiet"]["window"]["allocations"], 0, "{v}");
    assert_eq!(v["actors"]["src"]["window"]["allocations"], 0, "{v}");
}

/// The context ingress hands `map/human` and `map/robot` to a WebSocket subscriber as
/// JSON every tick: serialising into a kept buffer and copying into the subscriber's
/// outbox, made by its client thread, touches no heap on the tick (the client thread's
/// own sends allocate, and are not a tick's).
#[test]
#[ignore = "18 s on the real clock with a WebSocket client; .ci/run runs it"]
fn the_ingress_fans_out_to_a_websocket_subscriber_without_touching_the_heap() {
    use std::io::Read as _;
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let dir = std::env::temp_dir().join(format!("ambit-heap-ws-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let manifest = dir.join("context-demo.toml");
    let text = std::fs::read_to_string(format!("{MANIFESTS}/context-demo.toml")).unwrap();
    assert!(text.contains("127.0.0.1:9870"));
    std::fs::write(
        &manifest,
        text.replace("127.0.0.1:9870", &format!("127.0.0.1:{port}")),
    )
    .unwrap();
    // 30 cycles of 100 ms to connect and subscribe, then 150 in the window.
    let mut child = Command::new(LAB)
        .current_dir(ROOT)
        .arg("heap")
        .arg(&manifest)
        .args(["--warmup", "30", "--cycles", "150"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let url = format!("ws://127.0.0.1:{port}/");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    let mut ws = loop {
        match tungstenite::connect(&url) {
            Ok((ws, _)) => break ws,
            Err(e) if std::time::Instant::now() < deadline => {
                let _ = e;
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            Err(e) => panic!("the ingress never listened on {url}: {e}"),
        }
    };
    for topic in ["map/human", "map/robot"] {
        ws.send(tungstenite::Message::text(format!(
            r#"{{"subscribe": "{topic}"}}"#
        )))
        .unwrap();
    }
    // Read until the run ends and closes the socket.
    let (mut human, mut robot, mut subscribed) = (0u64, 0u64, 0);
    while let Ok(m) = ws.read() {
        if let tungstenite::Message::Text(t) = m {
            let v: Value = serde_json::from_str(t.as_str()).unwrap();
            if v.get("subscribed").is_some() {
                subscribed += 1;
            } else if v.get("tracking_id").is_some() {
                human += 1; // HumanState
            } else if v.get("orientation").is_some() {
                robot += 1; // Pose
            } else {
                panic!("not a sample of map/human or map/robot: {v}");
            }
        }
    }
    let status = child.wait().unwrap();
    let (mut stdout, mut stderr) = (String::new(), String::new());
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut stdout)
        .unwrap();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let v: Value =
        serde_json::from_str(stdout.trim()).unwrap_or_else(|e| panic!("{e}: {stdout}\n{stderr}"));
    assert!(status.success(), "offenders: {}\n{stderr}", v["offenders"]);
    let ingress = &v["actors"]["ingress"];
    assert_eq!(ingress["window"]["allocations"], 0, "{v}\n{stderr}");
    assert_eq!(ingress["window"]["frees"], 0, "{v}\n{stderr}");
    // The subscriber got both topics through the window (50 Hz ticks for 15 s).
    assert_eq!(subscribed, 2);
    assert!(
        human >= 500 && robot >= 500,
        "human {human}, robot {robot}: {v}"
    );
}
