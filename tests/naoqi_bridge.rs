//! `robot.naoqi` (python/ambit/naoqi.py) against the NAOqi stand-in
//! (python/ambit/naoqi_standin.py) over libqi's protocol on loopback TCP, with a probe
//! actor on the far side (`tests/fixtures/python/naoqi.{toml}`, `naoqi_probe.py`).
//!
//! Needs a Python with `qi==3.1.5`, `iceoryx2==0.10.0` and the `ambit` package:
//! `$AMBIT_PYTHON`, as `.ci/run` makes it. The ones starting Python are ignored in the
//! default suite; the `--ignored` pass of `.ci/run` runs them.
mod naoqi_support;

use std::process::{Command, Stdio};

use ambit_runtime::CheckedManifest;
use ambit_runtime::launcher::RunOptions;
use ambit_schemas::NAO_JOINTS;
use naoqi_support::*;
use serde_json::Value;

#[test]
fn the_python_joint_table_is_the_schemas_table() {
    let text = std::fs::read_to_string("python/ambit/nao_joints.py").unwrap();
    for j in NAO_JOINTS {
        let mimic = j.mimic.map_or("None".to_string(), |m| m.to_string());
        let row = format!(
            "JointSpec(\"{}\", {:?}, {:?}, {:?}, {mimic}),",
            j.name, j.lower, j.upper, j.max_velocity
        );
        assert!(
            text.contains(&row),
            "python/ambit/nao_joints.py lacks {row}"
        );
    }
    assert_eq!(text.matches("JointSpec(\"").count(), NAO_JOINTS.len());
}

/// `FSR_LEFT` / `FSR_RIGHT` of crates/mujoco/src/nao.rs (that crate builds with the
/// `mujoco` feature only): the Python bridge's table must be these numbers.
const FSR_LEFT: [[f64; 2]; 4] = [
    [0.07025, 0.0299],
    [0.07025, -0.0231],
    [-0.03025, 0.0299],
    [-0.02965, -0.0191],
];
const FSR_RIGHT: [[f64; 2]; 4] = [
    [0.07025, 0.0231],
    [0.07025, -0.0299],
    [-0.03025, 0.0191],
    [-0.02965, -0.0299],
];

/// The numbers of the `name = [...]` table in `text` (Rust or Python), in order.
fn table_numbers(text: &str, name: &str) -> Vec<f64> {
    let start = text.find(name).unwrap_or_else(|| panic!("no `{name}`"));
    let rest = &text[start..];
    let body = &rest[rest.find('=').unwrap() + 1..];
    // The table's end: Python's line ends in `]`, Rust's in `];` (its rows in `],`).
    let close = ["]\n", "];"]
        .iter()
        .filter_map(|end| body.find(end))
        .min()
        .unwrap();
    body[..=close]
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .filter(|t| t.contains('.'))
        .map(|t| t.parse().unwrap())
        .collect()
}

#[test]
fn the_fsr_positions_are_the_mujoco_bodys() {
    let rust = std::fs::read_to_string("crates/mujoco/src/nao.rs").unwrap();
    let python = std::fs::read_to_string("python/ambit/naoqi.py").unwrap();
    for (name, table) in [("FSR_LEFT", FSR_LEFT), ("FSR_RIGHT", FSR_RIGHT)] {
        let want: Vec<f64> = table.iter().flatten().copied().collect();
        assert_eq!(
            table_numbers(&rust, &format!("pub const {name}:")),
            want,
            "{name}"
        );
        assert_eq!(
            table_numbers(&python, &format!("{name} = ")),
            want,
            "{name}"
        );
    }
}

