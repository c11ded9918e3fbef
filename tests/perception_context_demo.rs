//! `manifests/context-demo.toml` in the real clock: the simulated NAO walks and drifts,
//! the simulated Kinect sees it and the demonstrator, fusion locates both, and the
//! context ingress serves them as JSON to a WebSocket subscriber while a producer
//! (presenting the token the test adds) streams Kinect frames into the bus; the
//! robot's camera sights the demo's markers, which fusion maps.

use ambit_perception::body_frame::BodyFrame;
use ambit_perception::joint_type::TrackingState;
use ambit_perception::kinect_json::write_kinect_frame;
use ambit_runtime::launcher::RunOptions;
use std::time::{Duration, Instant};
use tungstenite::Message;
use tungstenite::client::IntoClientRequest;

const TOKEN: &str = "demo-token-7f3a";

fn frame(i: u64) -> String {
    let mut s = BodyFrame {
        body_count: 1,
        stamp_ns: 1 + i,
        ..Default::default()
    };
    s.bodies[0].tracked = true;
    for (j, joint) in s.bodies[0].joints.iter_mut().enumerate() {
        joint.position.x = 0.01 * j as f32;
        joint.position.z = 2.5;
        joint.tracking = TrackingState::Tracked;
    }
    let mut out = String::new();
    write_kinect_frame(&s, &mut out);
    out
}

type Ws = tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<std::net::TcpStream>>;

/// Connects with the token, retrying while the run starts.
fn connect(port: u16, token: Option<&str>) -> Ws {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let mut req = format!("ws://127.0.0.1:{port}/")
            .into_client_request()
            .unwrap();
        if let Some(t) = token {
            req.headers_mut()
                .insert("Authorization", format!("Bearer {t}").parse().unwrap());
        }
        match tungstenite::connect(req) {
            Ok((ws, _)) => {
                if let tungstenite::stream::MaybeTlsStream::Plain(t) = ws.get_ref() {
                    t.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
                }
                return ws;
            }
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(50)),
            Err(e) => panic!("the demo's ingress never came up: {e}"),
        }
    }
}

#[test]
fn context_demo_runs_end_to_end() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/manifests/context-demo.toml");
    let text = std::fs::read_to_string(path).unwrap();
    assert!(
        text.contains("listen = \"127.0.0.1:9870\""),
        "the demo listens on 9870"
    );
    let text = text.replace(
        "listen = \"127.0.0.1:9870\", rate = 1000",
        &format!("listen = \"127.0.0.1:{port}\", rate = 1000, token = \"{TOKEN}\""),
    );
    let clients = std::thread::spawn(move || {
        let mut sub = connect(port, Some(TOKEN));
        sub.send(Message::text(r#"{"subscribe":"map/robot"}"#))
            .unwrap();
        sub.send(Message::text(r#"{"subscribe":"map/human"}"#))
            .unwrap();
        let mut producer = connect(port, Some(TOKEN));
        for i in 0..40 {
            producer.send(Message::text(frame(i))).unwrap();
            std::thread::sleep(Duration::from_millis(10));
        }
        // An intruder without the token is refused.
        let mut intruder = connect(port, None);
        let _ = intruder.send(Message::text(frame(99)));
        let refused = matches!(intruder.read(), Ok(Message::Close(Some(c))) if c.code == tungstenite::protocol::frame::coding::CloseCode::Policy);
        // Read until 20 of each arrived, or the run ends (the ingress closes the socket;
        // the 5 s read timeout is the limit for a run that hangs): counts, not a deadline.
        let (mut robots, mut humans) = (Vec::new(), Vec::new());
        while robots.len() < 20 || humans.len() < 20 {
            let t = match sub.read() {
                Ok(Message::Text(t)) => t,
                Ok(Message::Close(_)) | Err(_) => break,
                Ok(_) => continue,
            };
            let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
            if v.get("subscribed").is_some() {
                continue;
            }
            if v.get("distance").is_some() {
                humans.push(v);
            } else {
                robots.push(v);
            }
        }
        let _ = producer.close(None);
        let _ = sub.close(None);
        (robots, humans, refused)
    });
    let reg = ambit::registry();
    let opts = RunOptions {
        duration_ns: Some(6_000_000_000),
        ..Default::default()
    };
    let r = ambit_testkit::run_manifest("context-demo.toml", &text, &reg, &opts).unwrap();
    let (robots, humans, refused) = clients.join().unwrap();
    let ingress = &r.results["ingress"];
    assert_eq!(ingress["accepted"], 40, "{ingress}");
    assert_eq!(
        ingress["rejected_by_reason"]["unauthorized"], 1,
        "{ingress}"
    );
    assert_eq!(ingress["throttled"], 0, "{ingress}");
    assert!(refused, "the intruder got a policy close");
    // The subscriber's JSON is the fused robot (map frame) and the located human.
    assert!(
        robots.len() >= 20 && humans.len() >= 20,
        "{} {}",
        robots.len(),
        humans.len()
    );
    let last = robots.last().unwrap();
    assert_eq!(last["header"]["frame"], 1, "{last}");
    let h = humans.last().unwrap();
    assert_eq!(h["visible"], 1, "{h}");
    // Fusion tracks the walking robot: its final estimate within 5 cm of the truth.
    let fused = r.results["fusion"]["final_pose"].as_array().unwrap();
    let truth = r.results["sim_robot"]["final_truth"].as_array().unwrap();
    let err = (fused[0].as_f64().unwrap() - truth[0].as_f64().unwrap())
        .hypot(fused[1].as_f64().unwrap() - truth[1].as_f64().unwrap());
    assert!(err < 0.05, "fused {fused:?} vs truth {truth:?}");
    assert!(
        r.results["fusion"]["accepted"].as_u64().unwrap() > 100,
        "{}",
        r.results["fusion"]
    );
    assert!(r.results["sim_robot"]["walked_m"].as_f64().unwrap() > 0.3);
    // The robot's own camera sighted markers and fusion mapped them.
    let lm = &r.results["fusion"]["landmarks"];
    assert!(lm["in_map"].as_u64().unwrap() >= 1, "{lm}");
    assert_eq!(r.results["fusion"]["bad_inputs"]["landmarks"], 0);
}
