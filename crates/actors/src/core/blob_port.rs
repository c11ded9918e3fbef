//! Ports over the opaque blob payloads, sized from a config's `payload_bytes`.

use ambit_runtime::{ActorError, Ports, Pub, Sub};
use ambit_schemas::{Blob, Blob1K, Blob4K, Blob64, Blob256};

/// The blob sizes the bus carries, bytes.
pub const SIZES: [usize; 4] = [64, 256, 1024, 4096];

fn size_class(payload_bytes: usize) -> Result<usize, ActorError> {
    SIZES
        .iter()
        .copied()
        .find(|&s| payload_bytes <= s)
        .ok_or_else(|| {
            ActorError::Config(format!(
                "payload_bytes = {payload_bytes} exceeds the largest blob (4096): use 1..=4096"
            ))
        })
}

/// A publisher of the smallest blob type that holds `payload_bytes`.
pub enum BlobPub {
    /// 64-byte class.
    B64(Pub<Blob64>),
    /// 256-byte class.
    B256(Pub<Blob256>),
    /// 1 KiB class.
    B1K(Pub<Blob1K>),
    /// 4 KiB class.
    B4K(Pub<Blob4K>),
}

/// A subscriber of the blob type for `payload_bytes`.
pub enum BlobSub {
    /// 64-byte class.
    B64(Sub<Blob64>),
    /// 256-byte class.
    B256(Sub<Blob256>),
    /// 1 KiB class.
    B1K(Sub<Blob1K>),
    /// 4 KiB class.
    B4K(Sub<Blob4K>),
}

impl BlobPub {
    /// Declares publisher `port` for `payload_bytes`.
    pub fn new(ports: &mut Ports, port: &str, payload_bytes: usize) -> Result<Self, ActorError> {
        Ok(match size_class(payload_bytes)? {
            64 => Self::B64(ports.publish(port)?),
            256 => Self::B256(ports.publish(port)?),
            1024 => Self::B1K(ports.publish(port)?),
            _ => Self::B4K(ports.publish(port)?),
        })
    }

    /// Publishes `len` bytes written by `fill` in place.
    pub fn publish(&mut self, len: usize, fill: impl FnOnce(&mut [u8])) -> Result<(), ActorError> {
        fn go<B: Blob>(
            p: &mut Pub<B>,
            len: usize,
            fill: impl FnOnce(&mut [u8]),
        ) -> Result<(), ActorError> {
            p.publish_with(|m| fill(m.fill(len)))
        }
        match self {
            Self::B64(p) => go(p, len, fill),
            Self::B256(p) => go(p, len, fill),
            Self::B1K(p) => go(p, len, fill),
            Self::B4K(p) => go(p, len, fill),
        }
    }
}

impl BlobSub {
    /// Declares subscriber `port` for `payload_bytes`.
    pub fn new(ports: &mut Ports, port: &str, payload_bytes: usize) -> Result<Self, ActorError> {
        Ok(match size_class(payload_bytes)? {
            64 => Self::B64(ports.subscribe(port)?),
            256 => Self::B256(ports.subscribe(port)?),
            1024 => Self::B1K(ports.subscribe(port)?),
            _ => Self::B4K(ports.subscribe(port)?),
        })
    }

    /// Calls `f(header, bytes)` for every sample that arrived, oldest first.
    pub fn drain(
        &mut self,
        mut f: impl FnMut(&ambit_schemas::Header, &[u8]),
    ) -> Result<usize, ActorError> {
        fn go<B: Blob>(
            s: &mut Sub<B>,
            f: &mut impl FnMut(&ambit_schemas::Header, &[u8]),
        ) -> Result<usize, ActorError> {
            s.drain(|m| f(m.header(), m.bytes()))
        }
        match self {
            Self::B64(s) => go(s, &mut f),
            Self::B256(s) => go(s, &mut f),
            Self::B1K(s) => go(s, &mut f),
            Self::B4K(s) => go(s, &mut f),
        }
    }
}

/// Writes the test pattern: bytes 0..8 the origin sequence number (little endian),
/// then byte i = (origin + i) mod 256, so a reader can verify integrity after relays.
pub fn write_pattern(buf: &mut [u8], origin: u64) {
    let n = buf.len().min(8);
    buf[..n].copy_from_slice(&origin.to_le_bytes()[..n]);
    for (i, b) in buf.iter_mut().enumerate().skip(8) {
        *b = (origin as usize).wrapping_add(i) as u8;
    }
}

/// Checks the pattern of [`write_pattern`]; returns the origin sequence if intact.
pub fn check_pattern(buf: &[u8]) -> Option<u64> {
    if buf.len() < 8 {
        return None;
    }
    let origin = u64::from_le_bytes(buf[..8].try_into().ok()?);
    buf.iter()
        .enumerate()
        .skip(8)
        .all(|(i, b)| *b == (origin as usize).wrapping_add(i) as u8)
        .then_some(origin)
}
