//! `core.relay`: forwards every sample from `in` to `out`, unchanged but re-stamped.

use ambit_runtime::{Actor, ActorError, Context, Ports};
use serde::Deserialize;

use super::blob_port::{BlobPub, BlobSub};

/// Config of `core.relay`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RelayConfig {
    /// Payload class of both ports, bytes (must match the upstream counter's).
    #[serde(default = "default_payload")]
    pub payload_bytes: usize,
}

fn default_payload() -> usize {
    64
}

/// Copies each received payload into a new sample on `out`. Each hop stamps its own
/// sequence numbers, so loss is detected per hop.
pub struct Relay {
    input: BlobSub,
    out: BlobPub,
}

impl Actor for Relay {
    const KIND: &'static str = "core.relay";
    type Config = RelayConfig;

    fn new(c: RelayConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            input: BlobSub::new(ports, "in", c.payload_bytes)?,
            out: BlobPub::new(ports, "out", c.payload_bytes)?,
        })
    }

    fn tick(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        let out = &mut self.out;
        let mut failed = None;
        self.input.drain(|_, bytes| {
            if let Err(e) = out.publish(bytes.len(), |buf| buf.copy_from_slice(bytes)) {
                failed = Some(e);
            }
        })?;
        failed.map_or(Ok(()), Err)
    }
}
