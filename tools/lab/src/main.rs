//! `ambit-lab`: the laboratory binary. Benchmarks against peers (the QP, the ingress,
//! the whole control cycle, recording, the Zenoh bridge) and the fault-injecting soak;
//! the operational CLI is `ambit`.
//!
//! It counts heap allocations (a `stats_alloc` global allocator) for `bench qp`'s
//! allocations per solve; `ambit` itself runs on the plain system allocator.

mod bench;
mod soak;

use std::alloc::System;
use std::process::ExitCode;

use ambit_runtime::Registry;
use clap::{Parser, Subcommand};
use stats_alloc::{INSTRUMENTED_SYSTEM, StatsAlloc};

/// Counts heap allocations so benches can report allocations per operation.
#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Ambit's laboratory: benchmarks against peers and the soak.
#[derive(Parser)]
#[command(name = "ambit-lab", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Benchmarks that print JSON reports with a baseline measured in the same run.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Soak: a long real-clock run under injected faults (SIGKILLed child, panicking
    /// actor, malformed and NaN JSON), reporting lost data, misses, restarts, RSS growth.
    Soak(soak::SoakArgs),
    /// Internal: one process group of a run (started by this binary's runs).
    #[command(name = "__child", hide = true)]
    Child(ambit::cli::run::ChildArgs),
}

/// Every kind `ambit` knows, plus the soak's fault injectors.
pub fn registry() -> Registry {
    let mut r = ambit::registry();
    soak::faults::register(&mut r);
    r
}

fn main() -> ExitCode {
    ambit::init_logging();
    let result = match Cli::parse().command {
        Command::Bench(b) => bench::run(b),
        Command::Soak(a) => soak::run(a),
        Command::Child(a) => ambit::cli::run::child(a, &registry()),
    };
    ambit::exit_code(result)
}
