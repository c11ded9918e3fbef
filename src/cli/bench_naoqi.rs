//! `ambit bench naoqi`: one `robot.naoqi` cycle's round trip to the NAOqi stand-in
//! (targets out through `ALMotion.setAngles`, sensors in through one
//! `ALMemory.getListData` and `ALMotion.getRobotPosition`), beside a bare `qi` loop
//! making the same calls (`python -m ambit.naoqi_bench`: no bus, scheduler, queues or
//! I/O thread), on the same stand-in in one run.
//!
//! The bridge's round trip is timed inside it: from the tick's queueing of the cycle
//! (after it read and clamped the `JointTargets`) to the sensor answer in hand for the
//! next tick (`timing_log`). What the next tick adds (waiting for its release) is the
//! schedule's period, not the round trip.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, Stdio};

use ambit_runtime::Manifest;
use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::metrics::{Quantiles, ns_histogram};
use anyhow::{Context as _, Result, anyhow, bail};
use clap::Args;
use serde_json::{Value, json};

#[derive(Args)]
pub struct NaoqiArgs {
    /// Cycles measured by each side (after 50 of warm-up).
    #[arg(long, default_value_t = 1000)]
    pub cycles: u64,
    /// The bridge's rate, Hz (the robot's is 50; faster only shortens the bench).
    #[arg(long, default_value_t = 100)]
    pub rate_hz: u32,
    /// The interpreter (default: $AMBIT_PYTHON, else python3); it needs qi 3.1.5,
    /// iceoryx2 0.10 and the `ambit` package (pip install qi==3.1.5 ./python).
    #[arg(long)]
    pub python: Option<String>,
    /// Print only the JSON report.
    #[arg(long)]
    pub json: bool,
}

const WARMUP: u64 = 50;

/// The bridge's far side: every tick, the last joint state back as targets (stiffness
/// 1), the HeadYaw slowly moving, so each cycle carries a setAngles.
const TARGETS_ACTOR: &str = r#"import math


class Targets:
    def __init__(self, config, ports):
        self.state = ports.subscribe("state")
        self.out = ports.publish("targets")
        self.last = None

    def tick(self, ctx):
        s = self.state.latest()
        if s is not None:
            self.last = s
        if self.last is None:
            return
        with self.out.loan() as t:
            for i in range(26):
                t.position[i] = self.last.position[i]
                t.stiffness[i] = 1.0
            t.position[0] = 0.2 * math.sin(0.01 * ctx.tick)
"#;

/// The stand-in, killed when dropped.
struct StandIn(Child);

