//! # ambit: the operational command line, as a library
//!
//! `ambit run | check | kinds | topics | echo | hz | top | graph | replay | mcap | fis |
//! learn | experiment | bench bus | bench cycle`, one module each under [`cli`]. The binary
//! is [`main_with`]`(`[`registry`]`())`; a user's binary is the same CLI with their own
//! actor kinds added to the registry (child processes included, since they are started
//! from the same binary):
//!
//! ```no_run
//! fn main() -> std::process::ExitCode {
//!     let mut registry = ambit::registry();
//!     // registry.register::<my_crate::Follow>();
//!     ambit::main_with(registry)
//! }
//! ```

pub mod cli;

use std::process::ExitCode;
use std::sync::OnceLock;

use ambit_runtime::Registry;
use clap::{Parser, Subcommand};

static REGISTRY: OnceLock<Registry> = OnceLock::new();

/// Every built-in actor kind: the generic ones (`ambit_actors`), come-to-me's, and
/// `bridge.zenoh` with the `zenoh` feature.
pub fn registry() -> Registry {
    #[allow(unused_mut)]
    let mut r = ambit_come_to_me::registry();
    #[cfg(feature = "zenoh")]
    r.register::<ambit_bridge::ZenohBridge>();
    r
}

/// The registry this process runs with (the one handed to [`main_with`]; the built-in
/// [`registry`] when the CLI functions are called without it, as in tests).
pub fn active_registry() -> &'static Registry {
    REGISTRY.get_or_init(registry)
}

/// Logs to stderr, filtered by `RUST_LOG` (default `info`), coloured only when
/// [`log_colour`] says so.
pub fn init_logging() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .with_writer(std::io::stderr)
        .with_ansi(log_colour())
        .init();
    // iceoryx2 warns that it runs on its built-in defaults; Ambit sets every limit itself.
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
}

/// Whether logs on stderr may carry ANSI colour: only when stderr is a terminal and
/// `NO_COLOR` is unset or empty (<https://no-color.org>), so a log redirected to a file
/// stays plain text.
pub fn log_colour() -> bool {
    use std::io::IsTerminal as _;
    colour_allowed(
        std::io::stderr().is_terminal(),
        std::env::var_os("NO_COLOR").as_deref(),
    )
}

/// [`log_colour`]'s rule, given whether the stream is a terminal and `NO_COLOR`'s value.
fn colour_allowed(terminal: bool, no_color: Option<&std::ffi::OsStr>) -> bool {
    terminal && no_color.is_none_or(|v| v.is_empty())
}

/// The exit code of a command's result, printing the error chain on failure.
pub fn exit_code(result: anyhow::Result<ExitCode>) -> ExitCode {
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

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
    /// Internal: one process group of a run (started by `ambit run`).
    #[command(name = "__child", hide = true)]
    Child(cli::run::ChildArgs),
}

/// Runs the `ambit` command line with `registry`'s actor kinds: parses the arguments,
/// runs the command, and returns its exit code.
pub fn main_with(registry: Registry) -> ExitCode {
    init_logging();
    if REGISTRY.set(registry).is_err() {
        tracing::warn!("main_with called twice; the first registry stays");
    }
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
        Command::Child(a) => cli::run::child(a, active_registry()),
    };
    exit_code(result)
}

#[cfg(test)]
mod tests {
    use super::colour_allowed;
    use std::ffi::OsStr;

    #[test]
    fn colour_only_on_a_terminal_without_no_color() {
        assert!(colour_allowed(true, None));
        assert!(colour_allowed(true, Some(OsStr::new(""))));
        assert!(!colour_allowed(true, Some(OsStr::new("1"))));
        assert!(!colour_allowed(false, None));
        assert!(!colour_allowed(false, Some(OsStr::new("1"))));
    }
}
