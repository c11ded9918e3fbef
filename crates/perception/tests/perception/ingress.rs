//! The context ingress over real sockets on 127.0.0.1: valid Kinect frames and JSON-LD
//! documents become typed messages, bad input gets error frames naming the problem and
//! is counted, the throttle holds, producers reconnect, one bad client does not
//! disturb another, and a configured token keeps out clients without it.

use ambit_geom::glam::{Quat, Vec3};
use ambit_perception::body_frame::BodyFrame;
use ambit_perception::context_document::AMBIT_CONTEXT_IRI;
use ambit_perception::ingress::{Ingested, IngressConfig, IngressServer};
use ambit_perception::joint_type::{JointType, TrackingState};
use ambit_perception::kinect_json::write_kinect_frame;
use ambit_perception::throttle::Rate;
use serde_json::Value;
use std::net::TcpStream;
use std::time::{Duration, Instant};
use tungstenite::protocol::frame::coding::CloseCode;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

type Client = WebSocket<MaybeTlsStream<TcpStream>>;

fn server(rate: Rate, burst: f64) -> IngressServer {
    IngressServer::start(&IngressConfig {
        listen: "127.0.0.1:0".into(),
        rate,
        burst,
        ..Default::default()
    })
    .unwrap()
}

fn connect(s: &IngressServer) -> Client {
    let (ws, _) = tungstenite::connect(format!("ws://{}/", s.local_addr())).unwrap();
    if let MaybeTlsStream::Plain(t) = ws.get_ref() {
        t.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    }
    ws
}

pub(crate) fn frame(seq: u64) -> String {
    let mut s = BodyFrame {
        body_count: 1,
        stamp_ns: 1_000 + seq,
        ..Default::default()
    };
    s.bodies[0].tracked = true;
    s.bodies[0].tracking_id = 77;
    for (j, joint) in s.bodies[0].joints.iter_mut().enumerate() {
        joint.position = Vec3::new(0.01 * j as f32, seq as f32 * 0.001, 2.0);
        joint.orientation = Quat::from_xyzw(0.0, 0.0, 0.0, 1.0);
        joint.tracking = TrackingState::Tracked;
    }
    let mut out = String::new();
    write_kinect_frame(&s, &mut out);
    out
}

fn send(ws: &mut Client, text: String) {
    ws.send(Message::text(text)).unwrap();
}

fn error_reply(ws: &mut Client) -> Value {
    match ws.read().unwrap() {
        Message::Text(t) => serde_json::from_str(t.as_str()).unwrap(),
        m => panic!("expected an error frame, got {m:?}"),
    }
}

/// Pops `n` messages within 5 s.
fn pop_n(s: &IngressServer, n: usize) -> Vec<Ingested> {
    let deadline = Instant::now() + Duration::from_secs(5);
    let mut got = Vec::new();
    while got.len() < n && Instant::now() < deadline {
        match s.pop().map(|(m, _)| m) {
            Some(m) => got.push(m),
            None => std::thread::sleep(Duration::from_millis(1)),
        }
    }
    got
}

#[test]
fn valid_frames_and_documents_become_typed_messages() {
    let s = server(Rate::Off, 1.0);
    let mut ws = connect(&s);
    send(&mut ws, frame(5));
    let doc = format!(
        r#"{{"@context":"{AMBIT_CONTEXT_IRI}","type":"Observation","madeBySensor":"urn:k","observedProperty":"ambit:gesture","hasSimpleResult":"beckon","resultTime":"2026-12-14T12:00:00Z"}}"#
    );
    send(&mut ws, doc.clone());
    let got = pop_n(&s, 2);
    assert_eq!(got.len(), 2);
    let Ingested::Bodies(sk) = got[0] else {
        panic!("{:?}", got[0])
    };
    assert_eq!(sk.stamp_ns, 1_005);
    assert_eq!(sk.bodies[0].tracking_id, 77);
    assert_eq!(
        sk.bodies[0].joint(JointType::ThumbRight).position,
        Vec3::new(0.24, 5.0f32 * 0.001, 2.0)
    );
    let Ingested::Context(ev) = got[1] else {
        panic!()
    };
    assert_eq!(ev.as_str(), doc);
    assert_eq!(
        (
            s.stats().accepted,
            s.stats().rejected,
            s.stats().connections
        ),
        (2, 0, 1)
    );
}

