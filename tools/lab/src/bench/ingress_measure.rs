//! The ingress benchmark behind `ambit bench ingress --json`: Kinect JSON frames over a
//! real WebSocket on 127.0.0.1, through [`IngressServer`], published on a real iceoryx2
//! topic and received by a bus subscriber.
//!
//! - `frames_per_s`: unthrottled, one producer sending as fast as it can, counted at the
//!   bus subscriber (so parsing, queueing, publishing and receiving are all in it);
//! - `latency_ns`: producer send to bus-subscriber receive, at a moderate rate
//!   (`latency_rate` frames/s), p50 and p99;
//! - `throttled_rate_per_s`: the delivered rate with the 1000 msg/s throttle on while
//!   the producer floods at about 5x that, measured after a warm-up second so the
//!   initial burst does not count;
//! - `server_cpu_ns_per_frame` and `frames_per_core_s`: the CPU time the server's
//!   client thread spent per frame in the throughput phase, and the frames per second
//!   one core would carry at that cost (the producer and the bus side run on other
//!   threads; on a shared 2-core machine wall-clock `frames_per_s` also measures them);
//! - `baseline_raw_websocket_frames_per_s`, the baseline of the same run: the same
//!   producer into a bare tungstenite reader that drops each frame (no parse, no
//!   queue, no bus), i.e. what the machine's WebSocket transport allows right now.
//!
//! The bus side waits in [`IngressServer::pop_wait`] (spin briefly, then park until
//! a push) rather than polling, so it leaves the two cores to the producer and server.

use ambit_actors::convert::skeleton_from_bodies;
use ambit_perception::body_frame::BodyFrame;
use ambit_perception::ingress::{Ingested, IngressConfig, IngressServer};
use ambit_perception::joint_type::TrackingState;
use ambit_perception::kinect_json::write_kinect_frame;
use ambit_perception::throttle::Rate;
use ambit_runtime::Bus;
use ambit_runtime::bus::TopicLimits;
use ambit_runtime::metrics::TopicCounters;
use ambit_schemas::Skeleton;
use std::cell::Cell;
use std::rc::Rc;
use std::time::{Duration, Instant};

/// Sizes of a benchmark run.
#[derive(Debug, Clone, Copy)]
pub struct IngressBenchConfig {
    /// Frames of the throughput phase.
    pub frames: usize,
    /// Frames of the latency phase.
    pub latency_frames: usize,
    /// Send rate of the latency phase, frames/s.
    pub latency_rate: f64,
    /// Length of the throttled phase, s (the first second is warm-up).
    pub throttle_seconds: f64,
}

impl Default for IngressBenchConfig {
    fn default() -> Self {
        Self {
            frames: 20_000,
            latency_frames: 4_000,
            latency_rate: 2_000.0,
            throttle_seconds: 4.0,
        }
    }
}

/// p50/p99, ns.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Percentiles {
    /// Median, ns.
    pub p50: u64,
    /// 99th percentile, ns.
    pub p99: u64,
}

/// The report `ambit bench ingress --json` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct IngressBenchReport {
    /// Unthrottled frames per second into the bus.
    pub frames_per_s: f64,
    /// Producer-to-bus-subscriber latency.
    pub latency_ns: Percentiles,
    /// Delivered rate with the 1000 msg/s throttle, per s.
    pub throttled_rate_per_s: f64,
    /// Samples lost on the bus during the run (expected 0).
    pub lost: u64,
    /// CPU time of the server's client thread per frame, throughput phase, ns.
    pub server_cpu_ns_per_frame: f64,
    /// `1e9 / server_cpu_ns_per_frame`: frames per second on one core, server side.
    pub frames_per_core_s: f64,
    /// Baseline of the same run: frames/s of the same producer into a bare WebSocket
    /// reader (no parse, no bus).
    pub baseline_raw_websocket_frames_per_s: f64,
}

/// Marker of the send-time digits in the pre-rendered frame.
const STAMP_DIGITS: usize = 20;

/// A Kinect frame rendered once, with `"trackingId":"<20 digits>"` as a decimal string
/// (the parser accepts it) whose digits are patched per message with the send time
/// (ns since the epoch): the producer then costs a copy, not a JSON rendering.
fn frame_template() -> (String, usize) {
    let mut s = template();
    s.bodies[0].tracking_id = 12_345_678_901_234_567_890;
    let mut text = String::new();
    write_kinect_frame(&s, &mut text);
    let text = text.replacen(
        "\"trackingId\":12345678901234567890",
        "\"trackingId\":\"12345678901234567890\"",
        1,
    );
    let at = text
        .find("12345678901234567890")
        .expect("the id is in the frame");
    (text, at)
}

