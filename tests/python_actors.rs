//! `kind = "python"` actors run by the scheduler: a Python relay between two Rust actors
//! (`tests/fixtures/python/relay.{toml,py}`), on the sim clock and the real clock, with
//! its failures: an exception, a SIGKILL, a hung tick.
//!
//! Needs a Python with `iceoryx2==0.10.0` and the `ambit` package (`pip install
//! ./python`): `$AMBIT_PYTHON`, as `.ci/run` makes it. Ignored in the default suite; the
//! `--ignored` pass of `.ci/run` runs them.

use ambit_runtime::launcher::RunOptions;
use ambit_runtime::{RunError, RunReport};

const FIXTURE: &str = "tests/fixtures/python/relay.toml";

fn python() {
    let _ = ambit_testkit::python_with(&["iceoryx2", "ambit.actor"]);
}

/// The relay manifest with `extra` lines in the relay's table and `runtime` lines
/// replacing the runtime's clock/duration.
fn manifest(extra: &str, runtime: &str) -> String {
    let text = std::fs::read_to_string(FIXTURE).unwrap();
    let text = text.replace(
        "class = \"Relay\"\n",
        &format!("class = \"Relay\"\n{extra}\n"),
    );
    if runtime.is_empty() {
        text
    } else {
        text.replace("clock = \"sim\"\nduration = \"1s\"\n", runtime)
    }
}

fn run(text: &str) -> Result<RunReport, RunError> {
    ambit_testkit::run_manifest(FIXTURE, text, &ambit::registry(), &RunOptions::default())
}

fn result<'a>(r: &'a RunReport, actor: &str, key: &str) -> &'a serde_json::Value {
    &r.results[actor][key]
}

fn actor<'a>(r: &'a RunReport, name: &str) -> &'a ambit_runtime::metrics::ActorReport {
    r.actors.iter().find(|a| a.name == name).unwrap()
}

#[test]
#[ignore = "needs Python with iceoryx2 0.10 and the ambit package: AMBIT_PYTHON; .ci/run runs it"]
fn python_relay_runs_in_the_cycle_on_the_sim_clock_deterministically() {
    python();
    let a = run(&manifest("", "")).unwrap();
    // 1 s at 50 Hz: 50 counter samples, each relayed in its own cycle (topological order).
    assert_eq!(actor(&a, "relay").ticks, 50);
    assert_eq!(result(&a, "relay", "relayed"), 50);
    assert_eq!(result(&a, "relay", "origin_sum"), (1..=50).sum::<u64>());
    assert_eq!(result(&a, "checker", "received"), 50);
    assert_eq!(result(&a, "checker", "lost_end_to_end"), 0);
    assert_eq!(result(&a, "checker", "corrupt"), 0);
    // Same cycle: the checker sees each sample stamped at its own tick's time.
    assert_eq!(result(&a, "checker", "latency_ns")["max"], 1);
    // ctx.rng is random.Random(seed ^ fnv1a64(name)), as Rust actors seed theirs.
    let fnv = "relay".bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    });
    let py = ambit_testkit::python_with(&["random"]);
    let out = std::process::Command::new(py)
        .args([
            "-c",
            &format!(
                "import random; print(repr(random.Random({}).random()))",
                5 ^ fnv
            ),
        ])
        .output()
        .unwrap();
    let want: f64 = String::from_utf8_lossy(&out.stdout).trim().parse().unwrap();
    assert_eq!(result(&a, "relay", "first_draw").as_f64(), Some(want));
    // The same seed gives the same run, Python actor included.
    let b = run(&manifest("", "")).unwrap();
    assert_eq!(a.results, b.results);
}

#[test]
#[ignore = "needs Python with iceoryx2 0.10 and the ambit package: AMBIT_PYTHON; .ci/run runs it"]
fn safe_mode_and_stop_requests_from_python_reach_the_run() {
    python();
    let r = run(&manifest("config = { safe_at = 5, stop_at = 20 }", "")).unwrap();
    assert!(
        r.safe_mode,
        "ctx.enter_safe_mode() put the run in safe mode"
    );
    // The next release tells the actor (tick 5 asked, tick 6 sees it).
    assert_eq!(result(&r, "relay", "saw_safe_mode_at"), 6);
    // ctx.request_stop() in tick 20 ends the run after it: 21 ticks of 50.
    assert_eq!(actor(&r, "relay").ticks, 21);
    assert_eq!(result(&r, "relay", "relayed"), 21);
}

