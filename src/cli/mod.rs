//! Subcommands of the `ambit` binary, one module each.
pub mod fis;
