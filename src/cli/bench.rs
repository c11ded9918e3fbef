//! `ambit bench bus | cycle | python | naoqi`: the bus, the scheduler, Python actors and the
//! NAOqi bridge against their baselines, JSON
//! with the baseline measured in the same run (the other benches are `ambit-lab bench`).

use std::process::ExitCode;

use ambit_runtime::Manifest;
use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::metrics::RunReport;
use anyhow::{Result, anyhow};
use clap::Subcommand;

/// Checks and runs a manifest a bench wrote (`text`, named `file` in messages and for
/// its relative paths) with `opts`, in this binary: the run's report.
pub(crate) fn run_generated(file: &str, text: &str, opts: &RunOptions) -> Result<RunReport> {
    let checked = Manifest::parse(file, text)
        .and_then(|m| m.check(crate::active_registry()))
        .map_err(|d| anyhow!("{d}"))?;
    let exe = std::env::current_exe()?;
    Ok(launcher::run(
        &checked,
        crate::active_registry(),
        opts,
        &exe,
    )?)
}

#[derive(Subcommand)]
pub enum BenchCommand {
    /// Cross-process ping-pong latency and one-way throughput: Ambit ports vs raw iceoryx2.
    Bus(super::bench_bus::BusArgs),
    /// Start jitter of the scheduler at 20 ms and 1 ms vs a bare absolute-deadline loop.
    Cycle(super::bench_cycle::CycleArgs),
    /// A Python actor's tick round trip vs a bare iceoryx2 Python ping-pong.
    Python(super::bench_python::PythonArgs),
    /// A robot.naoqi cycle's round trip to the NAOqi stand-in vs a bare `qi` call loop.
    Naoqi(super::bench_naoqi::NaoqiArgs),
    /// Internal: the peer process of `bench bus`.
    #[command(name = "bus-peer", hide = true)]
    BusPeer(super::bench_bus::PeerArgs),
}

pub fn run(b: BenchCommand) -> Result<ExitCode> {
    match b {
        BenchCommand::Bus(a) => super::bench_bus::run(a),
        BenchCommand::Cycle(a) => super::bench_cycle::run(a),
        BenchCommand::Python(a) => super::bench_python::run(a),
        BenchCommand::Naoqi(a) => super::bench_naoqi::run(a),
        BenchCommand::BusPeer(a) => super::bench_bus::peer(a),
    }
}