#[test]
fn the_fixture_url_comes_from_the_environment_and_an_unset_one_is_reported() {
    let text = std::fs::read_to_string(FIXTURE).unwrap();
    // With the default: checks (the variable is not set in the test environment).
    let unset = "${AMBIT_TEST_NAOQI_UNSET_22}";
    assert!(std::env::var("AMBIT_TEST_NAOQI_UNSET_22").is_err());
    let text = text.replace(URL_VAR, unset);
    let e = CheckedManifest::parse(FIXTURE, &text, &ambit::registry()).unwrap_err();
    let line = text.lines().position(|l| l.contains(unset)).unwrap() + 1;
    assert_eq!(e.0.len(), 1, "{e}");
    assert_eq!(e.0[0].line, line, "{e}");
    assert!(
        e.0[0]
            .message
            .contains("`AMBIT_TEST_NAOQI_UNSET_22` is not set"),
        "{e}"
    );
}

#[test]
#[ignore = "needs Python with qi 3.1.5, iceoryx2 0.10 and the ambit package: AMBIT_PYTHON; .ci/run runs it"]
fn the_stand_in_receives_the_clamped_targets_and_sensors_reach_the_bus() {
    let dir = tempfile::tempdir().unwrap();
    let record = dir.path().join("calls.json");
    let (child, endpoint, _out) = stand_in("tcp://127.0.0.1:0", &record);
    let sent_log = dir.path().join("sent.json");
    let report = run(&endpoint, "1.2s", &sent_log);
    terminate(child);
    let rec: Value = serde_json::from_str(&std::fs::read_to_string(&record).unwrap()).unwrap();
    let nao = &report.results["nao"];
    let probe = &report.results["probe"];

    // What the stand-in received is exactly what the bridge sent after clamping.
    let received: Vec<Vec<f64>> = calls(&rec, "setAngles")
        .map(|c| floats(&c["args"][1]))
        .collect();
    let log: Value = serde_json::from_str(&std::fs::read_to_string(&sent_log).unwrap()).unwrap();
    let sent: Vec<Vec<f64>> = log["angles"]
        .as_array()
        .unwrap()
        .iter()
        .map(floats)
        .collect();
    assert!(sent.len() > 20, "{nao} {probe}");
    assert_eq!(received, sent);
    assert_eq!(nao["sent"].as_u64(), Some(sent.len() as u64));
    // The names: every joint but RHipYawPitch (which mimics LHipYawPitch), NAOqi's spelling.
    let names: Vec<&str> = NAO_JOINTS
        .iter()
        .filter(|j| j.mimic.is_none())
        .map(|j| j.name)
        .collect();
    for c in calls(&rec, "setAngles") {
        let n: Vec<&str> = c["args"][0]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        assert_eq!(n, names);
        assert_eq!(c["args"][2].as_f64(), Some(1.0));
    }
    // Within the URDF limits, and each step within one period at the speed limit.
    let specs: Vec<_> = NAO_JOINTS.iter().filter(|j| j.mimic.is_none()).collect();
    for w in sent.windows(2) {
        for (k, j) in specs.iter().enumerate() {
            assert!(
                w[1][k] >= j.lower && w[1][k] <= j.upper,
                "{} {}",
                j.name,
                w[1][k]
            );
            let step = (w[1][k] - w[0][k]).abs();
            assert!(
                step <= j.max_velocity * PERIOD_S + 1e-12,
                "{} {step}",
                j.name
            );
        }
    }
    // HeadYaw = 3.0 at tick 10: past its limit (2.08567) and its speed (8.26797 rad/s):
    // both clamps counted; the NaN (tick 20) refused; 6 silent cycles: 4 of them held.
    assert!(nao["clamped_position"].as_u64().unwrap() >= 1, "{nao}");
    assert!(nao["clamped_speed"].as_u64().unwrap() >= 1, "{nao}");
    // The 3.0 went out as one full-speed step (8.26797 rad/s for 20 ms) from the ramp.
    let full_step = NAO_JOINTS[0].max_velocity * PERIOD_S;
    let steps: Vec<f64> = sent.windows(2).map(|w| w[1][0] - w[0][0]).collect();
    assert_eq!(
        steps
            .iter()
            .filter(|d| (**d - full_step).abs() < 1e-12)
            .count(),
        1,
        "HeadYaw steps {steps:?}"
    );
    assert!(sent.iter().all(|a| a[0] <= 0.01 * 60.0 + full_step));
    assert_eq!(nao["refused_nan"], 1, "{nao}");
    assert!(nao["held_cycles"].as_u64().unwrap() >= 4, "{nao}");
    assert!(sent.iter().flatten().all(|x| x.is_finite()));
    // Stiffness sent once (the probe's stays 1.0); wakeUp on connect, rest() on stop, last.
    assert_eq!(calls(&rec, "setStiffnesses").count(), 1);
    assert_eq!(calls(&rec, "wakeUp").count(), 1);
    let last = rec.as_array().unwrap().last().unwrap();
    assert_eq!(last["method"], "rest", "the last call was {last}");
    assert_eq!(nao["rests"], 1);

    // Sensors: one getListData of all 44 keys per cycle the I/O thread served, each
    // answer published as JointState and Odometry, and every one reached the probe
    // (the last one or two may land after the probe's last tick).
    let reads: Vec<_> = calls(&rec, "getListData").collect();
    assert!(reads.iter().all(|c| c["args"][0] == 44));
    let published = nao["published"].as_u64().unwrap();
    let drops = nao["reply_drops"].as_u64().unwrap();
    assert!(published + drops + 2 >= reads.len() as u64 && published <= reads.len() as u64);
    let got = probe["received"]["joints"].as_u64().unwrap();
    assert!(got + 2 >= published && got <= published, "{probe} {nao}");
    // The IMU and the FSRs go out with the joints, every cycle, as sim.mujoco's types.
    for port in ["odom", "imu", "feet"] {
        assert_eq!(
            probe["received"][port], probe["received"]["joints"],
            "{port}"
        );
    }
    // The stand-in's values: upright (NAOqi's AccelerometerZ -9.81 is +9.81 of specific
    // force), 0.65 kg on each FSR (6.374 N), so each foot's CoP is the mean of its FSRs.
    let imu = &probe["imu"];
    assert_eq!(floats(&imu["accelerometer"]), [0.0, 0.0, 9.81], "{imu}");
    assert_eq!(floats(&imu["angle"]), [0.0, 0.0], "{imu}");
    assert_eq!(floats(&imu["gyrometer"]), [0.0, 0.0, 0.0], "{imu}");
    let feet = &probe["feet"];
    let per_fsr = 5.2 / 8.0 * 9.80665;
    for f in floats(&feet["fsr"]) {
        assert!((f - per_fsr).abs() < 1e-9, "{feet}");
    }
    assert!((feet["total_normal_force"].as_f64().unwrap() - 8.0 * per_fsr).abs() < 1e-9);
    assert_eq!(feet["loaded"], serde_json::json!([1, 1]));
    let cop = floats(&feet["cop"]);
    for (k, table) in [FSR_LEFT, FSR_RIGHT].iter().enumerate() {
        for axis in 0..2 {
            let mean = table.iter().map(|p| p[axis]).sum::<f64>() / 4.0;
            assert!((cop[2 * k + axis] - mean).abs() < 1e-12, "{feet}");
        }
    }
    // Every tick queued a cycle or counted its drop.
    let ticks = nao["ticks"].as_u64().unwrap();
    assert!(ticks >= 50, "{nao}");
    assert!(reads.len() as u64 + nao["command_drops"].as_u64().unwrap() + 2 >= ticks);
    assert_eq!(nao["connections"], 1);
    assert!(!report.safe_mode);
    assert_eq!(nao["battery"].as_f64(), Some(0.9));
}

