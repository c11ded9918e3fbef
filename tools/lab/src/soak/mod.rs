//! `ambit soak`: a long real-clock run under injected faults, judged by what was lost.
//!
//! The graph (20 ms cycle): the whole come-to-me graph (`manifests/come-to-me.toml`:
//! task, Kinect, fusion, belief, fuzzy engine, FQL learner, walk, QP balancer, body)
//! learning in real time; a lossless chain `counter -> relay -> checker` in the main
//! process; the same stream into a child process `edge` (`edge_relay -> edge_checker`)
//! that also holds the WebSocket context ingress and is SIGKILLed once and restarted by
//! the launcher; the ingress fed by a Python WebSocket client at `--rate` msg/s
//! (`examples/python/ambit_soak_producer.py`, speaking the acknowledged protocol
//! `ambit.ack/1`; `--producer rust` for a Rust thread speaking the old form; Kinect
//! frames and JSON-LD documents, 1 in 25 malformed JSON or a NaN frame, each numbered),
//! drained, validated and counted by number by `soak.sink` in the main process; and
//! `soak.fault`, which panics once at 10 % of the run and is restarted by its policy.
//! The edge process is killed at 20 % (the ingress with it, producer connected and
//! sending); `--load busy` keeps every CPU busy at normal priority all along.
//!
//! The summary: `lost` (valid messages that never reached the sink: numbers sent of
//! which the sink saw none, plus sequence gaps of the main chain), `duplicates`
//! (numbers the sink saw more than once), `deadline_misses_unaffected` (actors of the
//! main process other than the faulty one), `restarts` (actor and process restarts),
//! `jitter_p99_ns` (worst start jitter p99 of the unaffected actors) and
//! `rss_growth_bytes` (of the `ambit soak` process, which holds the main group's
//! scheduler, and the producer thread with `--producer rust`; from the end of warm-up at
//! 30 % of the run, after both faults recovered, to just before the end; the one-time
//! cost of the faults is `detail.rss_fault_step_bytes`; the edge process's growth over
//! the same span is `detail.edge_rss_growth_bytes`). It passes when lost = 0,
//! duplicates = 0, no miss outside the machine's stalls (below), restarts >= 2,
//! refusals = bad messages sent, and both RSS growths <= 1 MiB.
//!
//! Beside the run, one bare loop per CPU (`baseline`) wakes every 5 ms (a quarter of the
//! cycle) and does nothing: the unaffected actors' misses that overlap a stall one of
//! them saw are counted as the machine's (`detail.misses_in_machine_stalls`), the rest
//! as the runtime's (`detail.misses_outside_machine_stalls`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

pub mod baseline;
pub mod faults;
pub mod host;
pub mod producer;

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{Manifest, RunReport};
use anyhow::{Context as _, Result, anyhow, bail};
use clap::Args;

pub mod load;

use self::baseline::{BareLoops, CpuBaseline, in_machine_stall, scheduling};
use self::host::{child_pid, free_port, pid_rss_bytes, rss_bytes, thread_faults, thread_named};
use self::load::{Load, LoadKind};
use self::producer::{DRAIN_S, Producer, ProducerKind, Sent, check_python};
use crate::registry;

#[derive(Args)]
pub struct SoakArgs {
    /// Run length, minutes.
    #[arg(long, default_value_t = 10.0)]
    pub minutes: f64,
    /// Run length, seconds (overrides --minutes; CI soaks 30 s).
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Context messages per second from the WebSocket producer.
    #[arg(long, default_value_t = 1000)]
    pub rate: u32,
    /// The WebSocket producer: the Python client (needs `websockets`) or a Rust thread.
    #[arg(long, value_enum, default_value_t = ProducerKind::Python)]
    pub producer: ProducerKind,
    /// The Python interpreter of the producer (default: $AMBIT_PYTHON, else python3).
    #[arg(long)]
    pub python: Option<PathBuf>,
    /// SCHED_FIFO priority of the scheduler threads (1..=99), as a robot's control loop
    /// runs; 0 leaves them under SCHED_OTHER. Without the permission (CAP_SYS_NICE or an
    /// rtprio limit) the run goes on under SCHED_OTHER and the summary says so.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(i32).range(0..=99))]
    pub fifo_priority: i32,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Also write the full run report (JSON) here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Leave the come-to-me graph out (the fault chain and the ingress only): the CI
    /// test's form, which runs a debug build on a shared machine.
    #[arg(long)]
    pub without_come_to_me: bool,
    /// Load beside the run: `busy` keeps every CPU busy (one pinned spinning thread
    /// each, SCHED_OTHER nice 0) for the whole run, as a lab's machine never is idle.
    #[arg(long, value_enum, default_value_t = LoadKind::None)]
    pub load: LoadKind,
}

