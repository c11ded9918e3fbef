//! Learning curves (CSV + SVG) and the `ambit learn` command end to end.

use ambit_learn::EpisodeStats;
use ambit_learn::curve::{curve_csv, curve_svg, moving_mean, write_curve};
use std::process::Command;

fn stats() -> Vec<EpisodeStats> {
    (0..4)
        .map(|k| EpisodeStats {
            episode: k,
            ret: [10.0, 30.0, 20.0, 40.0][k as usize],
            length: 5 + k as usize,
            epsilon: 0.5,
            mean_abs_delta: 0.25,
        })
        .collect()
}

#[test]
fn csv_and_svg_carry_every_episode() {
    let csv = curve_csv(&stats());
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "episode,return,length,epsilon,mean_abs_delta");
    assert_eq!(lines[2], "1,30,6,0.5,0.25");
    assert_eq!(lines.len(), 5);
    assert_eq!(
        moving_mean(&[10.0, 30.0, 20.0, 40.0], 2),
        vec![10.0, 20.0, 25.0, 30.0]
    );
    let svg = curve_svg(&stats(), "t<1>", 2, Some(35.0));
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("t&lt;1&gt;"));
    // Plot box x 60..620, y 30..330; returns span 10..40: episode 0 (10) is bottom left,
    // episode 3 (40) top right.
    let pts = svg
        .split("id=\"return\"")
        .nth(1)
        .unwrap()
        .split("points=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    assert_eq!(pts, "60.0,330.0 246.7,130.0 433.3,230.0 620.0,30.0");
    let dir = tempfile::tempdir().unwrap();
    let (c, s) = write_curve(&dir.path().join("sub"), "run", &stats(), "x", 2, None).unwrap();
    assert_eq!(std::fs::read_to_string(c).unwrap(), csv);
    assert!(std::fs::read_to_string(s).unwrap().contains("<polyline"));
}

#[test]
fn ambit_learn_cartpole_json_and_curve() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ambit"))
        .args([
            "learn", "cartpole", "--algo", "fql", "--seeds", "1", "--json", "--curve",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["env"], "CartPole-v1");
    assert_eq!(v["algo"], "fql");
    let seed = &v["seeds"][0];
    assert_eq!(seed["seed"], 0);
    let k = seed["episodes_to_solve"].as_u64().unwrap();
    assert!((100..=150).contains(&k), "episodes to solve {k}");
    assert!(seed["final_mean_return"].as_f64().unwrap() >= 475.0);
    assert_eq!(v["median_episodes_to_solve"].as_f64().unwrap(), k as f64);
    let csv = std::fs::read_to_string(dir.path().join("cartpole_fql_seed0.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + k as usize + 200);
    assert!(dir.path().join("cartpole_fql_seed0.svg").exists());

    let bad = Command::new(env!("CARGO_BIN_EXE_ambit"))
        .args(["learn", "cartpole", "--algo", "q"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("use six-rooms with --algo q"));
}
