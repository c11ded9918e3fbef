//! The soak in its CI form: `ambit soak --seconds 30 --json --without-come-to-me` (real
//! clock, 20 ms cycle, 1000 context msg/s from the Python WebSocket producer with 1 in 25
//! malformed or NaN, one SIGKILLed child process, one panicking actor). No valid message may be lost, every bad one must be
//! refused, both faults recovered, and the RSS must stay flat after warm-up.

use std::process::Command;

#[test]
fn a_30_second_soak_loses_nothing_and_recovers_from_both_faults() {
    let python = ambit_testkit::python_with(&["websockets"]);
    let out = Command::new(env!("CARGO_BIN_EXE_ambit"))
        // The come-to-me graph is left out here: a debug build of its QP on a shared CI
        // machine misses deadlines that say nothing about the runtime (the release
        // `ambit soak` carries it; see the README).
        .args([
            "soak",
            "--seconds",
            "30",
            "--json",
            "--without-come-to-me",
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
    // 1000 msg/s for the 29 s the producer runs, 2 in 50 of them bad.
    let (valid, bad) = (n(&d["valid_sent"]), n(&d["bad_sent"]));
    assert!(valid + bad >= 25_000, "the producer fell behind: {s}");
    assert!(
        bad * 25 >= valid + bad - 50 && bad * 25 <= valid + bad + 50,
        "{s}"
    );
    assert_eq!(n(&d["refused"]), bad, "every bad message is refused: {s}");
    assert_eq!(n(&d["actor_restarts"]), 1, "{s}");
    assert_eq!(n(&d["process_restarts"]), 1, "{s}");
    assert!(n(&s["restarts"]) >= 2);
    assert!(d["killed_pid"].is_u64(), "{s}");
    assert!(d["producer"].as_str().unwrap().starts_with("python"), "{s}");
    // The main chain saw every sample after the kill and the panic.
    assert!(n(&d["chain_received"]) >= 1_450, "{s}");
    assert!(s["rss_growth_bytes"].as_i64().unwrap() <= 1 << 20, "{s}");
    // Misses are judged against the same run's bare loops: this VM's host pauses its
    // vCPUs for up to 65 ms every 120 s, and a 30 s soak that spans one such stall
    // misses ~20 ticks the idle loops miss too (CI saw 20, all 20 inside the stall).
    // Outside the stalls: 0 on an idle machine; allow a handful of ticks preempted by
    // the shared CI machine among the 5 x 1500 of the unaffected actors.
    let (raw, in_stalls, outside) = (
        n(&s["deadline_misses_unaffected"]),
        n(&d["misses_in_machine_stalls"]),
        n(&d["misses_outside_machine_stalls"]),
    );
    assert_eq!(in_stalls.min(raw) + outside, raw, "{s}");
    assert!(outside <= 15, "{s}");
}

/// Without a usable Python the soak refuses to start and names the fix.
#[test]
fn a_soak_without_python_names_the_fix() {
    let out = Command::new(env!("CARGO_BIN_EXE_ambit"))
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
