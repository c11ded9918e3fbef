//! Two `ambit run` processes joined by `bridge.zenoh` on loopback, from the shipped
//! manifests `manifests/two-hosts/{sensor,learner}.toml` (only the port and domains are
//! changed so runs do not collide): blobs flow sensor -> learner, walk commands learner
//! -> sensor, a sender of the wrong type is refused, and after the sensor is killed
//! (SIGKILL) and restarted the learner receives again without being restarted.
#![cfg(feature = "zenoh")]

use std::cell::Cell;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::rc::Rc;
use std::time::{Duration, Instant};

use ambit_actors::core::blob_port::check_pattern;
use ambit_bridge::ZenohRouter;
use ambit_runtime::{Bus, Ports, Pub, Sub, TopicLimits};
use ambit_schemas::{Blob256, WalkCommand};

const AMBIT: &str = env!("CARGO_BIN_EXE_ambit");

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The shipped manifest with this run's Zenoh port and key domain.
fn manifest(
    dir: &Path,
    name: &str,
    out: &str,
    port: u16,
    zdomain: &str,
    edit: impl Fn(String) -> String,
) -> String {
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("manifests/two-hosts")
        .join(name);
    let text = std::fs::read_to_string(src).unwrap();
    assert!(
        text.contains("127.0.0.1:7447") && text.contains("domain = \"lab\""),
        "{name} changed shape"
    );
    let text = edit(
        text.replace("127.0.0.1:7447", &format!("127.0.0.1:{port}"))
            .replace("domain = \"lab\"", &format!("domain = \"{zdomain}\"")),
    );
    let p = dir.join(out);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn run(manifest: &str, domain: &str, extra: &[&str]) -> Child {
    Command::new(AMBIT)
        .args(["run", manifest, "--domain", domain])
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .unwrap()
}

/// This test process as one more participant of a host's bus.
struct Tap {
    _bus: Bus,
}

fn limits(_: &str) -> TopicLimits {
    TopicLimits::default()
}

fn open<T: ambit_schemas::Message>(
    domain: &str,
    who: &str,
    topic: &str,
    publish: bool,
) -> (Tap, Option<Pub<T>>, Option<Sub<T>>) {
    let bus = Bus::new(domain, who).unwrap();
    let (pm, sm) = (BTreeMap::new(), BTreeMap::new());
    let (p, s) = {
        let mut ports = Ports::standalone(Some(&bus), &pm, &sm, &limits, Rc::new(Cell::new(1)));
        if publish {
            (Some(ports.publish::<T>(topic).unwrap()), None)
        } else {
            (None, Some(ports.subscribe::<T>(topic).unwrap()))
        }
    };
    (Tap { _bus: bus }, p, s)
}

struct World {
    commands: Pub<WalkCommand>,
    commands_at_sensor: Sub<WalkCommand>,
    blobs_at_learner: Sub<Blob256>,
    blobs: u64,
    /// Blobs whose header seq is not the sensor's own numbering.
    renumbered: u64,
    commands_seen: u64,
    _taps: Vec<Tap>,
}

impl World {
    /// Joins the sensor host's bus domain `sd` and the learner host's `ld`.
    fn join(sd: &str, ld: &str) -> Self {
        let (t1, commands, _) = open::<WalkCommand>(ld, "test-cmd", "walk/command", true);
        let (t2, _, blobs_at_learner) = open::<Blob256>(ld, "test-blob", "kinect/blob", false);
        let (t3, _, commands_at_sensor) =
            open::<WalkCommand>(sd, "test-walk", "walk/command", false);
        World {
            commands: commands.unwrap(),
            commands_at_sensor: commands_at_sensor.unwrap(),
            blobs_at_learner: blobs_at_learner.unwrap(),
            blobs: 0,
            renumbered: 0,
            commands_seen: 0,
            _taps: vec![t1, t2, t3],
        }
    }

    /// Publishes one walk command and counts what arrived on both hosts.
    fn step(&mut self) {
        self.commands.publish_with(|m| m.vx = 0.05).unwrap();
        let mut blobs = 0;
        let mut renumbered = 0;
        self.blobs_at_learner
            .drain(|b| {
                assert_eq!(b.len, 256, "blob length changed across the bridge");
                // The sensor's counter numbers its payloads as its port numbers headers
                // (from 1 per run): a header seq that survived the bridge equals it.
                if check_pattern(&b.data[..b.len as usize]) != Some(b.header.seq) {
                    renumbered += 1;
                }
                blobs += 1;
            })
            .unwrap();
        self.blobs += blobs;
        self.renumbered += renumbered;
        let mut cmds = 0;
        self.commands_at_sensor
            .drain(|c| {
                assert_eq!(c.vx, 0.05, "walk command changed across the bridge");
                cmds += 1;
            })
            .unwrap();
        self.commands_seen += cmds;
        std::thread::sleep(Duration::from_millis(20));
    }

    /// Steps until `done` holds, failing after `limit`.
    fn until(&mut self, what: &str, limit: Duration, mut done: impl FnMut(&World) -> bool) {
        let t0 = Instant::now();
        while !done(self) {
            assert!(t0.elapsed() < limit, "timed out waiting for {what}");
            self.step();
        }
    }

    fn for_(&mut self, d: Duration) {
        let t0 = Instant::now();
        while t0.elapsed() < d {
            self.step();
        }
    }
}

fn report(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn topic<'a>(r: &'a serde_json::Value, topic: &str) -> &'a serde_json::Value {
    r["results"]["bridge"]["bridge"]["topics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["topic"] == topic)
        .unwrap_or_else(|| panic!("no bridge topic {topic} in {r}"))
}

#[test]
fn two_runtimes_bridge_both_ways_refuse_mismatch_and_recover_from_a_restart() {
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let tag = format!("{}x{}", std::process::id(), port);
    let (zd, sd, ld) = (format!("z{tag}"), format!("s{tag}"), format!("l{tag}"));
    let sensor = manifest(dir.path(), "sensor.toml", "sensor.toml", port, &zd, |t| t);
    // A sensor of another build: 64 B blobs on the same key.
    let wrong = manifest(dir.path(), "sensor.toml", "wrong.toml", port, &zd, |t| {
        t.replace("payload_bytes = 256", "payload_bytes = 64")
            .replace("type = \"Blob256\"", "type = \"Blob64\"")
    });
    let learner = manifest(dir.path(), "learner.toml", "learner.toml", port, &zd, |t| t);
    let (learner_report, sensor_report) = (dir.path().join("l.json"), dir.path().join("s.json"));

    let mut w = World::join(&sd, &ld);

    let mut learner_p = run(
        &learner,
        &ld,
        &[
            "--duration",
            "120s",
            "--report",
            learner_report.to_str().unwrap(),
        ],
    );
    let mut sensor_a = run(&sensor, &sd, &["--duration", "120s"]);

    // Both directions flow.
    w.until(
        "blobs at the learner and commands at the sensor",
        Duration::from_secs(30),
        |w| w.blobs >= 20 && w.commands_seen >= 20,
    );

    // Kill the sensor host's runtime outright, then run a sensor of the wrong type.
    sensor_a.kill().unwrap();
    sensor_a.wait().unwrap();
    w.for_(Duration::from_millis(300));
    let mut bad = run(&wrong, &sd, &["--duration", "3s"]);
    let before = w.blobs;
    while bad.try_wait().unwrap().is_none() {
        w.step();
    }
    assert!(
        bad.wait().unwrap().success(),
        "the wrong-type sensor run failed"
    );
    assert_eq!(
        w.blobs, before,
        "samples of the wrong type reached the learner's bus"
    );

    // The real sensor comes back: the learner, never restarted, receives again.
    let mut sensor_b = run(
        &sensor,
        &sd,
        &[
            "--duration",
            "4s",
            "--report",
            sensor_report.to_str().unwrap(),
        ],
    );
    let (blobs0, cmds0) = (w.blobs, w.commands_seen);
    w.until(
        "blobs after the sensor restarted",
        Duration::from_secs(30),
        |w| w.blobs >= blobs0 + 20 && w.commands_seen >= cmds0 + 20,
    );
    while sensor_b.try_wait().unwrap().is_none() {
        w.step();
    }
    assert!(sensor_b.wait().unwrap().success());

    // Clean stop of the learner writes its report.
    let st = Command::new("kill")
        .args(["-TERM", &learner_p.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    assert!(learner_p.wait().unwrap().success(), "learner run failed");

    assert_eq!(
        w.renumbered, 0,
        "header seq renumbered across the bridge (of {} blobs)",
        w.blobs
    );
    let l = report(&learner_report);
    let blob = topic(&l, "kinect/blob");
    assert!(
        blob["refused"].as_u64().unwrap() > 0,
        "mismatch not refused: {blob}"
    );
    let why = blob["last_refusal"].as_str().unwrap();
    assert!(
        why.contains("ambit::Blob64") && why.contains("ambit::Blob256"),
        "{why}"
    );
    assert!(
        blob["senders_joined"].as_u64().unwrap() >= 2,
        "restart not seen as a rejoin: {blob}"
    );
    assert!(blob["received"].as_u64().unwrap() >= 40, "{blob}");
    // Loopback, 50 Hz, a 64-sample queue: a sender's stream arrives whole. (Once, on a
    // machine at load 14, one sample went missing right as a sender joined: allow at
    // most one per join, never a steady loss.)
    let lost = blob["lost"].as_u64().unwrap();
    assert!(lost <= blob["senders_joined"].as_u64().unwrap(), "{blob}");
    assert!(topic(&l, "walk/command")["sent"].as_u64().unwrap() >= 40);
    let checker = &l["results"]["checker"];
    assert_eq!(checker["corrupt"].as_u64().unwrap_or(0), 0, "{checker}");

    let s = report(&sensor_report);
    let cmd = topic(&s, "walk/command");
    assert!(cmd["received"].as_u64().unwrap() >= 20, "{cmd}");
    assert_eq!(cmd["refused"].as_u64().unwrap(), 0, "{cmd}");
    assert!(topic(&s, "kinect/blob")["sent"].as_u64().unwrap() >= 20);
}

#[test]
fn two_clients_through_a_router_from_the_zenoh_crate_survive_a_router_restart() {
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let tag = format!("{}c{}", std::process::id(), port);
    let (zd, sd, ld) = (format!("z{tag}"), format!("s{tag}"), format!("l{tag}"));
    let client = |t: String| {
        t.replace("mode = \"peer\"", "mode = \"client\"")
            .replace("listen = [", "connect = [")
    };
    let sensor = manifest(dir.path(), "sensor.toml", "sensor.toml", port, &zd, client);
    let learner = manifest(
        dir.path(),
        "learner.toml",
        "learner.toml",
        port,
        &zd,
        client,
    );
    for m in [&sensor, &learner] {
        let text = std::fs::read_to_string(m).unwrap();
        assert!(text.contains("mode = \"client\"") && !text.contains("listen"));
    }
    let endpoint = vec![format!("tcp/127.0.0.1:{port}")];
    let router = ZenohRouter::start(&endpoint).unwrap();
    let (learner_report, sensor_report) = (dir.path().join("l.json"), dir.path().join("s.json"));
    let mut w = World::join(&sd, &ld);
    let duration = ["--duration", "60s", "--report"];
    let mut learner_p = run(
        &learner,
        &ld,
        &[&duration[..], &[learner_report.to_str().unwrap()]].concat(),
    );
    let mut sensor_p = run(
        &sensor,
        &sd,
        &[&duration[..], &[sensor_report.to_str().unwrap()]].concat(),
    );
    w.until(
        "both directions through the router",
        Duration::from_secs(30),
        |w| w.blobs >= 20 && w.commands_seen >= 20,
    );

    // The router goes away and comes back on the same port: both clients rejoin it by
    // themselves (neither runtime restarts).
    router.close();
    w.for_(Duration::from_millis(500));
    let router = ZenohRouter::start(&endpoint).unwrap();
    let (blobs0, cmds0) = (w.blobs, w.commands_seen);
    w.until(
        "both directions after the router restarted",
        Duration::from_secs(30),
        |w| w.blobs >= blobs0 + 20 && w.commands_seen >= cmds0 + 20,
    );
    for p in [&mut sensor_p, &mut learner_p] {
        let st = Command::new("kill")
            .args(["-TERM", &p.id().to_string()])
            .status()
            .unwrap();
        assert!(st.success());
        assert!(p.wait().unwrap().success(), "a client run failed");
    }
    router.close();
    assert_eq!(
        w.renumbered, 0,
        "header seq renumbered across the router (of {} blobs)",
        w.blobs
    );
    let l = report(&learner_report);
    let blob = topic(&l, "kinect/blob");
    // One sender all along: joined once, never restarted; what the outage cost is
    // counted from the sequence gap, and whatever the learner's bus got is in order.
    assert_eq!(blob["senders_joined"], 1, "{blob}");
    assert_eq!(blob["sender_restarts"], 0, "{blob}");
    assert_eq!(blob["refused"], 0, "{blob}");
    let checker = &l["results"]["checker"];
    assert_eq!(checker["out_of_order"], 0, "{checker}");
    assert_eq!(checker["corrupt"].as_u64().unwrap_or(0), 0, "{checker}");
    // End to end: the learner's checker counts the same gaps as the bridge (it sees
    // the sensor's numbering), give or take the samples in flight at stop.
    let (bl, cl) = (
        blob["lost"].as_u64().unwrap(),
        checker["lost"].as_u64().unwrap(),
    );
    assert!(cl.abs_diff(bl) <= 2, "bridge lost {bl}, checker lost {cl}");
    let s = report(&sensor_report);
    let cmd = topic(&s, "walk/command");
    assert!(cmd["received"].as_u64().unwrap() >= 40, "{cmd}");
    assert!(topic(&s, "kinect/blob")["sent"].as_u64().unwrap() >= 40);
}