#[test]
#[ignore = "needs Python with iceoryx2 0.10 and the ambit package: AMBIT_PYTHON; .ci/run runs it"]
fn an_exception_in_tick_is_an_actor_error_with_the_traceback() {
    python();
    let e = run(&manifest("config = { raise_at = 5 }", "")).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("actor `relay`"), "{msg}");
    assert!(msg.contains("python exception in tick 5"), "{msg}");
    assert!(msg.contains("Traceback (most recent call last)"), "{msg}");
    assert!(msg.contains("relay.py\", line"), "{msg}");
    assert!(msg.contains("RuntimeError: boom at tick 5"), "{msg}");
}

#[test]
#[ignore = "needs Python with iceoryx2 0.10 and the ambit package: AMBIT_PYTHON; .ci/run runs it"]
fn results_too_large_for_a_tick_done_are_reported_not_lost_silently() {
    python();
    let r = run(&manifest("config = { results_bytes = 20000 }", "")).unwrap();
    let why = r.results["relay"]["stop_error"]
        .as_str()
        .unwrap_or_default();
    assert!(
        why.contains("more than the 16384 a TickDone holds"),
        "{:?}",
        r.results
    );
}

#[test]
#[ignore = "needs Python with iceoryx2 0.10 and the ambit package: AMBIT_PYTHON; .ci/run runs it"]
fn an_exception_in_init_fails_the_start_with_the_traceback() {
    python();
    let e = run(&manifest("config = { raise_in_init = true }", "")).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("python actor failed to start"), "{msg}");
    assert!(msg.contains("ValueError: refused in __init__"), "{msg}");
}

#[test]
#[ignore = "needs Python with iceoryx2 0.10 and the ambit package: AMBIT_PYTHON; .ci/run runs it"]
fn a_sigkilled_process_is_restarted_and_reconnects() {
    python();
    let text = manifest(
        "config = { kill_at = 10 }\nrestart = \"on-failure\"\nrestart_backoff = \"100ms\"",
        "",
    );
    let r = run(&text).unwrap();
    let relay = actor(&r, "relay");
    assert_eq!(relay.restarts, 1);
    // Killed in its 11th tick (200 ms); down until 300 ms (releases 220-280 ms skipped),
    // then the new process relays again until the end.
    assert_eq!(relay.ticks, 50 - 4);
    let received = result(&r, "checker", "received").as_u64().unwrap();
    let gaps = result(&r, "checker", "lost_end_to_end").as_u64().unwrap();
    assert!(
        received >= 35,
        "the restarted relay reconnected: {received}"
    );
    assert_eq!(
        received + gaps,
        50,
        "every sample arrived or is a counted gap"
    );
    assert_eq!(result(&r, "checker", "corrupt"), 0);
}

#[test]
#[ignore = "real clock: a Python tick sleeps past its deadline; .ci/run's --ignored pass runs it"]
fn a_hung_tick_on_the_real_clock_is_a_deadline_miss_not_a_hung_run() {
    python();
    // Tick 10 sleeps 0.3 s: 15 periods. The run goes on; the relay misses its deadlines.
    // The scheduler waits for a Python tick up to its deadline: 5 ms here, so that the
    // actors on its thread keep their 20 ms periods while it hangs.
    let text = manifest(
        "config = { sleep_at = 10, sleep_s = 0.3 }\ndeadline = \"5ms\"",
        "clock = \"real\"\nduration = \"1s\"\n",
    );
    let r = run(&text).unwrap();
    let relay = actor(&r, "relay");
    // The hang spans 15 releases: each waits to its deadline and is counted late.
    assert!(relay.deadline_misses >= 10, "{relay:?}");
    // A run that waited for the hung tick would have skipped its ~15 releases for every
    // actor: the counter ticks through them (50 releases in 1 s; a few may be skipped on
    // a loaded machine).
    let counter = actor(&r, "counter");
    assert!(counter.ticks >= 40, "{counter:?}");
    // Of the ~15 samples of the hang the relay's 8-sample buffer kept the newest 8.
    let published = actor(&r, "counter").ticks;
    let received = result(&r, "checker", "received").as_u64().unwrap();
    assert!(
        (5..=12).contains(&(published - received)),
        "{received} of {published}"
    );
}
