//! Sub-commands of the `ambit` binary, one file each.

pub mod bench;
#[cfg(feature = "zenoh")]
pub mod bench_bridge;
pub mod bench_bus;
pub mod bench_cycle;
pub mod bench_ingress;
pub mod bench_pipeline;
pub mod bench_qp;
pub mod bench_record;
pub mod experiment;
pub mod experiment_summary;
pub mod fis;
pub mod graph;
pub mod inspect;
pub mod learn;
pub mod learn_come_to_me;
pub mod mcap;
pub mod plot;
pub mod progress;
pub mod replay;
pub mod run;
pub mod soak;
pub mod soak_faults;
pub mod soak_producer;
pub mod top;
