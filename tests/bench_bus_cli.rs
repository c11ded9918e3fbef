//! `ambit bench bus` runs end to end (a short form): both paths, every payload size, the
//! back-to-back pairs, a complete, lossless stream, and the one-sided throughput runs. Its figures are the bench's,
//! not this test's: it checks the report's shape and counts only.

use std::process::Command;

const AMBIT: &str = env!("CARGO_BIN_EXE_ambit");

#[test]
fn bench_bus_reports_every_case_from_back_to_back_pairs_with_nothing_lost() {
    let out = Command::new(AMBIT)
        .args(["bench", "bus", "--json", "--round-trips", "200"])
        .args(["--messages", "5000", "--pairs", "2", "--sides"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(r["pairs"], 2);
    let sizes: Vec<u64> = r["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            assert_eq!(c["pairs_ratio_p50"].as_array().unwrap().len(), 2, "{c}");
            for side in ["ambit", "raw_iceoryx2"] {
                let p50 = c[side]["p50_ns"].as_f64().unwrap();
                let p99 = c[side]["p99_ns"].as_f64().unwrap();
                assert!(p50 > 0.0 && p99 >= p50, "{c}");
            }
            assert!(c["ratio_p50"].as_f64().unwrap() > 0.0, "{c}");
            c["payload_bytes"].as_u64().unwrap()
        })
        .collect();
    assert_eq!(sizes, [64, 1024, 4096]);
    let t = &r["throughput"];
    // Blocking topics: the stream arrives whole on both paths.
    assert_eq!(t["lost"], 0, "{t}");
    assert_eq!(t["raw_lost"], 0, "{t}");
    assert!(t["ambit_msgs_per_s"].as_f64().unwrap() > 0.0, "{t}");
    assert!(t["raw_iceoryx2_msgs_per_s"].as_f64().unwrap() > 0.0, "{t}");
    // The fastest run of each path, and every pair's rates behind the medians.
    assert!(t["best_ratio"].as_f64().unwrap() > 0.0, "{t}");
    let pairs = r["pairs"].as_u64().unwrap() as usize;
    for side in ["ambit_pairs_msgs_per_s", "raw_iceoryx2_pairs_msgs_per_s"] {
        assert_eq!(t[side].as_array().unwrap().len(), pairs, "{t}");
    }
    assert!(r["cpus"].is_null(), "not pinned without --pin: {r}");
    // --sides: Ambit's ports on one side only, each against raw on both, lossless too.
    for side in ["ambit_publisher", "ambit_subscriber"] {
        let s = &r["throughput_sides"][side];
        assert_eq!(
            s["pairs_ratio"].as_array().unwrap().len(),
            pairs,
            "{side}: {s}"
        );
        assert!(s["ratio"].as_f64().unwrap() > 0.0, "{side}: {s}");
        assert_eq!(s["lost"], 0, "{side}: {s}");
    }
}