impl Drop for StandIn {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts the stand-in on a free loopback port; its endpoint.
fn stand_in(python: &str) -> Result<(StandIn, String)> {
    let mut child = Command::new(python)
        .args(["-m", "ambit.naoqi_standin", "--url", "tcp://127.0.0.1:0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .with_context(|| format!("cannot start `{python} -m ambit.naoqi_standin`"))?;
    let out = child.stdout.take().context("stand-in stdout")?;
    let guard = StandIn(child);
    let mut lines = BufReader::new(out).lines();
    let endpoint = lines
        .by_ref()
        .map_while(Result::ok)
        .find_map(|l| l.strip_prefix("listening ").map(str::to_string))
        .ok_or_else(|| {
            anyhow!(
                "the NAOqi stand-in did not start (`{python} -m ambit.naoqi_standin`: pip install qi==3.1.5 ./python)"
            )
        })?;
    // Its later lines (`serving`, `moving`, `rest`) are read and dropped.
    std::thread::spawn(move || lines.map_while(Result::ok).for_each(drop));
    Ok((guard, endpoint))
}

/// The bare `qi` loop's round trips, ns.
fn raw_loop(python: &str, endpoint: &str, cycles: u64) -> Result<Vec<u64>> {
    let out = Command::new(python)
        .args(["-m", "ambit.naoqi_bench", "--url", endpoint])
        .args([
            "--cycles",
            &cycles.to_string(),
            "--warmup",
            &WARMUP.to_string(),
        ])
        .stderr(Stdio::inherit())
        .output()
        .with_context(|| format!("cannot start `{python} -m ambit.naoqi_bench`"))?;
    if !out.status.success() {
        bail!("`{python} -m ambit.naoqi_bench` exited with {}", out.status);
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("result "))
        .context("`ambit.naoqi_bench` printed no result")?;
    samples(&serde_json::from_str(line)?)
}

fn samples(v: &Value) -> Result<Vec<u64>> {
    v["cycle_round_trip_ns"]
        .as_array()
        .context("no cycle_round_trip_ns")?
        .iter()
        .map(|x| x.as_u64().context("a round trip that is not a count of ns"))
        .collect()
}

/// The path of the bridge's file in the interpreter's `ambit` package.
fn bridge_path(python: &str) -> Result<PathBuf> {
    let out = Command::new(python)
        .args(["-c", "import ambit.naoqi as m; print('path ' + m.__file__)"])
        .stderr(Stdio::inherit())
        .output()?;
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("path "))
        .map(PathBuf::from)
        .context("the `ambit` package has no `naoqi` module (pip install qi==3.1.5 ./python)")
}

/// The bridge on the real clock against the stand-in; its round trips (ns) and results.
fn ambit_cycles(
    python: &str,
    endpoint: &str,
    a: &NaoqiArgs,
    dir: &Path,
) -> Result<(Vec<u64>, Value)> {
    std::fs::write(dir.join("targets.py"), TARGETS_ACTOR)?;
    let timing = dir.join("timing.json");
    let bridge = bridge_path(python)?;
    // A fifth more than the cycles take, and 0.5 s: the first cycles wait for the
    // targets actor's first sample; the samples past `cycles` are dropped.
    let ms = ((a.cycles + WARMUP) * 1200).div_ceil(u64::from(a.rate_hz)) + 500;
    let text = format!(
        r#"[runtime]
cycle = "{period}us"
clock = "real"
duration = "{ms}ms"

[[actor]]
name = "targets"
kind = "python"
rate_hz = {rate}
path = "targets.py"
class = "Targets"
python = {python:?}
subscribe = {{ state = {{ topic = "robot/joint_state", type = "JointState", feedback = true }} }}
publish = {{ targets = {{ topic = "robot/joint_targets", type = "JointTargets" }} }}

[[actor]]
name = "nao"
kind = "python"
rate_hz = {rate}
path = {bridge:?}
class = "NaoqiBridge"
python = {python:?}
thread = "naoqi"
subscribe = {{ targets = {{ topic = "robot/joint_targets", type = "JointTargets" }} }}
publish = {{ joints = {{ topic = "robot/joint_state", type = "JointState" }},
            odom = {{ topic = "robot/odometry", type = "Odometry" }} }}
config = {{ url = {endpoint:?}, timing_log = {timing:?}, guardian = false }}
"#,
        period = 1_000_000 / a.rate_hz,
        rate = a.rate_hz,
        bridge = bridge.display().to_string(),
        timing = timing.display().to_string(),
    );
    let file = dir.join("bench.toml");
    let checked = Manifest::parse(&file.display().to_string(), &text)
        .and_then(|m| m.check(crate::active_registry()))
        .map_err(|d| anyhow!("{d}"))?;
    let exe = std::env::current_exe()?;
    let r = launcher::run(
        &checked,
        crate::active_registry(),
        &RunOptions::default(),
        &exe,
    )?;
    let log: Value = serde_json::from_str(
        &std::fs::read_to_string(&timing)
            .with_context(|| format!("the bridge wrote no {}", timing.display()))?,
    )?;
    let all = samples(&log)?;
    let nao = r.results.get("nao").cloned().unwrap_or(Value::Null);
    let measured = all
        .into_iter()
        .skip(WARMUP as usize)
        .take(a.cycles as usize);
    Ok((measured.collect(), nao))
}

fn quantiles(ns: &[u64]) -> Quantiles {
    let mut h = ns_histogram();
    for &v in ns {
        let _ = h.record(v.max(1));
    }
    Quantiles::of(&h)
}

pub fn run(a: NaoqiArgs) -> Result<ExitCode> {
    if a.rate_hz == 0 || a.rate_hz > 1000 {
        bail!(
            "--rate-hz {}: give 1 to 1000 (the robot runs at 50)",
            a.rate_hz
        );
    }
    let python = a
        .python
        .clone()
        .or_else(|| std::env::var("AMBIT_PYTHON").ok())
        .unwrap_or_else(|| "python3".into());
    let dir = std::env::temp_dir().join(format!("ambit-bench-naoqi-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let (_stand_in, endpoint) = stand_in(&python)?;
    let raw = raw_loop(&python, &endpoint, a.cycles)?;
    let result = ambit_cycles(&python, &endpoint, &a, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    let (am, nao) = result?;
    if am.is_empty() || raw.is_empty() {
        bail!(
            "no cycles measured (bridge {}, raw {})",
            am.len(),
            raw.len()
        );
    }
    let (aq, rq) = (quantiles(&am), quantiles(&raw));
    let report = json!({
        "cycles": {"ambit": am.len(), "raw": raw.len()},
        "rate_hz": a.rate_hz,
        "calls_per_cycle": ["ALMotion.setAngles", "ALMemory.getListData", "ALMotion.getRobotPosition"],
        "ambit_cycle_round_trip": {"p50_ns": aq.p50, "p99_ns": aq.p99, "max_ns": aq.max},
        "raw_qi_call_loop": {"p50_ns": rq.p50, "p99_ns": rq.p99, "max_ns": rq.max},
        "ratio_p50": aq.p50 as f64 / rq.p50.max(1) as f64,
        "ratio_p99": aq.p99 as f64 / rq.p99.max(1) as f64,
        "target_p50_ns": 2_000_000,
        "bridge": {
            "sent": nao["sent"], "command_drops": nao["command_drops"],
            "reply_drops": nao["reply_drops"], "published": nao["published"],
        },
    });
    if !a.json {
        eprintln!(
            "naoqi cycle round trip p50 {} us p99 {} us | bare qi loop p50 {} us p99 {} us",
            aq.p50 / 1000,
            aq.p99 / 1000,
            rq.p50 / 1000,
            rq.p99 / 1000
        );
    }
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(ExitCode::SUCCESS)
}