/// The soak's cycle (its manifest's `cycle = "20ms"`), ns.
const CYCLE_NS: u64 = 20_000_000;

/// The name of the thread that runs the main group's scheduler.
const SCHEDULER_THREAD: &str = "soak-scheduler";

/// Largest acceptable RSS growth after warm-up, bytes.
const RSS_BUDGET: i64 = 1 << 20;

/// The come-to-me graph the soak carries, and the FIS file its fuzzy engine loads.
const COME_TO_ME: &str = include_str!("../../../../manifests/come-to-me.toml");
const COME_TO_ME_FLL: &str = include_str!("../../../../manifests/fis/come-to-me.fll");

/// The FIS file the come-to-me fuzzy engine loads, relative to its manifest (the soak
/// writes it at the same place beside its own manifest).
const COME_TO_ME_FLL_PATH: &str = "fis/come-to-me.fll";

/// The `[[actor]]` sections of the come-to-me manifest (its `[runtime]` is the soak's).
fn come_to_me_actors() -> Result<String> {
    let at = COME_TO_ME
        .find("[[actor]]")
        .ok_or_else(|| anyhow!("manifests/come-to-me.toml has no [[actor]]"))?;
    let actors = &COME_TO_ME[at..];
    let named = format!("fll = \"{COME_TO_ME_FLL_PATH}\"");
    if !actors.contains(&named) {
        bail!("manifests/come-to-me.toml: the fuzzy engine no longer loads {named}");
    }
    Ok(actors.to_string())
}

fn manifest(port: u16, ticks: u64, fifo: i32, numbers: u64, come_to_me: &str) -> String {
    let soak = soak_actors(port, ticks, fifo, numbers);
    format!(
        "{soak}\n# The come-to-me graph (manifests/come-to-me.toml), on this real clock.\n{come_to_me}"
    )
}

fn soak_actors(port: u16, ticks: u64, fifo: i32, numbers: u64) -> String {
    let realtime = if fifo > 0 {
        format!("fifo_priority = {fifo}")
    } else {
        "# fifo_priority: off (--fifo-priority 0)".into()
    };
    format!(
        r#"# Written by `ambit soak`.
[runtime]
cycle = "20ms"
clock = "real"
seed = 9
{realtime}

[[topic]]
name = "soak/skeleton"
buffer = 256

[[topic]]
name = "soak/context"
buffer = 64

[[actor]]
name = "counter"
kind = "core.counter"
rate_hz = 50
publish = {{ out = "soak/a" }}
config = {{ payload_bytes = 256 }}

[[actor]]
name = "relay"
kind = "core.relay"
rate_hz = 50
subscribe = {{ in = "soak/a" }}
publish = {{ out = "soak/b" }}
config = {{ payload_bytes = 256 }}

[[actor]]
name = "checker"
kind = "core.checker"
rate_hz = 50
subscribe = {{ in = "soak/b" }}
config = {{ payload_bytes = 256 }}

[[actor]]
name = "edge_relay"
kind = "core.relay"
rate_hz = 50
process = "edge"
restart = "always"
subscribe = {{ in = "soak/a" }}
publish = {{ out = "soak/e" }}
config = {{ payload_bytes = 256 }}

[[actor]]
name = "edge_checker"
kind = "core.checker"
rate_hz = 50
process = "edge"
restart = "always"
subscribe = {{ in = "soak/e" }}
config = {{ payload_bytes = 256 }}

[[actor]]
name = "ingress"
kind = "perception.context_ingress"
rate_hz = 50
process = "edge"
restart = "always"
publish = {{ skeleton = "soak/skeleton", context = "soak/context" }}
subscribe = {{ human = "soak/human", robot = "soak/robot" }}
config = {{ listen = "127.0.0.1:{port}", rate = "off", queue = 4096, state_file = "ingress.state" }}

[[actor]]
name = "sink"
kind = "soak.sink"
rate_hz = 50
subscribe = {{ skeleton = "soak/skeleton", context = "soak/context" }}
config = {{ numbers = {numbers} }}

[[actor]]
name = "fault"
kind = "soak.fault"
rate_hz = 50
restart = "on-failure"
restart_limit = 1
restart_backoff = "100ms"
on_give_up = "continue"
config = {{ panic_at_tick = {ticks} }}
"#
    )
}

