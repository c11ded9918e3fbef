//! `ambit bench ...`: benchmarks that print JSON with a baseline from the same run.

use std::process::ExitCode;

use anyhow::Result;
use clap::Subcommand;

#[derive(Subcommand)]
pub enum BenchCommand {
    /// Cross-process ping-pong latency and one-way throughput: Ambit ports vs raw iceoryx2.
    Bus(super::bench_bus::BusArgs),
    /// Start jitter of the scheduler at 20 ms and 1 ms vs a bare absolute-deadline loop.
    Cycle(super::bench_cycle::CycleArgs),
    /// The balancer QP over a recorded hula-hoop trajectory (solve time, allocations).
    Qp(super::bench_qp::BenchQpArgs),
    /// Kinect JSON over WebSocket through the context ingress into the bus.
    Ingress(super::bench_ingress::BenchIngressArgs),
    /// One 20 ms control cycle of the come-to-me graph (per actor) and the sim clock's speed-up.
    Pipeline(super::bench_pipeline::PipelineArgs),
    /// Recording overhead on the pipeline-demo chain (sim clock) and MCAP throughput.
    Record(super::bench_record::RecordArgs),
    /// Cross-process latency over the Zenoh bridge vs the local bus, and Zenoh throughput.
    #[cfg(feature = "zenoh")]
    Bridge(super::bench_bridge::BridgeArgs),
    /// Internal: the peer process of `bench bridge`.
    #[cfg(feature = "zenoh")]
    #[command(name = "bridge-peer", hide = true)]
    BridgePeer(super::bench_bridge::BridgePeerArgs),
    /// Internal: the peer process of `bench bus`.
    #[command(name = "bus-peer", hide = true)]
    BusPeer(super::bench_bus::PeerArgs),
}

pub fn run(b: BenchCommand) -> Result<ExitCode> {
    match b {
        BenchCommand::Bus(a) => super::bench_bus::run(a),
        BenchCommand::Cycle(a) => super::bench_cycle::run(a),
        BenchCommand::Qp(a) => super::bench_qp::run(a).map(|()| ExitCode::SUCCESS),
        BenchCommand::Ingress(a) => super::bench_ingress::run(a).map(|()| ExitCode::SUCCESS),
        BenchCommand::Pipeline(a) => super::bench_pipeline::run(a),
        BenchCommand::Record(a) => super::bench_record::run(a),
        BenchCommand::BusPeer(a) => super::bench_bus::peer(a),
        #[cfg(feature = "zenoh")]
        BenchCommand::Bridge(a) => super::bench_bridge::run(a),
        #[cfg(feature = "zenoh")]
        BenchCommand::BridgePeer(a) => super::bench_bridge::peer(a),
    }
}
