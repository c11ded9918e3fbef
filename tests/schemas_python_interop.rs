//! Cross-language interop: the Python iceoryx2 client in `examples/python/` reads the
//! Rust payloads byte for byte through its ctypes mirrors, and Rust reads what Python
//! publishes.
//!
//! Needs a Python with `iceoryx2==0.10.0` (`$AMBIT_PYTHON`, default `python3`; the
//! layout test only needs Python 3's ctypes): every test is ignored in the default suite
//! and run by `.ci/run` (`cargo test --workspace -- --ignored`, with its venv);
//! `ambit_testkit::python_with` names the fix when a package is missing.

use ambit_schemas::*;
use core::mem::{align_of, offset_of, size_of};
use iceoryx2::prelude::*;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn script(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("examples/python")
        .join(name)
}

/// `$AMBIT_PYTHON` (default `python3`), checked to have iceoryx2 0.10 (the wire format
/// of another minor version differs); panics with the fix otherwise.
fn python_iceoryx2() -> PathBuf {
    let py = ambit_testkit::python_with(&["iceoryx2"]);
    let out = Command::new(&py)
        .args([
            "-c",
            "import importlib.metadata as m; print(m.version('iceoryx2'))",
        ])
        .output()
        .unwrap();
    let version = String::from_utf8_lossy(&out.stdout).trim().to_string();
    assert!(
        version.starts_with("0.10."),
        "{py} has iceoryx2 {version}, not 0.10: `{py} -m pip install iceoryx2==0.10.0` \
         (a venv, as .ci/run makes) and set AMBIT_PYTHON",
        py = py.display()
    );
    py
}

/// A service name no other test or run uses.
fn unique_service(topic: &str) -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap();
    format!(
        "ambit/pytest-{}-{}/{topic}",
        std::process::id(),
        nanos.as_nanos()
    )
}

/// Spawns a Python script and collects its stdout lines on a channel.
fn spawn_python(py: &Path, args: &[&str]) -> (Child, mpsc::Receiver<String>) {
    let mut child = Command::new(py)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("spawn python");
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    (child, rx)
}

/// A skeleton whose every field depends on `seq`, so a mixed-up sample cannot match.
fn skeleton(seq: u64) -> Skeleton {
    let mut s = Skeleton {
        header: Header {
            seq,
            stamp_ns: 1_700_000_000_000_000_000 + seq,
            frame: 2,
            reserved: 0,
        },
        body_count: 2,
        ..Default::default()
    };
    for (b, body) in s.bodies.iter_mut().take(2).enumerate() {
        body.tracking_id = (1 << 56) + seq * 10 + b as u64; // > 2^53: exact u64 needed
        body.tracked = 1;
        for (j, joint) in body.joints.iter_mut().enumerate() {
            let k = (seq as f32) * 0.001 + j as f32 * 0.01 + b as f32;
            joint.position = Vec3f::new(-0.5 + k, 0.1 * k, 2.0 + k);
            joint.orientation = Quatf::new(0.1, -0.2, 0.3 * k, 0.9);
            joint.tracking = ((j + b + seq as usize) % 3) as u32;
        }
    }
    s
}

fn pose(seq: u64) -> Pose {
    let mut p = Pose {
        header: Header {
            seq,
            stamp_ns: 42 + seq,
            frame: 1,
            reserved: 0,
        },
        position: Vec3::new(1.25, -0.5 * seq as f64, 0.3125),
        orientation: Quat::from_yaw(0.1 * seq as f64),
        ..Default::default()
    };
    for (i, c) in p.covariance.iter_mut().enumerate() {
        *c = 1e-4 * (i as f64 + 1.0) + seq as f64;
    }
    p
}

