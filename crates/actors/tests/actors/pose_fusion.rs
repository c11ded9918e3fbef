//! `perception.kinect_sim` + `fusion.pose` on the bus, sim clock: a test robot circles
//! in front of the simulated Kinect with drifting odometry; the fused `map/robot` must
//! track the truth within centimetres and `map/human` must locate the demonstrator.

use ambit_geom::wrap_angle;
use ambit_runtime::launcher::RunOptions;
use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Registry, RunReport, Sub};
use ambit_schemas::{HumanState, Odometry, Pose, Quat, Vec3};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Empty {}

/// NAO on a circle of 0.8 m around (2.8, 0) at 0.1 m/s; odometry over-reads distance
/// by 5 % and drifts 0.01 rad/s in yaw.
struct RobotCircle {
    truth: Pub<Pose>,
    odometry: Pub<Odometry>,
    fused: Sub<Pose>,
    human: Sub<HumanState>,
    odom: [f64; 3],
    prev: [f64; 3],
    err2: f64,
    odom_err2: f64,
    n: u64,
    human_distance_err: f64,
    human_n: u64,
}

fn truth_at(t: f64) -> [f64; 3] {
    let phi = -core::f64::consts::FRAC_PI_2 + 0.125 * t;
    [
        2.8 + 0.8 * phi.cos(),
        0.8 * phi.sin(),
        wrap_angle(phi + core::f64::consts::FRAC_PI_2),
    ]
}

impl Actor for RobotCircle {
    const KIND: &'static str = "test.robot_circle";
    type Config = Empty;
    fn new(_: Empty, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            truth: ports.publish("truth")?,
            odometry: ports.publish("odometry")?,
            fused: ports.subscribe("fused")?,
            human: ports.subscribe("human")?,
            odom: [0.0; 3],
            prev: truth_at(0.0),
            err2: 0.0,
            odom_err2: 0.0,
            n: 0,
            human_distance_err: 0.0,
            human_n: 0,
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let t = ctx.now_ns() as f64 * 1e-9;
        let now = truth_at(t);
        // Odometry: the true increment in the previous robot frame, distorted.
        let (s, c) = self.prev[2].sin_cos();
        let (gx, gy) = (now[0] - self.prev[0], now[1] - self.prev[1]);
        let (dx, dy) = (1.05 * (c * gx + s * gy), 1.05 * (-s * gx + c * gy));
        let dyaw = wrap_angle(now[2] - self.prev[2]) + 0.01 * ctx.period_s();
        let (s, c) = self.odom[2].sin_cos();
        self.odom = [
            self.odom[0] + c * dx - s * dy,
            self.odom[1] + s * dx + c * dy,
            wrap_angle(self.odom[2] + dyaw),
        ];
        self.prev = now;
        let odom = self.odom;
        self.odometry.publish_with(|m| {
            m.position = Vec3::new(odom[0], odom[1], 0.33);
            m.orientation = Quat::from_yaw(odom[2]);
        })?;
        self.truth.publish_with(|m| {
            m.position = Vec3::new(now[0], now[1], 0.0);
            m.orientation = Quat::from_yaw(now[2]);
            m.header.frame = 1;
        })?;
        if t > 2.0 {
            if let Some(f) = self.fused.latest()? {
                self.err2 += (f.position.x - now[0]).powi(2) + (f.position.y - now[1]).powi(2);
                // Odometry alone, aligned with the true start.
                let s0 = truth_at(0.0);
                let (s, c) = s0[2].sin_cos();
                let (ox, oy) = (
                    s0[0] + c * odom[0] - s * odom[1],
                    s0[1] + s * odom[0] + c * odom[1],
                );
                self.odom_err2 += (ox - now[0]).powi(2) + (oy - now[1]).powi(2);
                self.n += 1;
            }
            if let Some(h) = self.human.latest()?
                && h.visible == 1
            {
                self.human_distance_err += (h.distance - (3.9 - now[0]).hypot(0.9 - now[1])).abs();
                self.human_n += 1;
            }
        }
        Ok(())
    }
    fn results(&self) -> Option<serde_json::Value> {
        let n = self.n.max(1) as f64;
        Some(serde_json::json!({ "circle": {
            "fused_rmse": (self.err2 / n).sqrt(),
            "odometry_rmse": (self.odom_err2 / n).sqrt(),
            "samples": self.n,
            "human_distance_error": self.human_distance_err / self.human_n.max(1) as f64,
            "human_samples": self.human_n,
        }}))
    }
}

const MANIFEST: &str = r#"
[runtime]
cycle = "100ms"
clock = "sim"
duration = "40s"

[[actor]]
name = "robot"
kind = "test.robot_circle"
rate_hz = 50
publish = { truth = "robot/truth", odometry = "robot/odometry" }
subscribe = { fused = { topic = "map/robot", feedback = true }, human = { topic = "map/human", feedback = true } }

[[actor]]
name = "kinect"
kind = "perception.kinect_sim"
rate_hz = 30
subscribe = { robot_truth = "robot/truth" }
publish = { skeleton = "human/skeleton", robot_observed = "kinect/robot" }
config = { camera = { position = [0.0, 0.0, 0.8], pitch = 0.1 }, humans = [{ position = [3.9, 0.9], heading = 3.14159 }] }

[[actor]]
name = "fusion"
kind = "fusion.pose"
rate_hz = 50
subscribe = { odometry = "robot/odometry", robot_observed = "kinect/robot", skeleton = "human/skeleton" }
publish = { robot = "map/robot", human = "map/human" }
config = { filter = { initial = [2.9, -0.9, 0.05], camera = { position = [0.0, 0.0, 0.8], pitch = 0.1 } } }
"#;

fn run(seed: u64) -> RunReport {
    let mut reg: Registry = ambit_actors::registry();
    reg.register::<RobotCircle>();
    let opts = RunOptions {
        seed: Some(seed),
        ..Default::default()
    };
    ambit_testkit::run_manifest("fusion_actor.toml", MANIFEST, &reg, &opts).unwrap()
}

#[test]
fn kinect_sim_and_fusion_on_the_bus() {
    let r = run(5);
    let c = &r.results["circle"];
    eprintln!("{}", serde_json::to_string(&r.results).unwrap());
    let fused = c["fused_rmse"].as_f64().unwrap();
    let odom = c["odometry_rmse"].as_f64().unwrap();
    assert!(c["samples"].as_u64().unwrap() > 1800, "{c}");
    assert!(fused < 0.03, "{c}");
    assert!(odom > 10.0 * fused, "{c}");
    assert!(
        c["human_samples"].as_u64().unwrap() > 1000
            && c["human_distance_error"].as_f64().unwrap() < 0.05,
        "{c}"
    );
    let f = &r.results["fusion"];
    assert!(f["accepted"].as_u64().unwrap() > 1000, "{f}");
    assert_eq!(f["bad_inputs"]["odometry"], 0);
    assert_eq!(r.results["kinect_sim"]["frames"], 1200);
    assert_eq!(
        run(5).results,
        r.results,
        "seeded sim runs are bit-identical"
    );
}