fn frame_text(buf: &mut String, template: &(String, usize), sent_ns: u64) {
    buf.clear();
    buf.push_str(&template.0);
    let digits = format!("{sent_ns:0STAMP_DIGITS$}");
    buf.replace_range(template.1..template.1 + STAMP_DIGITS, &digits);
}

fn template() -> BodyFrame {
    let mut s = BodyFrame {
        body_count: 1,
        ..Default::default()
    };
    s.bodies[0].tracked = true;
    for (j, joint) in s.bodies[0].joints.iter_mut().enumerate() {
        joint.position.x = 0.01 * j as f32 - 0.12;
        joint.position.y = 0.05 * j as f32 - 0.6;
        joint.position.z = 2.5 + 0.001 * j as f32;
        joint.tracking = TrackingState::Tracked;
    }
    s
}

/// Sends `n` frames at `rate` frames/s (`None`: as fast as possible) from a thread.
fn producer(
    addr: std::net::SocketAddr,
    n: usize,
    rate: Option<f64>,
    epoch: Instant,
) -> std::thread::JoinHandle<Result<(), String>> {
    std::thread::spawn(move || {
        let (mut ws, _) =
            tungstenite::connect(format!("ws://{addr}/")).map_err(|e| format!("connect: {e}"))?;
        if let tungstenite::stream::MaybeTlsStream::Plain(t) = ws.get_ref() {
            let _ = t.set_nodelay(true);
        }
        let frame = frame_template();
        let mut text = String::with_capacity(8192);
        let start = Instant::now();
        for i in 0..n {
            if let Some(r) = rate {
                // Sleep while ahead (the machine has 2 cores: spinning here would starve
                // the server thread being measured).
                let due = start + Duration::from_secs_f64(i as f64 / r);
                let now = Instant::now();
                if due > now {
                    std::thread::sleep(due - now);
                }
            }
            frame_text(&mut text, &frame, epoch.elapsed().as_nanos() as u64);
            ws.write(tungstenite::Message::text(text.clone()))
                .map_err(|e| format!("send: {e}"))?;
            if rate.is_some() || i % 16 == 15 {
                ws.flush().map_err(|e| format!("flush: {e}"))?;
            }
        }
        ws.flush().map_err(|e| format!("flush: {e}"))?;
        // Keep the connection until the server has read everything.
        std::thread::sleep(Duration::from_millis(300));
        let _ = ws.close(None);
        Ok(())
    })
}

