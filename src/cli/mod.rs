//! Sub-commands of the `ambit` binary, one module each (`experiment` with its parts in
//! `experiment/`).

pub mod bench;
pub mod bench_bus;
pub mod bench_cycle;
pub mod bench_naoqi;
pub mod bench_python;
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
pub mod top;
pub mod view;
