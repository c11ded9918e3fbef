//! `ambit bench ingress --json`: Kinect JSON frames over a real WebSocket through the
//! context ingress into an iceoryx2 bus subscriber. Prints
//! `{"frames_per_s","latency_ns":{"p50","p99"},"throttled_rate_per_s","lost"}`.

use super::ingress_measure::{IngressBenchConfig, run_ingress_bench};
use anyhow::anyhow;

/// Arguments of `ambit bench ingress`.
#[derive(Debug, clap::Args)]
pub struct BenchIngressArgs {
    /// Print the JSON report (the only output format).
    #[arg(long)]
    pub json: bool,
    /// Frames of the unthrottled throughput phase.
    #[arg(long, default_value_t = 20_000)]
    pub frames: usize,
    /// Length of the throttled phase, s (the first second is warm-up).
    #[arg(long, default_value_t = 4.0)]
    pub throttle_seconds: f64,
}

pub fn run(a: BenchIngressArgs) -> anyhow::Result<()> {
    let c = IngressBenchConfig {
        frames: a.frames,
        throttle_seconds: a.throttle_seconds.max(2.0),
        ..Default::default()
    };
    let report = run_ingress_bench(&c).map_err(|e| anyhow!("bench ingress: {e}"))?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
