//! `core.counter`: publishes sequence-stamped blobs at its rate.

use ambit_runtime::{Actor, ActorError, Context, Ports};
use serde::Deserialize;

use super::blob_port::{BlobPub, write_pattern};

/// Config of `core.counter`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CounterConfig {
    /// Meaningful payload bytes per sample (8..=4096; the blob class is the smallest that fits).
    #[serde(default = "default_payload")]
    pub payload_bytes: usize,
    /// Samples per tick (a 50 Hz counter with burst 20 makes a 1000 msg/s stream).
    #[serde(default = "one")]
    pub burst: u32,
}

fn default_payload() -> usize {
    64
}
fn one() -> u32 {
    1
}

/// Publishes `burst` samples per tick on port `out`, each carrying the integrity
/// pattern of [`write_pattern`] keyed by its origin sequence number.
pub struct Counter {
    out: BlobPub,
    len: usize,
    burst: u32,
    origin: u64,
}

impl Actor for Counter {
    const KIND: &'static str = "core.counter";
    type Config = CounterConfig;

    fn new(c: CounterConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        if c.payload_bytes < 8 {
            return Err(ActorError::Config(format!(
                "payload_bytes = {} is below 8: the origin sequence needs 8 bytes",
                c.payload_bytes
            )));
        }
        if c.burst == 0 || c.burst > 10_000 {
            return Err(ActorError::Config(format!(
                "burst = {} must be in 1..=10000",
                c.burst
            )));
        }
        Ok(Self {
            out: BlobPub::new(ports, "out", c.payload_bytes)?,
            len: c.payload_bytes,
            burst: c.burst,
            origin: 0,
        })
    }

    fn tick(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        for _ in 0..self.burst {
            self.origin += 1;
            let origin = self.origin;
            self.out
                .publish(self.len, |buf| write_pattern(buf, origin))?;
        }
        Ok(())
    }
}
