//! The integration tests of ambit-walk, one binary (one link step) for all.

mod engine;
mod limits;
mod preview;