/// Publishes `make(seq)` for seq = 1, 2, ... every 10 ms until the Python subscriber has
/// printed `want` samples, then checks each printed sample equals what was sent for its seq.
fn rust_to_python<T: Message + PartialEq>(
    py: &Path,
    topic: &str,
    type_arg: &str,
    want: usize,
    make: fn(u64) -> T,
) {
    let name = unique_service(topic);
    let node = NodeBuilder::new().create::<ipc::Service>().expect("node");
    let service = node
        .service_builder(&ServiceName::new(&name).unwrap())
        .publish_subscribe::<T>()
        .open_or_create()
        .expect("service");
    let publisher = service.publisher_builder().create().expect("publisher");
    let sub = script("ambit_subscribe.py");
    let want_s = want.to_string();
    let (mut child, lines) = spawn_python(
        py,
        &[
            sub.to_str().unwrap(),
            "--service",
            &name,
            "--type",
            type_arg,
            "--count",
            &want_s,
            "--timeout",
            "30",
        ],
    );
    let mut got = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(40);
    let mut sent = 0;
    while got.len() < want && Instant::now() < deadline {
        sent += 1;
        publisher
            .loan_uninit()
            .unwrap()
            .write_payload(make(sent))
            .send()
            .unwrap();
        std::thread::sleep(Duration::from_millis(10));
        while let Ok(line) = lines.try_recv() {
            got.push(line);
        }
        if let Ok(Some(status)) = child.try_wait() {
            assert!(status.success(), "python subscriber failed: {status}");
        }
    }
    let status = child.wait().unwrap();
    got.extend(lines.try_iter());
    assert!(status.success(), "python subscriber exited with {status}");
    assert_eq!(got.len(), want, "samples printed by Python: {got:?}");
    for line in &got {
        let from_python: T = serde_json::from_str(line)
            .unwrap_or_else(|e| panic!("Python's JSON is not the Rust JSON form: {e}: {line}"));
        let seq = from_python.header().seq;
        assert!(
            (1..=sent).contains(&seq),
            "seq {seq} was never sent (sent 1..={sent})"
        );
        assert_eq!(
            from_python,
            make(seq),
            "sample {seq} differs between Rust and Python"
        );
    }
}

#[test]
#[ignore = "needs Python with iceoryx2 0.10: AMBIT_PYTHON; .ci/run runs it"]
fn python_reads_rust_skeleton() {
    let py = python_iceoryx2();
    rust_to_python(&py, "human/skeleton", "Skeleton", 3, skeleton);
}

#[test]
#[ignore = "needs Python with iceoryx2 0.10: AMBIT_PYTHON; .ci/run runs it"]
fn python_reads_rust_pose() {
    let py = python_iceoryx2();
    rust_to_python(&py, "map/robot", "Pose", 3, pose);
}

