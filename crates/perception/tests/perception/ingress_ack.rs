//! The acknowledged form of the ingress protocol over real sockets: a producer's
//! `hello`, sequence numbers, cumulative acknowledgements once the bus side confirmed,
//! duplicates dropped by sequence number across a reconnect and across a restart of the
//! ingress from its state file, and old-form producers counted apart.

use super::ingress::frame;
use ambit_perception::ingress::{Ingested, IngressConfig, IngressServer};
use ambit_perception::throttle::Rate;
use serde_json::Value;
use std::net::TcpStream;
use std::time::{Duration, Instant};
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

type Client = WebSocket<MaybeTlsStream<TcpStream>>;

fn server(state_file: Option<&std::path::Path>) -> IngressServer {
    IngressServer::start(&IngressConfig {
        listen: "127.0.0.1:0".into(),
        rate: Rate::Off,
        state_file: state_file.map(|p| p.display().to_string()),
        ..Default::default()
    })
    .unwrap()
}

fn read_json(ws: &mut Client) -> Value {
    match ws.read().unwrap() {
        Message::Text(t) => serde_json::from_str(t.as_str()).unwrap(),
        m => panic!("expected a text frame, got {m:?}"),
    }
}

/// Connects as producer `id`; the `acked` of the welcome.
fn hello(s: &IngressServer, id: &str) -> (Client, u64) {
    let (mut ws, _) = tungstenite::connect(format!("ws://{}/", s.local_addr())).unwrap();
    if let MaybeTlsStream::Plain(t) = ws.get_ref() {
        t.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    }
    let h = format!(r#"{{"hello":"ambit.ack/1","producer":"{id}"}}"#);
    ws.send(Message::text(h)).unwrap();
    let w = read_json(&mut ws);
    assert_eq!(w["welcome"], "ambit.ack/1", "{w}");
    assert_eq!(w["producer"], id, "{w}");
    let acked = w["acked"].as_u64().unwrap();
    (ws, acked)
}

fn send_seq(ws: &mut Client, seq: u64, msg: &str) {
    ws.send(Message::text(format!(r#"{{"seq":{seq},"msg":{msg}}}"#)))
        .unwrap();
}

/// Pops, publishes (confirms) and commits, as the bus side's tick does, until `n`
/// messages came or 5 s passed; the frames' stamps (each `frame(k)` is stamped 1000 + k).
fn publish_n(s: &IngressServer, n: usize) -> Vec<u64> {
    let deadline = Instant::now() + Duration::from_secs(5);
    let mut got = Vec::new();
    while got.len() < n && Instant::now() < deadline {
        match s.pop() {
            Some((Ingested::Bodies(b), r)) => {
                got.push(b.stamp_ns - 1000);
                s.confirm(r);
            }
            Some((Ingested::Context(_), r)) => s.confirm(r),
            None => std::thread::sleep(Duration::from_millis(1)),
        }
        s.commit();
    }
    got
}

/// Reads until an acknowledgement of at least `want` (refusals collected on the way).
fn ack_at_least(ws: &mut Client, want: u64, refusals: &mut Vec<Value>) -> u64 {
    loop {
        let v = read_json(ws);
        if let Some(a) = v["ack"].as_u64() {
            if a >= want {
                return a;
            }
        } else {
            refusals.push(v);
        }
    }
}

#[test]
fn frames_are_acknowledged_once_on_the_bus_and_resends_are_dropped() {
    let s = server(None);
    let (mut ws, acked) = hello(&s, "kinect-a");
    assert_eq!(acked, 0);
    for k in 1..=5 {
        let msg = if k == 3 {
            "{\"bodies\": [".to_string()
        } else {
            frame(k)
        };
        send_seq(&mut ws, k, &msg);
    }
    // Frame 3 is refused (and the refusal names it); nothing is acknowledged before the
    // bus side confirmed.
    let r = read_json(&mut ws);
    assert_eq!(
        (r["error"].as_str(), r["seq"].as_u64()),
        (Some("syntax"), Some(3)),
        "{r}"
    );
    assert_eq!(publish_n(&s, 4), [1, 2, 4, 5]);
    let mut refusals = Vec::new();
    assert_eq!(ack_at_least(&mut ws, 5, &mut refusals), 5);
    assert!(refusals.is_empty(), "{refusals:?}");
    // The acknowledgement was lost, say: the producer reconnects and resends 4 and 5.
    drop(ws);
    let (mut ws, acked) = loop {
        // The old connection's thread lets go of the identity once it sees the close.
        let (mut ws, _) = tungstenite::connect(format!("ws://{}/", s.local_addr())).unwrap();
        ws.send(Message::text(
            r#"{"hello":"ambit.ack/1","producer":"kinect-a"}"#,
        ))
        .unwrap();
        let w = read_json(&mut ws);
        if let Some(a) = w["acked"].as_u64() {
            break (ws, a);
        }
        assert!(
            w["detail"].as_str().unwrap().contains("connected already"),
            "{w}"
        );
        std::thread::sleep(Duration::from_millis(30));
    };
    assert_eq!(acked, 5);
    send_seq(&mut ws, 4, &frame(4));
    send_seq(&mut ws, 5, &frame(5));
    send_seq(&mut ws, 6, &frame(6));
    assert_eq!(publish_n(&s, 1), [6]);
    assert_eq!(ack_at_least(&mut ws, 6, &mut refusals), 6);
    // 4 and 5 came before 6 on this connection: handled, and not queued again.
    assert!(s.pop().is_none(), "4 and 5 once only");
    let st = s.stats();
    assert_eq!(st.duplicates, 2, "{st:?}");
    assert_eq!(st.acknowledged_connections, 2, "{st:?}");
    assert_eq!(st.unacknowledged_connections, 0, "{st:?}");
    assert_eq!(st.accepted, 5, "{st:?}");
}

#[test]
fn a_restarted_ingress_drops_what_it_had_published_before_its_crash() {
    let dir = std::env::temp_dir().join(format!("ambit-ack-restart-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let state = dir.join("ingress.state");
    let _ = std::fs::remove_file(&state);
    let s = server(Some(&state));
    let (mut ws, _) = hello(&s, "kinect-b");
    let msg = |k: u64| {
        if k == 3 {
            "{\"bodies\": [".to_string()
        } else {
            frame(k)
        }
    };
    for k in 1..=10 {
        send_seq(&mut ws, k, &msg(k));
    }
    // The bus side publishes 1..=6 (3 is refused); 7..=10 are still queued when the
    // ingress dies.
    assert_eq!(publish_n(&s, 5), [1, 2, 4, 5, 6]);
    assert_eq!(ack_at_least(&mut ws, 6, &mut Vec::new()), 6);
    drop(ws);
    drop(s); // the crash: the queue is gone, the state file stays
    let s = server(Some(&state));
    let (mut ws, acked) = hello(&s, "kinect-b");
    assert_eq!(acked, 6, "the restarted ingress knows what is on the bus");
    // A producer that lost the acknowledgement and the refusal of 3 resends from 3: it
    // hears the refusal again (a refusal puts nothing on the bus), 4..=6 are dropped.
    for k in 3..=10 {
        send_seq(&mut ws, k, &msg(k));
    }
    assert_eq!(publish_n(&s, 4), [7, 8, 9, 10]);
    let mut refusals = Vec::new();
    assert_eq!(ack_at_least(&mut ws, 10, &mut refusals), 10);
    assert_eq!(refusals.len(), 1, "{refusals:?}");
    assert_eq!(refusals[0]["seq"], 3, "{refusals:?}");
    assert_eq!(s.stats().duplicates, 4);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn old_form_producers_still_work_and_are_counted() {
    let s = server(None);
    let (mut ws, _) = tungstenite::connect(format!("ws://{}/", s.local_addr())).unwrap();
    ws.send(Message::text(frame(1))).unwrap();
    ws.send(Message::text(frame(2))).unwrap();
    assert_eq!(publish_n(&s, 2), [1, 2]);
    // A bad hello of a new-form producer is refused and names the fix.
    let (mut ws2, _) = tungstenite::connect(format!("ws://{}/", s.local_addr())).unwrap();
    if let MaybeTlsStream::Plain(t) = ws2.get_ref() {
        t.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    }
    ws2.send(Message::text(r#"{"hello":"ambit.ack/9","producer":"x"}"#))
        .unwrap();
    let r = read_json(&mut ws2);
    assert_eq!(r["error"], "protocol", "{r}");
    assert!(r["detail"].as_str().unwrap().contains("ambit.ack/1"), "{r}");
    let st = s.stats();
    assert_eq!(st.unacknowledged_connections, 1, "{st:?}");
    assert_eq!(st.unacknowledged_accepted, 2, "{st:?}");
    assert_eq!(st.acknowledged_connections, 0, "{st:?}");
    drop(ws);
}
