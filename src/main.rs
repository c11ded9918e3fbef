//! The `ambit` command line.
use clap::{Parser, Subcommand};

mod cli;

/// Ambit: a zero-copy robot-learning runtime.
#[derive(Parser)]
#[command(name = "ambit", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fuzzy inference systems: evaluate, benchmark and convert FLL engines.
    Fis(cli::fis::FisArgs),
}

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()),
        )
        .init();
    match Cli::parse().command {
        Command::Fis(args) => cli::fis::run(args),
    }
}
