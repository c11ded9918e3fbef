//! `core.checker`: verifies order, gaps and integrity of a stream and measures latency
//! from the header stamp.

use ambit_runtime::{Actor, ActorError, Context, Ports};
use hdrhistogram::Histogram;
use serde::Deserialize;

use super::blob_port::{BlobSub, check_pattern};

/// Config of `core.checker`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckerConfig {
    /// Payload class, bytes (must match the publisher's).
    #[serde(default = "default_payload")]
    pub payload_bytes: usize,
}

fn default_payload() -> usize {
    64
}

/// Counts samples, sequence gaps (lost), reorderings, corrupt payloads and
/// latency (`now - stamp_ns` at the checker's tick, ns). Results under its own name.
pub struct Checker {
    input: BlobSub,
    name: String,
    received: u64,
    lost: u64,
    out_of_order: u64,
    corrupt: u64,
    last_seq: u64,
    last_origin: u64,
    origin_gaps: u64,
    latency: Histogram<u64>,
}

impl Actor for Checker {
    const KIND: &'static str = "core.checker";
    type Config = CheckerConfig;

    fn new(c: CheckerConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            input: BlobSub::new(ports, "in", c.payload_bytes)?,
            name: String::new(),
            received: 0,
            lost: 0,
            out_of_order: 0,
            corrupt: 0,
            last_seq: 0,
            last_origin: 0,
            origin_gaps: 0,
            latency: ambit_runtime::metrics::ns_histogram(),
        })
    }

    fn start(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        self.name = ctx.name().to_string();
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let now = ctx.now_ns();
        self.input.drain(|h, bytes| {
            self.received += 1;
            if self.last_seq != 0 && h.seq <= self.last_seq {
                self.out_of_order += 1;
            } else if self.last_seq != 0 && h.seq > self.last_seq + 1 {
                self.lost += h.seq - self.last_seq - 1;
            }
            self.last_seq = self.last_seq.max(h.seq);
            match check_pattern(bytes) {
                Some(o) => {
                    if self.last_origin != 0 && o > self.last_origin + 1 {
                        self.origin_gaps += o - self.last_origin - 1;
                    }
                    self.last_origin = self.last_origin.max(o);
                }
                None => self.corrupt += 1,
            }
            let _ = self.latency.record(now.saturating_sub(h.stamp_ns).max(1));
        })?;
        Ok(())
    }

    fn results(&self) -> Option<serde_json::Value> {
        let q = ambit_runtime::metrics::Quantiles::of(&self.latency);
        Some(serde_json::json!({ self.name.clone(): {
            "received": self.received,
            "lost": self.lost,
            "lost_end_to_end": self.origin_gaps,
            "out_of_order": self.out_of_order,
            "corrupt": self.corrupt,
            "latency_ns": q,
        }}))
    }
}