/// Sleeps until `t` after `start`, unless the run ended; samples the RSS (bytes) every
/// `every` into `rss`.
fn sleep_until(
    start: Instant,
    t: Duration,
    run: &std::thread::JoinHandle<Result<RunReport>>,
    rss: &mut Vec<(f64, i64)>,
    every: Duration,
) {
    while start.elapsed() < t && !run.is_finished() {
        std::thread::sleep(Duration::from_millis(20));
        let now = start.elapsed().as_secs_f64();
        if rss
            .last()
            .is_none_or(|(s, _)| now - s >= every.as_secs_f64())
            && let Ok(b) = rss_bytes()
        {
            rss.push((now, b));
        }
    }
}

pub fn run(a: SoakArgs) -> Result<ExitCode> {
    let secs = a.seconds.unwrap_or(a.minutes * 60.0);
    if !secs.is_finite() || secs < 20.0 {
        bail!("--seconds/--minutes: the soak needs at least 20 s (got {secs} s)");
    }
    let total = Duration::from_secs_f64(secs);
    let python = a
        .python
        .clone()
        .or_else(|| std::env::var_os("AMBIT_PYTHON").map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from("python3"));
    if a.producer == ProducerKind::Python {
        check_python(&python)?;
    }
    let dir = std::env::temp_dir().join(format!("ambit-soak-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let port = free_port()?;
    let path = dir.join("soak.toml");
    // The panic at 10 % of the run, the SIGKILL at 20 %; warm-up ends at 30 %, after both
    // recovered, so `rss_growth_bytes` measures the steady state (a leak) and
    // `rss_fault_step_bytes` what recovering from the two faults cost once.
    let panic_tick = (secs * 0.1 * 50.0) as u64;
    let fll = dir.join(COME_TO_ME_FLL_PATH);
    std::fs::create_dir_all(dir.join("fis"))
        .and_then(|()| std::fs::write(&fll, COME_TO_ME_FLL))
        .with_context(|| format!("writing {}", fll.display()))?;
    let come_to_me = if a.without_come_to_me {
        String::new()
    } else {
        come_to_me_actors()?
    };
    // Every number the producer can send, with room for its catching up.
    let numbers = (secs * a.rate as f64 * 1.2) as u64 + 10_000;
    std::fs::write(
        &path,
        manifest(port, panic_tick, a.fifo_priority, numbers, &come_to_me),
    )
    .with_context(|| format!("writing {}", path.display()))?;
    let reg = registry();
    let checked = Manifest::load(&path)
        .and_then(|m| m.check(&reg))
        .map_err(|d| anyhow!("{d}"))?;
    let exe = std::env::current_exe().context("cannot find the ambit binary")?;
    let opts = RunOptions {
        // The run ends when the producer has drained (below), at the latest after the
        // drain's longest wait and a margin.
        duration_ns: Some((total + Duration::from_secs_f64(DRAIN_S + 5.0)).as_nanos() as u64),
        ..Default::default()
    };

    let load = Load::start(a.load);
    let bare_loops = BareLoops::start(baseline::SAMPLE_NS, a.fifo_priority);
    let start = Instant::now();
    // The main group's scheduler runs on this thread (named, so that its page faults
    // and preemptions can be read from /proc).
    let run = std::thread::Builder::new()
        .name(SCHEDULER_THREAD.into())
        .spawn(move || -> Result<RunReport> {
            launcher::run(&checked, &registry(), &opts, &exe).map_err(|e| anyhow!(e))
        })
        .context("cannot start the run's thread")?;
    let addr = format!("127.0.0.1:{port}");
    let producer = Producer::start(a.producer, &python, &dir, &addr, a.rate)?;

    let mut rss = Vec::new();
    let every = (total / 60).max(Duration::from_secs(1)); // about 60 samples
    sleep_until(start, total.mul_f64(0.09), &run, &mut rss, every);
    let rss_before_faults = rss_bytes()?;
    sleep_until(start, total.mul_f64(0.2), &run, &mut rss, every);
    let kill_s = start.elapsed().as_secs_f64();
    let killed = match child_pid("edge") {
        Some(pid) => {
            let ok = std::process::Command::new("kill")
                .args(["-KILL", &pid.to_string()])
                .status()
                .is_ok_and(|s| s.success());
            ok.then_some(pid)
        }
        None => None,
    };
    sleep_until(start, total.mul_f64(0.3), &run, &mut rss, every);
    let rss_warm = rss_bytes()?;
    let edge = child_pid("edge");
    let edge_warm = edge.and_then(|p| pid_rss_bytes(p).ok());
    // The scheduler threads' page faults and preemptions after warm-up: the main
    // group's, and the edge process's (its main thread runs its scheduler).
    let me = std::process::id();
    let sched = thread_named(SCHEDULER_THREAD);
    let sched_warm = sched.and_then(|t| thread_faults(me, t));
    let edge_sched_warm = edge.and_then(|p| thread_faults(p, p));
    sleep_until(start, total, &run, &mut rss, every);
    let rss_end = rss_bytes()?;
    let edge_end = edge.and_then(|p| pid_rss_bytes(p).ok());
    let sched_end = sched.and_then(|t| thread_faults(me, t));
    let edge_sched_end = edge.and_then(|p| thread_faults(p, p));
    // The producer stops sending at the nominal end and waits (up to DRAIN_S) for the
    // acknowledgement of everything it sent, while the ingress still runs: on a loaded
    // machine the ingress may be seconds behind, and a run cut at a fixed time would
    // leave that backlog in its socket buffers. Then the sink gets 5 ticks to take the
    // last acknowledged messages off the bus, and the run stops.
    let drain_start = start.elapsed();
    let sent = producer.finish();
    let drain = start.elapsed() - drain_start;
    std::thread::sleep(Duration::from_millis(5 * CYCLE_NS / 1_000_000));
    ambit_runtime::signals::request_stop();
    let baselines = bare_loops.finish();
    let load = load.finish(a.load);
    let report = run
        .join()
        .map_err(|_| anyhow!("the run thread panicked"))??;
    let _ = std::fs::remove_dir_all(&dir);
    let sent = sent?;

    let mut summary = judge(
        &report,
        &sent,
        &baselines,
        killed,
        rss_end - rss_warm,
        start.elapsed(),
    );
    let edge_growth = edge_warm.zip(edge_end).map(|(w, e)| e - w);
    summary["detail"]["edge_rss_growth_bytes"] = edge_growth.into();
    summary["detail"]["kill_at_s"] = kill_s.into();
    summary["detail"]["producer_drain_s"] = drain.as_secs_f64().into();
    summary["detail"]["producer_sending_s"] = sent.sending_s.into();
    summary["detail"]["producer_rate_per_s"] = sent.rate_per_s().into();
    summary["detail"]["load"] = load;
    summary["detail"]["scheduler_after_warmup"] = serde_json::json!({
        "main": sched_warm.zip(sched_end).map(|(w, e)| w.since(e)),
        "edge": edge_sched_warm.zip(edge_sched_end).map(|(w, e)| w.since(e)),
    });
    if edge_growth.is_some_and(|g| g > RSS_BUDGET) {
        summary["pass"] = false.into();
    }
    summary["detail"]["scheduling"] = scheduling(a.fifo_priority, &baselines).into();
    summary["detail"]["producer"] = match a.producer {
        ProducerKind::Python => format!("python ({})", python.display()),
        ProducerKind::Rust => "rust".into(),
    }
    .into();
    summary["detail"]["rss_fault_step_bytes"] = (rss_warm - rss_before_faults).into();
    summary["detail"]["rss_mib_at_s"] = rss
        .iter()
        .map(|(t, b)| serde_json::json!([t.round(), *b as f64 / (1 << 20) as f64]))
        .collect();
    if let Some(p) = &a.report {
        std::fs::write(p, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("cannot write the report to {}", p.display()))?;
    }
    if a.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    }
    Ok(if summary["pass"] == true {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn result_u64(r: &RunReport, path: &[&str]) -> u64 {
    let mut v = &serde_json::Value::Object(r.results.clone());
    for p in path {
        v = &v[*p];
    }
    v.as_u64().unwrap_or(0)
}

fn judge(
    r: &RunReport,
    sent: &Sent,
    baselines: &[CpuBaseline],
    killed: Option<u32>,
    rss_growth: i64,
    wall: Duration,
) -> serde_json::Value {
    let (valid_sent, bad_sent, refusals) = (sent.valid, sent.bad, sent.refusals);
    // The ingress's counts are its last incarnation's (the killed one's report died
    // with it); the sink's are the whole run's.
    let accepted = result_u64(r, &["ingress", "accepted"]);
    let delivered = result_u64(r, &["sink", "valid"]);
    let distinct = result_u64(r, &["sink", "distinct"]);
    let duplicates = result_u64(r, &["sink", "duplicates"]);
    let invalid_delivered = result_u64(r, &["sink", "invalid"]);
    let chain_lost = result_u64(r, &["checker", "lost"])
        + result_u64(r, &["checker", "lost_end_to_end"])
        + result_u64(r, &["checker", "corrupt"]);
    let lost = valid_sent.saturating_sub(distinct) + chain_lost;
    let unaffected: Vec<_> = r
        .actors
        .iter()
        .filter(|a| a.process == "main" && a.name != "fault")
        .collect();
    let misses: u64 = unaffected.iter().map(|a| a.deadline_misses).sum();
    let jitter = unaffected
        .iter()
        .map(|a| a.start_jitter_ns.p99)
        .max()
        .unwrap_or(0);
    // When the unaffected actors missed (release times, s): one time shared by every
    // actor is a stall of the whole thread or machine, scattered ones are slow ticks.
    let mut miss_times: Vec<u64> = unaffected
        .iter()
        .flat_map(|a| a.first_misses.iter().map(|m| m.release_ns / 10_000_000))
        .collect();
    miss_times.sort_unstable();
    miss_times.dedup();
    // The same misses against the bare loops' stalls (times on CLOCK_MONOTONIC). A
    // miss past the first 256 of an actor has no time: it counts as outside.
    let origin = r.start_mono_ns;
    let in_stalls = if origin == 0 {
        0
    } else {
        unaffected
            .iter()
            .flat_map(|a| a.first_misses.iter())
            .filter(|m| in_machine_stall(origin + m.release_ns, m.late_ns, baselines, CYCLE_NS))
            .count() as u64
    };
    let bare_loops: Vec<serde_json::Value> = baselines
        .iter()
        .map(|b| {
            let times: Vec<f64> = b
                .late
                .iter()
                .map(|w| (w.release_ns.saturating_sub(origin) / 10_000_000) as f64 / 100.0)
                .collect();
            serde_json::json!({
                "cpu": b.cpu,
                "wakes": b.wakes,
                "late_wakes": b.late.len(),
                "worst_late_ns": b.late.iter().map(|w| w.late_ns).max().unwrap_or(0),
                "late_times_s": times,
            })
        })
        .collect();
    let actor_restarts: u64 = r.actors.iter().map(|a| a.restarts).sum();
    let process_restarts: u64 = r.processes.iter().map(|p| p.restarts as u64).sum();
    let restarts = actor_restarts + process_restarts;
    let misses_outside = misses - in_stalls.min(misses);
    let pass = lost == 0
        && duplicates == 0
        && distinct == valid_sent
        && invalid_delivered == 0
        && misses_outside == 0
        && restarts >= 2
        && refusals == bad_sent
        && rss_growth <= RSS_BUDGET;
    serde_json::json!({
        "lost": lost,
        "duplicates": duplicates,
        "deadline_misses_unaffected": misses,
        "restarts": restarts,
        "jitter_p99_ns": jitter,
        "rss_growth_bytes": rss_growth,
        "pass": pass,
        "detail": {
            "seconds": wall.as_secs_f64(),
            "valid_sent": valid_sent,
            "accepted_by_ingress_last_incarnation": accepted,
            "delivered_valid": delivered,
            "delivered_distinct": distinct,
            "delivered_unnumbered": result_u64(r, &["sink", "unnumbered"]),
            "ingress_last_incarnation": r.results.get("ingress").cloned(),
            "delivered_invalid": invalid_delivered,
            "bad_sent": bad_sent,
            "refused": refusals,
            "chain_received": result_u64(r, &["checker", "received"]),
            "chain_lost": chain_lost,
            "actor_restarts": actor_restarts,
            "process_restarts": process_restarts,
            "killed_pid": killed,
            "producer_reconnects": sent.reconnects,
            "producer_resent": sent.resent,
            "producer_unacked_valid": sent.unacked_valid,
            "producer_form": sent.form,
            "miss_times_s": miss_times.iter().map(|t| *t as f64 / 100.0).collect::<Vec<_>>(),
            "misses_in_machine_stalls": in_stalls,
            "misses_outside_machine_stalls": misses_outside,
            "bare_loops": bare_loops,
            "safe_mode": r.safe_mode,
            "misses_by_actor": r
                .actors
                .iter()
                .map(|a| (a.name.clone(), a.deadline_misses.into()))
                .collect::<serde_json::Map<String, serde_json::Value>>(),
        }
    })
}
