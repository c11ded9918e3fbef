//! A Python WebSocket producer (`examples/python/ambit_ws_producer.py`, the `websockets`
//! package) against the ingress server: its frames and document arrive as typed
//! messages, its bad inputs are refused with the right reasons.
//!
//! Needs `websockets` in `$AMBIT_PYTHON` (default `python3`): both tests are ignored in
//! the default suite and run by `.ci/run` (`cargo test --workspace -- --ignored`, with
//! its venv); `ambit_testkit::python_with` names the fix when the package is missing.

use ambit_perception::ingress::{Ingested, IngressConfig, IngressServer};
use ambit_perception::throttle::Rate;
use std::process::Command;

#[test]
#[ignore = "needs Python with websockets: AMBIT_PYTHON; .ci/run runs it"]
fn python_producer_feeds_the_ingress() {
    let py = ambit_testkit::python_with(&["websockets"]);
    let server = IngressServer::start(&IngressConfig {
        listen: "127.0.0.1:0".into(),
        rate: Rate::Off,
        ..Default::default()
    })
    .unwrap();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/python/ambit_ws_producer.py");
    let out = Command::new(&py)
        .arg(script)
        .args([
            "--url",
            &format!("ws://{}/", server.local_addr()),
            "--frames",
            "12",
            "--rate",
            "200",
            "--bad",
            "--context",
            "--linger",
            "1.0",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let replies: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let reasons: Vec<&str> = replies
        .iter()
        .map(|r| r["error"].as_str().unwrap())
        .collect();
    assert_eq!(
        reasons,
        ["syntax", "syntax", "missing_joint", "binary"],
        "{replies:?}"
    );
    assert!(replies[2]["detail"].as_str().unwrap().contains("got 20"));
    let (mut skeletons, mut contexts) = (0, 0);
    while let Some((m, _)) = server.pop() {
        match m {
            Ingested::Bodies(s) => {
                assert_eq!(s.bodies[0].tracking_id, 72_057_594_037_927_936);
                assert!((s.bodies[0].joints[3].position.y - 0.84).abs() < 1e-6);
                skeletons += 1;
            }
            Ingested::Context(c) => {
                assert!(c.as_str().contains("python-producer"));
                contexts += 1;
            }
        }
    }
    assert_eq!((skeletons, contexts), (12, 1));
    let st = server.stats();
    assert_eq!((st.accepted, st.rejected, st.connections), (13, 4, 1));
}

/// The producer with and without the ingress token: refused with close 1008 and the
/// reason (exit status 3, nothing on the bus), accepted with it.
#[test]
#[ignore = "needs Python with websockets: AMBIT_PYTHON; .ci/run runs it"]
fn python_producer_needs_the_token() {
    let py = ambit_testkit::python_with(&["websockets"]);
    let server = IngressServer::start(&IngressConfig {
        listen: "127.0.0.1:0".into(),
        rate: Rate::Off,
        token: Some("py-t0ken".into()),
        ..Default::default()
    })
    .unwrap();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/python/ambit_ws_producer.py");
    let url = format!("ws://{}/", server.local_addr());
    let run = |token: Option<&str>| {
        let mut c = Command::new(&py);
        c.arg(&script).args([
            "--url", &url, "--frames", "5", "--rate", "100", "--linger", "0.3",
        ]);
        if let Some(t) = token {
            c.args(["--token", t]);
        }
        c.output().unwrap()
    };
    for (token, want) in [
        (None, "unauthorized: no ingress token"),
        (Some("guess"), "unauthorized: wrong ingress token"),
    ] {
        let out = run(token);
        assert_eq!(
            out.status.code(),
            Some(3),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let line: serde_json::Value =
            serde_json::from_str(String::from_utf8_lossy(&out.stdout).trim()).unwrap();
        assert_eq!(line["closed"], 1008, "{line}");
        assert!(line["reason"].as_str().unwrap().starts_with(want), "{line}");
    }
    assert!(
        server.pop().is_none(),
        "nothing of a refused producer reaches the bus"
    );
    let out = run(Some("py-t0ken"));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut n = 0;
    while let Some((Ingested::Bodies(_), _)) = server.pop() {
        n += 1;
    }
    assert_eq!(n, 5);
    let st = server.stats();
    assert_eq!(
        (st.accepted, st.rejected_by_reason["unauthorized"]),
        (5, 2),
        "{st:?}"
    );
}
