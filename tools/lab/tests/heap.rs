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
