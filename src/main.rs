//! The `ambit` command line.

mod cli;

use clap::{Parser, Subcommand};

/// Ambit: a zero-copy robot-learning runtime.
#[derive(Parser)]
#[command(name = "ambit", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Train a learner (Q-learning or FQL) on an environment, per seed.
    Learn(cli::learn::LearnArgs),
}

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    match Cli::parse().command {
        Command::Learn(args) => cli::learn::run(args),
    }
}