#[test]
fn bad_input_gets_error_frames_and_counters() {
    let s = server(Rate::Off, 1.0);
    let mut ws = connect(&s);
    let cases: Vec<(Message, &str, &str)> = vec![
        (
            Message::text("{\"bodies\": [}"),
            "syntax",
            "1:13: expected value",
        ),
        (
            Message::text(frame(1).replacen("\"cameraX\":0,", "\"cameraX\":null,", 1)),
            "non_finite",
            "bodies[0].joints[0] (SpineBase).cameraX",
        ),
        (
            Message::text(frame(1).replacen("\"cameraZ\":2,", "\"cameraZ\":\"far\",", 1)),
            "syntax",
            "invalid type: string \"far\"",
        ),
        (
            Message::text(r#"{"bodies":[{"tracked":true,"joints":[]}]}"#),
            "missing_joint",
            "expected 25 joints",
        ),
        (
            Message::text(format!(
                "{{\"bodies\":[],\"pad\":\"{}\"}}",
                "x".repeat(70 * 1024)
            )),
            "oversize",
            "at most 65536",
        ),
        (Message::binary(vec![1u8, 2, 3]), "binary", "text frame"),
        (
            Message::text(r#"{"hello":1}"#),
            "unknown_kind",
            "expected a Kinect frame",
        ),
        (
            Message::text(r#"{"@context":"https://schema.org","type":"Observation"}"#),
            "invalid_context",
            "@context",
        ),
    ];
    let n = cases.len() as u64;
    for (msg, reason, detail) in cases {
        ws.send(msg).unwrap();
        let r = error_reply(&mut ws);
        assert_eq!(r["error"], reason, "{r}");
        assert!(
            r["detail"].as_str().unwrap().contains(detail),
            "{r} lacks {detail}"
        );
    }
    // Still serving this client after all that.
    send(&mut ws, frame(2));
    assert_eq!(pop_n(&s, 1).len(), 1);
    let st = s.stats();
    assert_eq!((st.accepted, st.rejected), (1, n));
    assert_eq!(st.rejected_by_reason["syntax"], 2);
    assert_eq!(st.rejected_by_reason["binary"], 1);
    assert_eq!(st.rejected_by_reason["throttled"], 0);
}

#[test]
fn the_throttle_rejects_the_excess_and_counts_it() {
    // 100 msg/s, burst 10: a flood of 60 frames in well under 0.1 s gets 10 through
    // (plus at most the few tokens that refill while it is sent).
    let s = server(Rate::PerSecond(100.0), 10.0);
    let mut ws = connect(&s);
    let t0 = Instant::now();
    for i in 0..60 {
        send(&mut ws, frame(i));
    }
    ws.flush().unwrap();
    let mut throttled = 0;
    let deadline = Instant::now() + Duration::from_secs(5);
    while s.stats().accepted + s.stats().rejected < 60 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(2));
    }
    let elapsed = t0.elapsed().as_secs_f64();
    let st = s.stats();
    let allowed = 10.0 + 100.0 * elapsed;
    assert!(
        st.accepted >= 10 && st.accepted as f64 <= allowed.ceil(),
        "{st:?} in {elapsed} s"
    );
    assert_eq!(st.accepted + st.throttled, 60);
    for _ in 0..st.throttled {
        let r = error_reply(&mut ws);
        assert_eq!(r["error"], "throttled");
        throttled += 1;
    }
    assert_eq!(throttled, st.throttled);
    assert_eq!(
        pop_n(&s, st.accepted as usize).len() as u64,
        st.accepted,
        "no accepted message lost"
    );
}

#[test]
fn producers_reconnect_and_bad_clients_do_not_disturb_others() {
    let s = server(Rate::default(), 50.0);
    let mut good = connect(&s);
    send(&mut good, frame(1));
    // A client that connects and breaks the protocol mid-stream.
    let mut bad = TcpStream::connect(s.local_addr()).unwrap();
    std::io::Write::write_all(&mut bad, b"GET / HTTP/1.1\r\nHost: x\r\n\r\ngarbage").unwrap();
    drop(bad);
    // The producer disconnects and reconnects, and its stream continues.
    good.close(None).unwrap();
    let _ = good.read();
    let mut again = connect(&s);
    send(&mut again, frame(2));
    let got = pop_n(&s, 2);
    let stamps: Vec<u64> = got
        .iter()
        .map(|m| match m {
            Ingested::Bodies(k) => k.stamp_ns,
            Ingested::Context(_) => 0,
        })
        .collect();
    assert_eq!(stamps, vec![1_001, 1_002]);
    assert!(s.stats().connections >= 3);
}

#[test]
fn subscribers_receive_topics_as_json() {
    let s = server(Rate::Off, 1.0);
    let mut sub = connect(&s);
    send(&mut sub, r#"{"subscribe":"map/human"}"#.into());
    let r = error_reply(&mut sub);
    assert_eq!(r["subscribed"], "map/human");
    assert!(s.has_subscribers("map/human"));
    s.broadcast("map/other", r#"{"no":1}"#);
    s.broadcast("map/human", r#"{"distance":1.5}"#);
    let got = error_reply(&mut sub);
    assert_eq!(got["distance"], 1.5);
}

/// Connects with an optional `Authorization` header and URL suffix (`?token=...`).
fn connect_with(s: &IngressServer, suffix: &str, auth: Option<&str>) -> Client {
    use tungstenite::client::IntoClientRequest;
    let mut req = format!("ws://{}/{suffix}", s.local_addr())
        .into_client_request()
        .unwrap();
    if let Some(a) = auth {
        req.headers_mut()
            .insert("Authorization", a.parse().unwrap());
    }
    let (ws, _) = tungstenite::connect(req).unwrap();
    if let MaybeTlsStream::Plain(t) = ws.get_ref() {
        t.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    }
    ws
}

#[test]
fn a_configured_token_is_required() {
    let s = IngressServer::start(&IngressConfig {
        listen: "127.0.0.1:0".into(),
        rate: Rate::Off,
        token: Some("s3cr3t-t0ken".into()),
        ..Default::default()
    })
    .unwrap();
    let refused = [
        ("", None, "unauthorized: no ingress token"),
        ("?token=guess", None, "unauthorized: wrong ingress token"),
        (
            "",
            Some("Bearer s3cr3t-t0ke"),
            "unauthorized: wrong ingress token",
        ),
        (
            "",
            Some("Basic s3cr3t-t0ken"),
            "unauthorized: no ingress token",
        ),
    ];
    for (suffix, auth, want) in refused {
        let mut ws = connect_with(&s, suffix, auth);
        // It streams at once, before reading: none of it may reach the bus.
        let _ = ws.send(Message::text(frame(9)));
        let close = match ws.read() {
            Ok(Message::Close(c)) => c,
            Ok(m) => panic!("{suffix} {auth:?}: expected a close frame, got {m:?}"),
            Err(e) => panic!("{suffix} {auth:?}: connection ended without a close frame: {e}"),
        };
        let close = close.expect("a close frame with a code and a reason");
        assert_eq!(close.code, CloseCode::Policy, "{close}");
        assert!(close.reason.as_str().starts_with(want), "{close}");
    }
    // The right token, as a header and as a query parameter.
    let mut a = connect_with(&s, "", Some("Bearer s3cr3t-t0ken"));
    send(&mut a, frame(1));
    let mut b = connect_with(&s, "?token=s3cr3t-t0ken", None);
    send(&mut b, frame(2));
    let got = pop_n(&s, 2);
    assert_eq!(got.len(), 2);
    std::thread::sleep(Duration::from_millis(100));
    assert!(s.pop().is_none(), "nothing from the refused clients");
    let st = s.stats();
    assert_eq!(st.rejected_by_reason["unauthorized"], 4, "{st:?}");
    assert_eq!(
        (st.accepted, st.rejected, st.connections),
        (2, 4, 6),
        "{st:?}"
    );
}

#[test]
fn token_settings_are_checked() {
    let start = |token: Option<&str>, env: Option<&str>| {
        IngressServer::start(&IngressConfig {
            listen: "127.0.0.1:0".into(),
            token: token.map(str::to_string),
            token_env: env.map(str::to_string),
            ..Default::default()
        })
        .err()
        .map(|e| e.to_string())
    };
    let unset = start(None, Some("AMBIT_TEST_SURELY_UNSET_TOKEN_VAR"));
    assert!(
        unset
            .as_deref()
            .is_some_and(|e| e.contains("token_env = \"AMBIT_TEST_SURELY_UNSET_TOKEN_VAR\"")),
        "{unset:?}"
    );
    assert!(start(Some(" "), None).is_some_and(|e| e.contains("empty")));
    assert!(start(Some("a"), Some("B")).is_some_and(|e| e.contains("both")));
    // PATH is set in any test environment: a token from a variable starts.
    assert_eq!(start(None, Some("PATH")), None);
}