/// Runs the three phases and reports.
pub fn run_ingress_bench(c: &IngressBenchConfig) -> Result<IngressBenchReport, String> {
    let domain = format!("bench-ingress-{}", std::process::id());
    let bus = Bus::new(&domain, "ingress-bench")?;
    let limits = TopicLimits {
        buffer: 64,
        ..TopicLimits::default()
    };
    let counters = Rc::new(TopicCounters {
        topic: "ingress/skeleton".into(),
        type_name: "ambit::Skeleton",
        ..Default::default()
    });
    let clock = Rc::new(Cell::new(0));
    let mut publ =
        bus.publisher::<Skeleton>("ingress/skeleton", &limits, clock.clone(), counters.clone())?;
    let mut sub = bus.subscriber::<Skeleton>("ingress/skeleton", &limits, counters.clone())?;
    let epoch = Instant::now();
    let mut s = Box::<Skeleton>::default();

    // Pops, publishes and receives until `n` frames reached the subscriber.
    let mut pump = |server: &IngressServer,
                    n: usize,
                    latencies: &mut Vec<u64>,
                    deadline: Instant|
     -> Result<usize, String> {
        let mut got = 0;
        while got < n {
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            let Some((Ingested::Bodies(b), _)) = server.pop_wait(deadline - now) else {
                continue;
            };
            clock.set(epoch.elapsed().as_nanos() as u64);
            // What `perception.context_ingress` does: convert at the boundary, publish.
            skeleton_from_bodies(&b, &mut s);
            publ.publish(&s).map_err(|e| e.to_string())?;
            sub.drain(|m| {
                latencies.push(
                    (epoch.elapsed().as_nanos() as u64).saturating_sub(m.bodies[0].tracking_id),
                );
                got += 1;
            })
            .map_err(|e| e.to_string())?;
        }
        Ok(got)
    };
    let start_server = |rate: Rate| {
        IngressServer::start(&IngressConfig {
            listen: "127.0.0.1:0".into(),
            rate,
            burst: 50.0,
            queue: 1024,
            max_clients: 4,
            ..Default::default()
        })
        .map_err(|e| e.to_string())
    };

    // 1. Throughput, unthrottled.
    let server = start_server(Rate::Off)?;
    let mut lat = Vec::with_capacity(c.frames.max(c.latency_frames));
    let t0 = Instant::now();
    let p = producer(server.local_addr(), c.frames, None, epoch);
    let got = pump(&server, c.frames, &mut lat, t0 + Duration::from_secs(60))?;
    let elapsed = t0.elapsed().as_secs_f64();
    p.join().map_err(|_| "producer panicked".to_string())??;
    if got < c.frames {
        return Err(format!(
            "throughput phase: {got} of {} frames arrived (queue_full {:?})",
            c.frames,
            server.stats().rejected_by_reason.get("queue_full")
        ));
    }
    let frames_per_s = got as f64 / elapsed;
    // The client thread adds its CPU time when it ends (the producer has closed).
    let cpu_deadline = Instant::now() + Duration::from_secs(5);
    while server.client_cpu_ns() == 0 && Instant::now() < cpu_deadline {
        std::thread::sleep(Duration::from_millis(5));
    }
    let server_cpu_ns_per_frame = server.client_cpu_ns() as f64 / got as f64;
    drop(server);
    let baseline_raw_websocket_frames_per_s = raw_websocket_rate(c.frames, epoch)?;

    // 2. Latency at a moderate rate.
    let server = start_server(Rate::Off)?;
    lat.clear();
    let p = producer(
        server.local_addr(),
        c.latency_frames,
        Some(c.latency_rate),
        epoch,
    );
    pump(
        &server,
        c.latency_frames,
        &mut lat,
        Instant::now() + Duration::from_secs(60),
    )?;
    p.join().map_err(|_| "producer panicked".to_string())??;
    lat.sort_unstable();
    let pct = |q: f64| {
        lat.get(((lat.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(0)
    };
    let latency_ns = Percentiles {
        p50: pct(0.5),
        p99: pct(0.99),
    };
    drop(server);

    // 3. Throttled delivered rate while flooding at about 5000 frames/s.
    let server = start_server(Rate::PerSecond(1000.0))?;
    let n = (5000.0 * c.throttle_seconds) as usize;
    let p = producer(server.local_addr(), n, Some(5000.0), epoch);
    let t0 = Instant::now();
    let mut scratch = Vec::with_capacity(8192);
    let mut at_warm = None;
    while t0.elapsed().as_secs_f64() < c.throttle_seconds {
        if at_warm.is_none() && t0.elapsed().as_secs_f64() >= 1.0 {
            at_warm = Some((Instant::now(), server.stats().accepted));
        }
        scratch.clear();
        pump(
            &server,
            1,
            &mut scratch,
            Instant::now() + Duration::from_millis(5),
        )?;
    }
    let (t_warm, acc_warm) = at_warm.ok_or("throttle phase shorter than its warm-up")?;
    let throttled_rate_per_s =
        (server.stats().accepted - acc_warm) as f64 / t_warm.elapsed().as_secs_f64();
    p.join().map_err(|_| "producer panicked".to_string())??;
    Ok(IngressBenchReport {
        frames_per_s,
        latency_ns,
        throttled_rate_per_s,
        lost: counters.lost.get(),
        server_cpu_ns_per_frame,
        frames_per_core_s: if server_cpu_ns_per_frame > 0.0 {
            1e9 / server_cpu_ns_per_frame
        } else {
            0.0
        },
        baseline_raw_websocket_frames_per_s,
    })
}

/// The baseline: [`producer`] into a bare tungstenite server thread that reads and
/// drops `n` frames; frames/s from the first send to the last read.
fn raw_websocket_rate(n: usize, epoch: Instant) -> Result<f64, String> {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
    let addr = listener.local_addr().map_err(|e| e.to_string())?;
    let reader = std::thread::spawn(move || -> Result<Instant, String> {
        let (stream, _) = listener.accept().map_err(|e| e.to_string())?;
        let _ = stream.set_nodelay(true);
        let mut ws = tungstenite::accept(stream).map_err(|e| e.to_string())?;
        let mut got = 0;
        while got < n {
            match ws.read().map_err(|e| format!("raw reader: {e}"))? {
                tungstenite::Message::Text(t) => {
                    std::hint::black_box(t);
                    got += 1;
                }
                tungstenite::Message::Close(_) => break,
                _ => {}
            }
        }
        Ok(Instant::now())
    });
    let t0 = Instant::now();
    let p = producer(addr, n, None, epoch);
    let end = reader
        .join()
        .map_err(|_| "raw reader panicked".to_string())??;
    p.join().map_err(|_| "producer panicked".to_string())??;
    Ok(n as f64 / (end - t0).as_secs_f64())
}
