//! Subcommands of the `ambit` CLI, one module each.

pub mod learn;
