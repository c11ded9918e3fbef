//! `perception.replay` (sim clock) and `perception.context_ingress` (real clock, real
//! socket) on the bus, each read back by a test subscriber.

use ambit_perception::body_frame::BodyFrame;
use ambit_perception::joint_type::TrackingState;
use ambit_perception::kinect_json::write_kinect_frame;
use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{Actor, ActorError, Context, Manifest, Ports, Registry, RunReport, Sub};
use ambit_schemas::{ContextEvent, Skeleton};
use serde::Deserialize;
use std::time::{Duration, Instant};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Empty {}

/// Records what arrives on `skeleton` and `context`.
struct Sink {
    skeleton: Sub<Skeleton>,
    context: Sub<ContextEvent>,
    stamps: Vec<u64>,
    first_x: Vec<f32>,
    arrival_ns: Vec<u64>,
    documents: Vec<String>,
}

impl Actor for Sink {
    const KIND: &'static str = "test.sink";
    type Config = Empty;
    fn new(_: Empty, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            skeleton: ports.subscribe("skeleton")?,
            context: ports.subscribe("context")?,
            stamps: Vec::new(),
            first_x: Vec::new(),
            arrival_ns: Vec::new(),
            documents: Vec::new(),
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let now = ctx.now_ns();
        let (stamps, xs, arrivals) = (&mut self.stamps, &mut self.first_x, &mut self.arrival_ns);
        self.skeleton.drain(|s| {
            stamps.push(s.header.seq);
            xs.push(s.bodies[0].joints[0].position.x);
            arrivals.push(now);
        })?;
        let docs = &mut self.documents;
        self.context
            .drain(|c| docs.push(c.document().unwrap_or("<bad>").to_string()))?;
        Ok(())
    }
    fn results(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "sink": {
            "seqs": self.stamps, "first_x": self.first_x, "arrival_ns": self.arrival_ns, "documents": self.documents,
        }}))
    }
}

fn frame(i: u32, stamp_ns: u64) -> String {
    let mut s = BodyFrame {
        body_count: 1,
        stamp_ns,
        ..Default::default()
    };
    s.bodies[0].tracked = true;
    for j in s.bodies[0].joints.iter_mut() {
        j.position.x = i as f32 * 0.125;
        j.position.z = 2.0;
        j.tracking = TrackingState::Tracked;
    }
    let mut out = String::new();
    write_kinect_frame(&s, &mut out);
    out
}

fn run(manifest: &str) -> RunReport {
    let mut reg: Registry = ambit_actors::registry();
    reg.register::<Sink>();
    let checked = Manifest::parse("perception_actors.toml", manifest)
        .and_then(|m| m.check(&reg))
        .unwrap_or_else(|d| panic!("{d}"));
    launcher::run(
        &checked,
        &reg,
        &RunOptions::default(),
        std::path::Path::new("/nonexistent"),
    )
    .unwrap()
}

#[test]
fn replay_publishes_recorded_frames_at_their_timing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("frames.jsonl");
    // 8 frames recorded 250 ms apart, from an arbitrary recorder clock.
    let lines: Vec<String> = (0..8)
        .map(|i| frame(i, 5_000_000_000 + i as u64 * 250_000_000))
        .collect();
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let manifest = format!(
        r#"
[runtime]
cycle = "50ms"
clock = "sim"
duration = "3s"

[[actor]]
name = "replay"
kind = "perception.replay"
rate_hz = 20
publish = {{ skeleton = "human/skeleton" }}
config = {{ file = "{}" }}

[[actor]]
name = "sink"
kind = "test.sink"
rate_hz = 20
subscribe = {{ skeleton = "human/skeleton", context = "context/none" }}
"#,
        path.display()
    );
    let r = run(&manifest);
    let sink = &r.results["sink"];
    assert_eq!(r.results["replay"]["published"], 8);
    let xs: Vec<f64> = sink["first_x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(
        xs,
        (0..8).map(|i| i as f64 * 0.125).collect::<Vec<_>>(),
        "in order, none lost"
    );
    // Arrivals 250 ms apart on the run's clock, like the recording.
    let t: Vec<u64> = sink["arrival_ns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    for w in t.windows(2) {
        assert_eq!(w[1] - w[0], 250_000_000, "{t:?}");
    }
}

#[test]
fn replay_refuses_a_bad_file_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.jsonl");
    std::fs::write(
        &path,
        format!("{}\n{{\"bodies\":[{{\"tracked\":true}}]}}\n", frame(0, 1)),
    )
    .unwrap();
    let err = ambit_actors::perception::ReplayActor::load(path.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("bad.jsonl:2:bodies[0].joints: missing"),
        "{err}"
    );
}

#[test]
fn context_ingress_actor_bridges_websocket_to_the_bus() {
    // A free port for the manifest.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let manifest = format!(
        r#"
[runtime]
cycle = "20ms"
clock = "real"
duration = "2500ms"

[[topic]]
name = "ingress/skeleton"
buffer = 64

[[actor]]
name = "ingress"
kind = "perception.context_ingress"
rate_hz = 50
publish = {{ skeleton = "ingress/skeleton", context = "ingress/context" }}
subscribe = {{ human = "map/human", robot = "map/robot" }}
config = {{ listen = "127.0.0.1:{port}", rate = 1000 }}

[[actor]]
name = "sink"
kind = "test.sink"
rate_hz = 50
subscribe = {{ skeleton = "ingress/skeleton", context = "ingress/context" }}
"#
    );
    let producer = std::thread::spawn(move || {
        let deadline = Instant::now() + Duration::from_secs(2);
        let mut ws = loop {
            match tungstenite::connect(format!("ws://127.0.0.1:{port}/")) {
                Ok((ws, _)) => break ws,
                Err(_) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(20))
                }
                Err(e) => panic!("ingress never came up: {e}"),
            }
        };
        for i in 0..20 {
            ws.send(tungstenite::Message::text(frame(i, 1 + i as u64)))
                .unwrap();
            std::thread::sleep(Duration::from_millis(5));
        }
        ws.send(tungstenite::Message::text("{\"bodies\":")).unwrap();
        let reply = ws.read().unwrap();
        let _ = ws.close(None);
        reply.into_text().unwrap().to_string()
    });
    let r = run(&manifest);
    let reply: serde_json::Value = serde_json::from_str(&producer.join().unwrap()).unwrap();
    assert_eq!(reply["error"], "syntax");
    let ingress = &r.results["ingress"];
    assert_eq!(ingress["accepted"], 20, "{ingress}");
    assert_eq!(ingress["rejected"], 1);
    assert_eq!(ingress["rejected_by_reason"]["syntax"], 1);
    assert_eq!(ingress["connections"], 1);
    let xs = r.results["sink"]["first_x"].as_array().unwrap().len();
    assert_eq!(xs, 20, "every accepted frame reached the bus subscriber");
}
