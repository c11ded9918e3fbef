//! `ambit mcap info FILE`: what a recording holds.

use std::path::PathBuf;
use std::process::ExitCode;

use ambit_runtime::recorder::read_recording;
use anyhow::{Result, anyhow};
use clap::Subcommand;

#[derive(Subcommand)]
pub enum McapCommand {
    /// Channels, schemas, message counts and the time range of a recording.
    Info {
        /// The MCAP file.
        file: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(c: McapCommand) -> Result<ExitCode> {
    match c {
        McapCommand::Info { file, json } => {
            let info = read_recording(&file, |_, _, _| {}).map_err(|e| anyhow!(e))?;
            if json {
                println!("{}", serde_json::to_string_pretty(&info)?);
                return Ok(ExitCode::SUCCESS);
            }
            println!("file:      {}", file.display());
            println!("messages:  {}", info.messages);
            println!(
                "duration:  {:.3} s ({} .. {} ns)",
                (info.end_ns - info.start_ns) as f64 * 1e-9,
                info.start_ns,
                info.end_ns
            );
            println!(
                "summary:   {}",
                if info.has_summary {
                    "yes"
                } else {
                    "no (the run did not stop cleanly)"
                }
            );
            if let Some(t) = &info.truncated {
                println!("truncated: {t}");
            }
            println!("channels:");
            for c in &info.channels {
                println!(
                    "  {:<32} {:<26} {:<6} {:>9} msgs",
                    c.topic, c.schema, c.encoding, c.messages
                );
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
