//! Subcommands of the `ambit` CLI, one module each.

pub mod bench_qp;