#[test]
#[ignore = "needs Python with qi 3.1.5, iceoryx2 0.10 and the ambit package: AMBIT_PYTHON; .ci/run runs it"]
fn a_killed_stand_in_is_reconnected_in_safe_mode_and_left_resting() {
    let dir = tempfile::tempdir().unwrap();
    let (first, endpoint, out) = stand_in("tcp://127.0.0.1:0", &dir.path().join("first.json"));
    let second_record = dir.path().join("second.json");
    let (url, rec) = (endpoint.clone(), second_record.clone());
    // Once the bridge reads its sensors, kill the robot (SIGKILL: no record, no goodbye)
    // and bring it back on the same port; the bridge's backoff (50 ms doubling to 0.5 s)
    // finds it again.
    let restarter = std::thread::spawn(move || {
        let mut out = out;
        assert!(out.any(|l| l.is_ok_and(|l| l == "serving")));
        let mut first = first;
        first.kill().unwrap();
        first.wait().unwrap();
        stand_in(&url, &rec)
    });
    let report = run(&endpoint, "4s", &dir.path().join("sent.json"));
    let (second, _, _second_out) = restarter.join().unwrap();
    terminate(second);
    let nao = &report.results["nao"];
    assert_eq!(nao["connections"], 2, "{nao}");
    assert!(!nao["errors"].as_array().unwrap().is_empty(), "{nao}");
    // A lost link puts the run in safe mode: the new connection rests the robot, sends
    // no targets, and the sensors flow again.
    assert!(report.safe_mode);
    let rec: Value =
        serde_json::from_str(&std::fs::read_to_string(&second_record).unwrap()).unwrap();
    let methods: Vec<&str> = rec
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["method"].as_str().unwrap())
        .collect();
    assert_eq!(methods.first(), Some(&"rest"), "{methods:?}");
    assert_eq!(methods.last(), Some(&"rest"), "{methods:?}");
    assert!(!methods.contains(&"setAngles") && !methods.contains(&"wakeUp"));
    assert!(calls(&rec, "getListData").count() >= 5, "{methods:?}");
}

