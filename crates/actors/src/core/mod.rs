//! Generic actor kinds for demos, tests and benchmarks.
//!
//! - [`counter`]: `core.counter`, a sequence-stamped blob source.
//! - [`relay`]: `core.relay`, forwards blobs hop by hop.
//! - [`checker`]: `core.checker`, verifies order, gaps, integrity and latency.
//! - [`blob_port`]: ports over any blob size, and the integrity pattern.

pub mod blob_port;
pub mod checker;
pub mod counter;
pub mod relay;

pub use checker::Checker;
pub use counter::Counter;
pub use relay::Relay;
