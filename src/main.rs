//! The `ambit` command line: run and check manifests, inspect a live bus, benchmark.

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use stats_alloc::{INSTRUMENTED_SYSTEM, StatsAlloc};
use std::alloc::System;

/// Counts heap allocations so benches can report allocations per operation
/// (`ambit bench qp` reads it).
#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Ambit: a zero-copy runtime for robot learning from demonstration.
#[derive(Parser)]
#[command(name = "ambit", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a manifest (all its process groups) and optionally write a JSON report.
    Run(cli::run::RunArgs),
    /// Validate a manifest fully without starting anything (exit code 2 on errors).
    Check(cli::run::CheckArgs),
    /// List the registered actor kinds.
    Kinds,
    /// List live topics (iceoryx2 services) of a domain with their types.
    Topics(cli::inspect::TopicsArgs),
    /// Print samples of a live topic as JSON lines.
    Echo(cli::inspect::EchoArgs),
    /// Measure the publish rate of a live topic.
    Hz(cli::inspect::HzArgs),
    /// Benchmarks that print JSON reports with a baseline measured in the same run.
    #[command(subcommand)]
    Bench(cli::bench::BenchCommand),
    /// Experiments of the paper over seeds (JSON summary, SVG plots).
    #[command(subcommand)]
    Experiment(cli::experiment::ExperimentCommand),
    /// Train a learner (Q-learning or FQL) on an environment, per seed.
    Learn(cli::learn::LearnArgs),
    /// Inspect MCAP recordings.
    #[command(subcommand)]
    Mcap(cli::mcap::McapCommand),
    /// Fuzzy inference systems: evaluate, benchmark and convert FLL/TOML engines.
    Fis(cli::fis::FisArgs),
    /// Republish a recording's topics on a live bus with their recorded timing.
    Replay(cli::replay::ReplayArgs),
    /// Print the actor/topic graph of a manifest (Graphviz DOT or Mermaid).
    Graph(cli::graph::GraphArgs),
    /// Live view of a running domain: per-actor tick times, jitter, misses; topic rates.
    Top(cli::top::TopArgs),
    /// Soak: a long real-clock run under injected faults (SIGKILLed child, panicking
    /// actor, malformed and NaN JSON), reporting lost data, misses, restarts, RSS growth.
    Soak(cli::soak::SoakArgs),
    /// Internal: one process group of a run (started by `ambit run`).
    #[command(name = "__child", hide = true)]
    Child(cli::run::ChildArgs),
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    // iceoryx2 warns that it runs on its built-in defaults; Ambit sets every limit itself.
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(a) => cli::run::run(a),
        Command::Check(a) => cli::run::check(a),
        Command::Kinds => cli::run::kinds(),
        Command::Topics(a) => cli::inspect::topics(a),
        Command::Echo(a) => cli::inspect::echo(a),
        Command::Hz(a) => cli::inspect::hz(a),
        Command::Bench(b) => cli::bench::run(b),
        Command::Experiment(c) => cli::experiment::run(c),
        Command::Learn(a) => cli::learn::run(a).map(|()| ExitCode::SUCCESS),
        Command::Mcap(c) => cli::mcap::run(c),
        Command::Fis(a) => cli::fis::run(a).map(|()| ExitCode::SUCCESS),
        Command::Replay(a) => cli::replay::run(a),
        Command::Graph(a) => cli::graph::run(a),
        Command::Top(a) => cli::top::run(a),
        Command::Soak(a) => cli::soak::run(a),
        Command::Child(a) => cli::run::child(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