#[test]
#[ignore = "needs Python with qi 3.1.5, iceoryx2 0.10 and the ambit package: AMBIT_PYTHON; .ci/run runs it"]
fn walk_commands_go_to_naos_walk_normalised_and_odometry_comes_back() {
    let dir = tempfile::tempdir().unwrap();
    let record = dir.path().join("calls.json");
    let (child, endpoint, _out) = stand_in("tcp://127.0.0.1:0", &record);
    let text = std::fs::read_to_string(FIXTURE).unwrap();
    let start = text.find("[[actor]]\nname = \"probe\"").unwrap();
    let text = format!(
        "{}{}",
        &text[..start],
        r#"[[actor]]
name = "walker"
kind = "python"
rate_hz = 50
path = "naoqi_walker.py"
class = "Walker"
subscribe = { odom = { topic = "robot/odom", type = "Odometry", feedback = true } }
publish = { cmd = { topic = "walk/command", type = "WalkCommand" } }
"#
    )
    .replace(
        "subscribe = { targets = { topic = \"robot/joint_targets\", type = \"JointTargets\" } }",
        "subscribe = { walk = { topic = \"walk/command\", type = \"WalkCommand\" } }",
    )
    .replace(URL_VAR, &endpoint)
    .replace("hold_cycles = 3", "walk = \"naoqi\"");
    let report =
        ambit_testkit::run_manifest(FIXTURE, &text, &ambit::registry(), &RunOptions::default())
            .unwrap();
    terminate(child);
    let rec: Value = serde_json::from_str(&std::fs::read_to_string(&record).unwrap()).unwrap();
    // 0.05 m/s of 0.1 and 0.25 rad/s of 0.5: moveToward(0.5, 0, 0.5), every served cycle.
    let moves: Vec<Vec<f64>> = calls(&rec, "moveToward")
        .map(|c| floats(&c["args"]))
        .collect();
    assert!(moves.len() > 20, "{}", report.results["nao"]);
    assert!(moves.iter().all(|m| *m == [0.5, 0.0, 0.5]), "{moves:?}");
    assert_eq!(calls(&rec, "setAngles").count(), 0);
    // Every tick's command was sent, dropped (counted), or still queued at stop (2 at most).
    let nao = &report.results["nao"];
    let accounted = moves.len() as u64 + nao["command_drops"].as_u64().unwrap();
    let ticked = nao["moves"].as_u64().unwrap();
    assert!(accounted <= ticked && ticked <= accounted + 2, "{nao}");
    // The stand-in walked; its odometry reached the walker.
    let walker = &report.results["walker"];
    assert!(walker["received"].as_u64().unwrap() > 20, "{walker}");
    assert!(walker["x"].as_f64().unwrap() > 0.01, "{walker}");
}

