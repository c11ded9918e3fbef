//! The integration tests of ambit-fuzzy, one binary (one link step) for all.

mod engine;
mod fuzzylite;
mod oracles;
mod props;
