//! `ambit bench python`: one Python actor tick's round trip (the scheduler's release, a
//! `tick` that does nothing, its answer), beside a bare iceoryx2 ping-pong with a Python
//! peer (`python -m ambit.pingpong`: the same services, payloads and event wake-ups,
//! without `ambit.runner` and the scheduler), in one run.

use std::io::{BufRead, BufReader};
use std::process::{Command, ExitCode, Stdio};
use std::time::Duration;

use ambit_runtime::bus::{Bus, open_service, service_name};
use ambit_runtime::clock;
use ambit_runtime::launcher::RunOptions;
use ambit_runtime::metrics::{Quantiles, ns_histogram};
use ambit_runtime::python::CONTROL_LIMITS;
use ambit_schemas::{TickDone, TickRelease};
use anyhow::{Context as _, Result, anyhow, bail};
use clap::Args;
use iceoryx2::prelude::*;
use serde_json::json;

#[derive(Args)]
pub struct PythonArgs {
    /// Round trips measured by each side (after 500 of warm-up).
    #[arg(long, default_value_t = 20_000)]
    pub ticks: u64,
    /// The interpreter (default: $AMBIT_PYTHON, else python3); it needs iceoryx2 0.10
    /// and the `ambit` package (pip install ./python).
    #[arg(long)]
    pub python: Option<String>,
    /// Print only the JSON report.
    #[arg(long)]
    pub json: bool,
}

/// A Python actor that does nothing: what the round trip costs without work.
const NOOP_ACTOR: &str = "class Noop:\n    def __init__(self, config, ports):\n        pass\n\n    def tick(self, ctx):\n        pass\n";

const WARMUP: u64 = 500;

/// The scheduler ticking a no-op Python actor at 1 kHz on the sim clock (as fast as the
/// round trips allow): the report's tick times are the round trips.
fn ambit_ticks(python: &str, ticks: u64) -> Result<(Quantiles, u64)> {
    let dir = std::env::temp_dir().join(format!("ambit-bench-python-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    std::fs::write(dir.join("noop.py"), NOOP_ACTOR)?;
    let text = format!(
        "[runtime]\ncycle = \"1ms\"\nclock = \"sim\"\nduration = \"{}ms\"\n\n[[actor]]\nname = \"noop\"\nkind = \"python\"\nrate_hz = 1000\npath = \"noop.py\"\nclass = \"Noop\"\npython = {python:?}\n",
        ticks + WARMUP
    );
    let file = dir.join("bench.toml");
    let r =
        super::bench::run_generated(&file.display().to_string(), &text, &RunOptions::default())?;
    let _ = std::fs::remove_dir_all(&dir);
    let a = &r.actors[0];
    Ok((a.tick_ns, a.ticks))
}

/// Rust pings, a bare iceoryx2 Python loop answers: the transport alone.
fn raw_ping_pong(python: &str, ticks: u64) -> Result<Quantiles> {
    let domain = ambit_runtime::launcher::fresh_domain();
    let bus = Bus::new(&domain, "bench-python").map_err(|e| anyhow!(e))?;
    let ping = open_service::<TickRelease>(bus.node(), &domain, "bench/ping", &CONTROL_LIMITS)
        .map_err(|e| anyhow!(e))?
        .publisher_builder()
        .max_loaned_samples(2)
        .create()
        .map_err(|e| anyhow!("{e:?}"))?;
    let pong = open_service::<TickDone>(bus.node(), &domain, "bench/pong", &CONTROL_LIMITS)
        .map_err(|e| anyhow!(e))?
        .subscriber_builder()
        .buffer_size(CONTROL_LIMITS.buffer)
        .create()
        .map_err(|e| anyhow!("{e:?}"))?;
    let event = |topic: &str| -> Result<_> {
        let name = ServiceName::new(&service_name(&domain, topic)).map_err(|e| anyhow!("{e:?}"))?;
        bus.node()
            .service_builder(&name)
            .event()
            .max_notifiers(CONTROL_LIMITS.max_publishers)
            .max_listeners(CONTROL_LIMITS.max_subscribers)
            .max_nodes(CONTROL_LIMITS.max_nodes)
            .open_or_create()
            .map_err(|e| anyhow!("{e:?}"))
    };
    let wake = event("bench/ping-event")?
        .notifier_builder()
        .create()
        .map_err(|e| anyhow!("{e:?}"))?;
    let woke = event("bench/pong-event")?
        .listener_builder()
        .create()
        .map_err(|e| anyhow!("{e:?}"))?;
    let total = (ticks + WARMUP).to_string();
    let mut child = Command::new(python)
        .args([
            "-m",
            "ambit.pingpong",
            "--domain",
            &domain,
            "--count",
            &total,
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .with_context(|| format!("cannot start `{python}`"))?;
    let mut line = String::new();
    BufReader::new(child.stdout.take().context("peer stdout")?).read_line(&mut line)?;
    if line.trim() != "ready" {
        let _ = child.kill();
        bail!(
            "the Python ping-pong peer did not start (`{python} -m ambit.pingpong`: is the ambit package installed? pip install ./python)"
        );
    }
    // The peer's ports are connected once it printed `ready`.
    let mut h = ns_histogram();
    for k in 0..ticks + WARMUP {
        let t0 = clock::mono_ns();
        ping.send_copy(TickRelease {
            tick: k,
            ..Default::default()
        })
        .map_err(|e| anyhow!("{e:?}"))?;
        wake.notify().map_err(|e| anyhow!("{e:?}"))?;
        loop {
            if let Some(s) = pong.receive().map_err(|e| anyhow!("{e:?}"))? {
                if s.tick == k {
                    break;
                }
                continue;
            }
            let n = woke
                .timed_wait(|_| {}, Duration::from_secs(5))
                .map_err(|e| anyhow!("{e:?}"))?;
            if n == 0 {
                let _ = child.kill();
                bail!("the Python peer did not answer ping {k} within 5 s");
            }
        }
        if k >= WARMUP {
            let _ = h.record((clock::mono_ns() - t0).max(1));
        }
    }
    let status = child.wait()?;
    if !status.success() {
        bail!("the Python peer exited with {status}");
    }
    Ok(Quantiles::of(&h))
}

pub fn run(a: PythonArgs) -> Result<ExitCode> {
    let python = a
        .python
        .or_else(|| std::env::var("AMBIT_PYTHON").ok())
        .unwrap_or_else(|| "python3".into());
    let raw = raw_ping_pong(&python, a.ticks)?;
    let (am, n) = ambit_ticks(&python, a.ticks)?;
    let report = json!({
        "ticks": n,
        "ambit_tick_round_trip": {"p50_ns": am.p50, "p99_ns": am.p99, "max_ns": am.max},
        "raw_iceoryx2_python_ping_pong": {"p50_ns": raw.p50, "p99_ns": raw.p99, "max_ns": raw.max},
        "ratio_p50": am.p50 as f64 / raw.p50.max(1) as f64,
        "ratio_p99": am.p99 as f64 / raw.p99.max(1) as f64,
        "target_p50_ns": 100_000,
    });
    if !a.json {
        eprintln!(
            "python tick round trip p50 {} us p99 {} us | raw iceoryx2 Python ping-pong p50 {} us p99 {} us",
            am.p50 / 1000,
            am.p99 / 1000,
            raw.p50 / 1000,
            raw.p99 / 1000
        );
    }
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(ExitCode::SUCCESS)
}