#[test]
#[ignore = "needs Python with iceoryx2 0.10: AMBIT_PYTHON; .ci/run runs it"]
fn rust_reads_python_context_event() {
    let py = python_iceoryx2();
    let doc = r#"{"@context":"https://ambit.invalid/context/ambit.jsonld","@type":"Observation","madeBySensor":"kinect-1","observedProperty":"room","hasResult":"Küche","resultTime":"2026-01-01T00:00:00Z"}"#;
    let name = unique_service("context/events");
    let node = NodeBuilder::new().create::<ipc::Service>().expect("node");
    let service = node
        .service_builder(&ServiceName::new(&name).unwrap())
        .publish_subscribe::<ContextEvent>()
        .open_or_create()
        .expect("service");
    let subscriber = service.subscriber_builder().create().expect("subscriber");
    let publ = script("ambit_publish_context.py");
    let (mut child, _lines) = spawn_python(
        &py,
        &[
            publ.to_str().unwrap(),
            "--service",
            &name,
            "--document",
            doc,
            "--count",
            "50",
            "--rate",
            "100",
        ],
    );
    let mut seqs = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(30);
    while seqs.len() < 5 && Instant::now() < deadline {
        while let Some(sample) = subscriber.receive().unwrap() {
            let ev: &ContextEvent = &sample;
            assert_eq!(ev.document().unwrap(), doc);
            assert_eq!(ev.validate(), Ok(()));
            assert!(ev.data[ev.len as usize..].iter().all(|&b| b == 0));
            seqs.push(ev.header.seq);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(seqs.len() >= 5, "received {seqs:?}");
    assert!(
        seqs.windows(2).all(|w| w[0] < w[1]),
        "seq increases: {seqs:?}"
    );
}

/// The offsets Python's ctypes computes (`python -m ambit.messages --layout`, the
/// package in `python/ambit`) equal Rust's `offset_of!`, for every field of every type,
/// and every type of Rust's registry has a mirror with its size, alignment and
/// `wire::layout_hash` (this needs only python3, not iceoryx2).
#[test]
#[ignore = "needs Python 3 (ctypes): AMBIT_PYTHON; .ci/run runs it"]
fn ctypes_layout_equals_rust_layout() {
    let py = ambit_testkit::python_with(&["ctypes"]);
    let out = Command::new(py)
        .args(["-m", "ambit.messages", "--layout"])
        .current_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("python"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let py: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();

    macro_rules! rust {
        ($t:ty, $name:literal, [$($f:ident),*]) => {
            ($name, size_of::<$t>(), align_of::<$t>(), vec![$((stringify!($f), offset_of!($t, $f))),*])
        };
    }
    let rust = [
        rust!(Header, "ambit::Header", [seq, stamp_ns, frame, reserved]),
        rust!(Vec3, "ambit::Vec3", [x, y, z]),
        rust!(Quat, "ambit::Quat", [x, y, z, w]),
        rust!(Vec3f, "ambit::Vec3f", [x, y, z]),
        rust!(Quatf, "ambit::Quatf", [x, y, z, w]),
        rust!(Joint, "ambit::Joint", [position, orientation, tracking]),
        rust!(
            Body,
            "ambit::Body",
            [tracking_id, tracked, reserved, joints]
        ),
        rust!(
            FootState,
            "ambit::FootState",
            [position, orientation, contact, reserved]
        ),
        rust!(
            Skeleton,
            "ambit::Skeleton",
            [header, body_count, reserved, bodies]
        ),
        rust!(
            Pose,
            "ambit::Pose",
            [header, position, orientation, covariance]
        ),
        rust!(
            Odometry,
            "ambit::Odometry",
            [
                header,
                position,
                orientation,
                linear_velocity,
                angular_velocity,
                covariance
            ]
        ),
        rust!(
            HumanState,
            "ambit::HumanState",
            [
                header,
                tracking_id,
                position,
                heading,
                distance,
                bearing,
                position_covariance,
                heading_variance,
                visible,
                reserved
            ]
        ),
        rust!(
            WalkCommand,
            "ambit::WalkCommand",
            [header, vx, vy, vtheta, step_frequency]
        ),
        rust!(
            JointState,
            "ambit::JointState",
            [header, position, velocity, effort]
        ),
        rust!(
            JointTargets,
            "ambit::JointTargets",
            [header, position, velocity, stiffness]
        ),
        rust!(
            BalanceTarget,
            "ambit::BalanceTarget",
            [
                header,
                torso_position,
                torso_orientation,
                com,
                left_foot,
                right_foot
            ]
        ),
        rust!(
            FuzzyActivation,
            "ambit::FuzzyActivation",
            [header, count, reserved, strengths]
        ),
        rust!(
            LearnerTelemetry,
            "ambit::LearnerTelemetry",
            [
                header,
                episode,
                step,
                reward,
                episode_return,
                td_error,
                q,
                v_next,
                epsilon,
                done,
                reserved
            ]
        ),
        rust!(
            ContextEvent,
            "ambit::ContextEvent",
            [header, len, reserved, data]
        ),
        rust!(
            Stability,
            "ambit::Stability",
            [header, margin_m, outside, source]
        ),
        rust!(
            TaskEpisode,
            "ambit::TaskEpisode",
            [
                header,
                episode,
                budget,
                episodes_to_criterion,
                phase,
                termination,
                success,
                moving_human,
                time_s,
                optimal_s,
                time_limit_s,
                episode_return,
                window_success_rate,
                start_x,
                start_y,
                start_yaw
            ]
        ),
        rust!(
            ambit_schemas::run_metrics::ActorMetrics,
            "ambit::ActorMetrics",
            [
                name,
                ticks,
                deadline_misses,
                tick_p50_ns,
                tick_p99_ns,
                jitter_p50_ns,
                jitter_p99_ns,
                restarts
            ]
        ),
        rust!(
            ambit_schemas::run_metrics::TopicMetrics,
            "ambit::TopicMetrics",
            [name, published, received, lost]
        ),
        rust!(
            ambit_schemas::RunMetrics,
            "ambit::RunMetrics",
            [
                header,
                process,
                actor_count,
                topic_count,
                uptime_ns,
                actors,
                topics
            ]
        ),
        rust!(
            LandmarkSighting,
            "ambit::LandmarkSighting",
            [id, reserved, range, bearing, range_sigma, bearing_sigma]
        ),
        rust!(
            LandmarkSightings,
            "ambit::LandmarkSightings",
            [header, count, reserved, sightings]
        ),
        rust!(
            BalanceTelemetry,
            "ambit::BalanceTelemetry",
            [
                header,
                solve_ns,
                com_margin_m,
                com_margin_next_m,
                torso_error_m,
                torso_error_rad,
                com_error_m,
                swing_error_m,
                max_joint_speed_ratio,
                status,
                iterations,
                solves,
                stance,
                limit_rows,
                safe_mode
            ]
        ),
        rust!(
            TickRelease,
            "ambit::TickRelease",
            [header, tick, now_ns, command, safe_mode]
        ),
        rust!(
            TickDone,
            "ambit::TickDone",
            [header, tick, status, flags, len, reserved, text]
        ),
        rust!(
            ImuState,
            "ambit::ImuState",
            [header, accelerometer, gyrometer, angle]
        ),
        rust!(
            FootContacts,
            "ambit::FootContacts",
            [header, fsr, cop, normal_force, total_normal_force, loaded]
        ),
        rust!(
            BodyTruth,
            "ambit::BodyTruth",
            [
                header,
                base_position,
                base_orientation,
                com,
                zmp,
                floor_normal_force,
                zmp_valid,
                fallen
            ]
        ),
        rust!(Blob64, "ambit::Blob64", [header, len, reserved, data]),
        rust!(Blob256, "ambit::Blob256", [header, len, reserved, data]),
        rust!(Blob1K, "ambit::Blob1K", [header, len, reserved, data]),
        rust!(Blob4K, "ambit::Blob4K", [header, len, reserved, data]),
    ];
    let py_types = py.as_object().unwrap();
    assert_eq!(
        py_types.len(),
        rust.len(),
        "Python mirrors {} types, Rust {}",
        py_types.len(),
        rust.len()
    );
    for (name, size, align, fields) in &rust {
        let p = &py[*name];
        assert_eq!(p["size"], *size, "{name} size");
        assert_eq!(p["align"], *align, "{name} align");
        let pf: Vec<(String, usize)> = serde_json::from_value(p["fields"].clone()).unwrap();
        let pf: Vec<(&str, usize)> = pf.iter().map(|(f, o)| (f.as_str(), *o)).collect();
        assert_eq!(&pf, fields, "{name}: field names, order and offsets");
    }
    // Every message type of the registry has a mirror of the same layout hash.
    for t in ambit_schemas::registry::all_types() {
        let p = py
            .get(t.name)
            .unwrap_or_else(|| panic!("no Python mirror for {}", t.name));
        let hash = ambit_schemas::wire::layout_hash_of(t.name, t.size, t.align);
        assert_eq!(p["hash"], hash, "{} layout hash", t.name);
    }
}
