//! `ambit-lab soak`, the fault-injecting soak.
//!
//! Its CI form, `ambit-lab soak --seconds 30 --json --without-come-to-me --load busy`
//! (real clock, 20 ms cycle, every CPU kept busy at normal priority, 1000 context msg/s
//! from the Python WebSocket producer speaking the acknowledged protocol with 1 in 25
//! malformed or NaN, the SIGKILL of the child process that holds the ingress while the
//! producer sends, one panicking actor), is a 30 s real-clock run: ignored in the
//! default suite, run by `.ci/run`. It is the test that kills the ingress's process at
//! 1000 msg/s and finds every valid message on the bus exactly once (the sink counts
//! each message by its number). It is judged by counts: no valid message lost or
//! duplicated, none invalid delivered, every bad one refused, both faults recovered
//! exactly once, the RSS flat after warm-up, and no deadline miss of the unaffected
//! actors outside the machine's stalls (the same run's bare loops).

use std::process::Command;

const LAB: &str = env!("CARGO_BIN_EXE_ambit-lab");

#[test]
#[ignore = "30 s real-clock soak with the Python producer (websockets: AMBIT_PYTHON); .ci/run runs it"]
fn a_30_second_soak_loses_nothing_and_recovers_from_both_faults() {
    let python = ambit_testkit::python_with(&["websockets"]);
    let out = Command::new(LAB)
        // The come-to-me graph is left out here: a debug build of its QP on a shared CI
        // machine misses deadlines that say nothing about the runtime (the release
        // `ambit-lab soak` carries it; see the README).
        .args([
            "soak",
            "--seconds",
            "30",
            "--json",
            "--without-come-to-me",
            "--load",
            "busy",
            "--python",
        ])
        .arg(&python)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let s: serde_json::Value = serde_json::from_str(stdout.trim())
        .unwrap_or_else(|e| panic!("{e}: {stdout}\n{}", String::from_utf8_lossy(&out.stderr)));
    let d = &s["detail"];
    let n = |v: &serde_json::Value| v.as_u64().unwrap_or_else(|| panic!("{s}"));
    assert_eq!(n(&s["lost"]), 0, "{s}");
    assert_eq!(n(&d["delivered_invalid"]), 0, "{s}");
    assert_eq!(n(&d["chain_lost"]), 0, "{s}");
    // The producer sends 2 in 50 bad (1 in 25), whatever it managed in total.
    let (valid, bad) = (n(&d["valid_sent"]), n(&d["bad_sent"]));
    assert!(valid > 0 && bad > 0, "{s}");
    assert!(
        bad * 25 >= valid + bad - 50 && bad * 25 <= valid + bad + 50,
        "{s}"
    );
    assert_eq!(n(&d["refused"]), bad, "every bad message is refused: {s}");
    // The ingress's process was killed while the producer sent: every valid message
    // reached the sink exactly once, some of them resent after the reconnect.
    assert_eq!(d["producer_form"], "ambit.ack/1", "{s}");
    assert!(n(&d["producer_reconnects"]) >= 1, "{s}");
    assert_eq!(n(&d["delivered_distinct"]), valid, "{s}");
    assert_eq!(n(&s["duplicates"]), 0, "{s}");
    assert_eq!(n(&d["delivered_unnumbered"]), 0, "{s}");
    assert_eq!(n(&d["producer_unacked_valid"]), 0, "{s}");
    assert_eq!(d["load"]["kind"], "busy", "{s}");
    // One panic, one SIGKILL: each recovered once.
    assert_eq!(n(&d["actor_restarts"]), 1, "{s}");
    assert_eq!(n(&d["process_restarts"]), 1, "{s}");
    assert!(n(&s["restarts"]) >= 2);
    assert!(d["killed_pid"].is_u64(), "{s}");
    assert!(d["producer"].as_str().unwrap().starts_with("python"), "{s}");
    // The main chain kept flowing through the kill and the panic, without a gap.
    assert!(n(&d["chain_received"]) > 0, "{s}");
    assert!(s["rss_growth_bytes"].as_i64().unwrap() <= 1 << 20, "{s}");
    // The misses are split into the machine's stalls and the rest, and the parts add up.
    let (raw, in_stalls, outside) = (
        n(&s["deadline_misses_unaffected"]),
        n(&d["misses_in_machine_stalls"]),
        n(&d["misses_outside_machine_stalls"]),
    );
    assert_eq!(in_stalls.min(raw) + outside, raw, "{s}");
    assert_eq!(
        outside, 0,
        "deadline misses outside the machine's stalls: {s}"
    );
}

/// Without a usable Python the soak refuses to start and names the fix.
#[test]
fn a_soak_without_python_names_the_fix() {
    let out = Command::new(LAB)
        .args([
            "soak",
            "--seconds",
            "30",
            "--python",
            "/nonexistent/python3",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent/python3"), "{err}");
    assert!(
        err.contains("--producer rust") && err.contains("websockets"),
        "{err}"
    );
}

/// A soak shorter than its fault schedule (panic at 10 %, kill at 20 %, warm-up to 30 %)
/// is refused before anything starts.
#[test]
fn a_soak_under_20_seconds_is_refused() {
    let out = Command::new(LAB)
        .args(["soak", "--seconds", "5", "--producer", "rust"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("at least 20 s (got 5 s)"), "{err}");
}