#[test]
#[ignore = "needs Python with qi 3.1.5, iceoryx2 0.10 and the ambit package: AMBIT_PYTHON; .ci/run runs it"]
fn the_nao_come_to_me_graph_walks_the_stand_in_through_naos_walk() {
    const MANIFEST: &str = "manifests/nao-come-to-me.toml";
    let dir = tempfile::tempdir().unwrap();
    let record = dir.path().join("calls.json");
    let (child, endpoint, _out) = stand_in("tcp://127.0.0.1:0", &record);
    let text = std::fs::read_to_string(MANIFEST)
        .unwrap()
        .replace("${NAO_URL:-tcp://nao.local:9559}", &endpoint)
        .replace("seed = 1\n", "seed = 1\nduration = \"8s\"\n")
        // One demonstration instead of ten: the learner's start (before its first tick,
        // while the bridge already ticks on its own thread) is seconds in a debug build.
        .replace("prior = { episodes = 10,", "prior = { episodes = 1,");
    assert!(text.contains("prior = { episodes = 1,") && text.contains("duration"));
    let report =
        ambit_testkit::run_manifest(MANIFEST, &text, &ambit::registry(), &RunOptions::default())
            .unwrap();
    // Where the stand-in walked to, by its own odometry.
    let code = format!(
        "import qi; s = qi.Session(); s.connect('{endpoint}'); print('pose', list(s.service('ALMotion').getRobotPosition(True)))"
    );
    let out = Command::new(python())
        .args(["-c", &code])
        .stderr(Stdio::null())
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&out.stdout);
    let pose: Value = out
        .lines()
        .find_map(|l| l.strip_prefix("pose "))
        .and_then(|p| serde_json::from_str(p).ok())
        .unwrap_or_else(|| panic!("no pose from the stand-in: {out}"));
    terminate(child);
    let rec: Value = serde_json::from_str(&std::fs::read_to_string(&record).unwrap()).unwrap();
    let nao = &report.results["nao"];
    // The learner's commands went to NAO's walk, none to the joints; within [-1, 1].
    let moves: Vec<Vec<f64>> = calls(&rec, "moveToward")
        .map(|c| floats(&c["args"]))
        .collect();
    assert!(moves.len() > 20, "{nao}");
    assert!(moves.iter().flatten().all(|v| v.abs() <= 1.0));
    assert_eq!(calls(&rec, "setAngles").count(), 0);
    assert!(nao["moves"].as_u64().unwrap() > 20, "{nao}");
    // The robot's odometry came back to the task, fusion and belief (Rust subscribers:
    // the topic's counter is theirs), with the IMU, the feet and the fall predicate.
    let topic = |name: &str| {
        report
            .topics
            .iter()
            .find(|t| t.name == name)
            .unwrap_or_else(|| panic!("no topic {name}"))
    };
    assert!(nao["published"].as_u64().unwrap() > 20, "{nao}");
    let task_ticks = report
        .actors
        .iter()
        .find(|a| a.name == "task")
        .unwrap()
        .ticks;
    assert!(task_ticks > 20, "the task ticked {task_ticks} times");
    let odom = topic("robot/odometry");
    assert!(odom.received >= task_ticks, "{odom:?} {nao}");
    assert!(topic("walk/stability").received > 20);
    assert_eq!(nao["falls"], 0, "{nao}");
    assert!(!report.safe_mode);
    // The stand-in walked where moveToward sent it (commands are forward or turning).
    let pose = floats(&pose);
    assert!(
        pose[0].hypot(pose[1]) > 0.01 || pose[2].abs() > 0.05,
        "{pose:?}"
    );
    let last = rec.as_array().unwrap().last().unwrap();
    assert_eq!(last["method"], "rest", "the last call was {last}");
}
