//! Landmarks on the bus, sim clock: `fusion.sim_robot` walks a 0.8 m circle with
//! slipping, drifting odometry and sights ring landmarks with its own camera;
//! `fusion.pose` maps them (EKF-SLAM) with no external Kinect at all. A scorer
//! compares the fused pose and raw odometry with the truth: the landmarks must keep
//! the robot at least 3x closer to the truth than odometry alone, and the same run
//! without landmarks must not (the improvement comes from them).

use ambit_runtime::launcher::RunOptions;
use ambit_runtime::{Actor, ActorError, Context, Ports, RunReport, Sub};
use ambit_schemas::{Odometry, Pose};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Empty {}

/// Position RMSE of `fused` and of `odometry` against `truth`, after 2 s.
struct Scorer {
    truth: Sub<Pose>,
    fused: Sub<Pose>,
    odometry: Sub<Odometry>,
    fused_err2: f64,
    odom_err2: f64,
    n: u64,
}

impl Actor for Scorer {
    const KIND: &'static str = "test.scorer";
    type Config = Empty;
    fn new(_: Empty, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            truth: ports.subscribe("truth")?,
            fused: ports.subscribe("fused")?,
            odometry: ports.subscribe("odometry")?,
            fused_err2: 0.0,
            odom_err2: 0.0,
            n: 0,
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let (Some(t), Some(f), Some(o)) = (
            self.truth.latest()?.copied(),
            self.fused.latest()?.copied(),
            self.odometry.latest()?.copied(),
        ) else {
            return Ok(());
        };
        if ctx.now_ns() > 2_000_000_000 {
            let d2 = |x: f64, y: f64| (x - t.position.x).powi(2) + (y - t.position.y).powi(2);
            self.fused_err2 += d2(f.position.x, f.position.y);
            self.odom_err2 += d2(o.position.x, o.position.y);
            self.n += 1;
        }
        Ok(())
    }
    fn results(&self) -> Option<serde_json::Value> {
        let n = self.n.max(1) as f64;
        Some(serde_json::json!({ "scorer": {
            "fused_rmse": (self.fused_err2 / n).sqrt(),
            "odometry_rmse": (self.odom_err2 / n).sqrt(),
            "samples": self.n,
        }}))
    }
}

/// Eight landmarks on a 2.2 m ring around the circle's centre (0, 0.8).
const LANDMARKS: &str = "[{ id = 1, position = [2.2, 0.8] }, { id = 2, position = [1.556, 2.356] }, \
{ id = 3, position = [0.0, 3.0] }, { id = 4, position = [-1.556, 2.356] }, \
{ id = 5, position = [-2.2, 0.8] }, { id = 6, position = [-1.556, -0.756] }, \
{ id = 7, position = [0.0, -1.4] }, { id = 8, position = [1.556, -0.756] }]";

fn run(with_landmarks: bool) -> RunReport {
    let landmarks = if with_landmarks { LANDMARKS } else { "[]" };
    let manifest = format!(
        r#"
[runtime]
cycle = "20ms"
clock = "sim"
duration = "60s"
seed = 3

[[actor]]
name = "robot"
kind = "fusion.sim_robot"
rate_hz = 50
publish = {{ truth = "robot/truth", odometry = "robot/odometry", landmarks = "robot/landmarks" }}
config = {{ start = [0.0, 0.0, 0.0], velocity = [0.09, 0.0, 0.1125], landmarks = {landmarks}, body = {{ slip = {{ scale_bias_sd = 0.1, yaw_bias_sd_per_m = 0.2 }} }} }}

[[actor]]
name = "fusion"
kind = "fusion.pose"
rate_hz = 50
subscribe = {{ odometry = "robot/odometry", landmarks = "robot/landmarks", robot_observed = "kinect/robot", skeleton = "human/skeleton" }}
publish = {{ robot = "map/robot", human = "map/human" }}
config = {{ filter = {{ initial = [0.0, 0.0, 0.0], initial_sigma = [0.01, 0.01, 0.01], odometry = {{ trans_per_m = 0.1, rot_per_m = 0.2, rot_per_rad = 0.1 }}, camera = {{ position = [0.0, 0.0, 0.8] }} }} }}

[[actor]]
name = "scorer"
kind = "test.scorer"
rate_hz = 50
subscribe = {{ truth = "robot/truth", fused = "map/robot", odometry = "robot/odometry" }}
"#
    );
    let mut reg = ambit_come_to_me::registry();
    reg.register::<Scorer>();
    ambit_testkit::run_manifest(
        "fusion_landmarks.toml",
        &manifest,
        &reg,
        &RunOptions::default(),
    )
    .unwrap()
}

#[test]
fn landmarks_on_the_bus_keep_the_robot_localised() {
    let r = run(true);
    let s = &r.results["scorer"];
    let f = &r.results["fusion"];
    eprintln!("with landmarks: {s} {f} {}", r.results["sim_robot"]);
    let fused = s["fused_rmse"].as_f64().unwrap();
    let odom = s["odometry_rmse"].as_f64().unwrap();
    assert!(s["samples"].as_u64().unwrap() > 2800, "{s}");
    assert_eq!(f["landmarks"]["in_map"], 8, "{f}");
    assert!(f["landmarks"]["updates"].as_u64().unwrap() > 300, "{f}");
    assert_eq!(f["bad_inputs"]["landmarks"], 0, "{f}");
    assert!(odom > 3.0 * fused, "landmarks must beat odometry 3x: {s}");

    let r = run(false);
    let s0 = &r.results["scorer"];
    eprintln!("without landmarks: {s0}");
    assert_eq!(r.results["fusion"]["landmarks"]["mapped"], 0);
    let (fused0, odom0) = (
        s0["fused_rmse"].as_f64().unwrap(),
        s0["odometry_rmse"].as_f64().unwrap(),
    );
    // Same seed, same slip: without landmarks the filter is dead reckoning.
    assert!((odom0 - odom).abs() < 1e-9, "{s0} vs {s}");
    assert!(fused0 > 0.5 * odom0, "{s0}");
}
