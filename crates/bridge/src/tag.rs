//! The attachment of every bridged sample: what type it is, its layout hash and which
//! bridge sent it, so a receiver can refuse what it cannot read and drop its own echo.

/// First bytes of every attachment (format version 1).
pub const MAGIC: [u8; 4] = *b"AMB1";

/// Fixed part of the attachment: magic, layout hash, origin, name length.
const FIXED: usize = 4 + 8 + 8 + 2;

/// The attachment of a bridged sample.
///
/// Wire form (little-endian): `"AMB1" | layout_hash: u64 | origin: u64 |
/// name_len: u16 | type name (UTF-8)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WireTag<'a> {
    /// The message's type name (`ambit::X`).
    pub type_name: &'a str,
    /// [`ambit_schemas::wire::layout_hash`] of the type on the sending side.
    pub layout: u64,
    /// Id of the sending bridge (its Zenoh session), never 0.
    pub origin: u64,
}

/// Why a receiver refused a sample (counted per topic; never a panic).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Refusal {
    /// No or malformed attachment: not sent by an Ambit bridge.
    #[error(
        "sample without a valid Ambit attachment ({0}); hint: only bridge.zenoh peers may publish on ambit/** keys"
    )]
    BadTag(&'static str),
    /// The sender's type is not the one this side bridges.
    #[error(
        "type mismatch: the sender publishes {got} but this side bridges {expected}; hint: both sides must bridge the topic with one type"
    )]
    Type {
        /// The sender's type name.
        got: String,
        /// This side's type name.
        expected: &'static str,
    },
    /// Same type name, different layout (another schemas version).
    #[error(
        "layout mismatch for {type_name}: sender hash {got:#018x}, here {expected:#018x}; hint: rebuild both sides from the same schemas version"
    )]
    Layout {
        /// The type name both sides use.
        type_name: &'static str,
        /// The sender's layout hash.
        got: u64,
        /// This side's layout hash.
        expected: u64,
    },
    /// The payload is not the type's size.
    #[error("{0}")]
    Size(String),
}

impl WireTag<'_> {
    /// Encodes the attachment.
    pub fn encode(&self) -> Vec<u8> {
        let name = self.type_name.as_bytes();
        let mut out = Vec::with_capacity(FIXED + name.len());
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&self.layout.to_le_bytes());
        out.extend_from_slice(&self.origin.to_le_bytes());
        out.extend_from_slice(&(name.len().min(u16::MAX as usize) as u16).to_le_bytes());
        out.extend_from_slice(&name[..name.len().min(u16::MAX as usize)]);
        out
    }

    /// Decodes an attachment.
    pub fn decode(bytes: &[u8]) -> Result<WireTag<'_>, Refusal> {
        if bytes.len() < FIXED {
            return Err(Refusal::BadTag("attachment too short"));
        }
        if bytes[..4] != MAGIC {
            return Err(Refusal::BadTag("wrong magic"));
        }
        let u64_at = |i: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[i..i + 8]);
            u64::from_le_bytes(b)
        };
        let len = u16::from_le_bytes([bytes[20], bytes[21]]) as usize;
        let name = bytes
            .get(FIXED..FIXED + len)
            .ok_or(Refusal::BadTag("type name truncated"))?;
        let type_name =
            core::str::from_utf8(name).map_err(|_| Refusal::BadTag("type name is not UTF-8"))?;
        Ok(WireTag {
            type_name,
            layout: u64_at(4),
            origin: u64_at(12),
        })
    }

    /// Checks that a sample with this tag is of the expected type and layout.
    pub fn admit(&self, expected: &'static str, expected_layout: u64) -> Result<(), Refusal> {
        if self.type_name != expected {
            return Err(Refusal::Type {
                got: self.type_name.to_string(),
                expected,
            });
        }
        if self.layout != expected_layout {
            return Err(Refusal::Layout {
                type_name: expected,
                got: self.layout,
                expected: expected_layout,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ambit_schemas::wire::layout_hash;
    use ambit_schemas::{Blob256, Message, Skeleton};

    #[test]
    fn round_trip_with_hand_laid_bytes() {
        let t = WireTag {
            type_name: "ab",
            layout: 0x1122,
            origin: 7,
        };
        let b = t.encode();
        let mut want = b"AMB1".to_vec();
        want.extend_from_slice(&[0x22, 0x11, 0, 0, 0, 0, 0, 0]);
        want.extend_from_slice(&[7, 0, 0, 0, 0, 0, 0, 0]);
        want.extend_from_slice(&[2, 0, b'a', b'b']);
        assert_eq!(b, want);
        assert_eq!(WireTag::decode(&b).unwrap(), t);
    }

    #[test]
    fn malformed_tags_are_refused() {
        assert!(matches!(WireTag::decode(b"AMB1"), Err(Refusal::BadTag(_))));
        let mut b = WireTag {
            type_name: "abc",
            layout: 1,
            origin: 1,
        }
        .encode();
        b[0] = b'X';
        assert_eq!(WireTag::decode(&b), Err(Refusal::BadTag("wrong magic")));
        let b = WireTag {
            type_name: "abc",
            layout: 1,
            origin: 1,
        }
        .encode();
        assert_eq!(
            WireTag::decode(&b[..b.len() - 1]),
            Err(Refusal::BadTag("type name truncated"))
        );
    }

    #[test]
    fn type_and_layout_mismatches_name_both_sides() {
        let t = WireTag {
            type_name: Blob256::TYPE_NAME,
            layout: layout_hash::<Blob256>(),
            origin: 1,
        };
        let e = t
            .admit(Skeleton::TYPE_NAME, layout_hash::<Skeleton>())
            .unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("ambit::Blob256") && msg.contains("ambit::Skeleton"),
            "{msg}"
        );
        let t = WireTag {
            type_name: Skeleton::TYPE_NAME,
            layout: 42,
            origin: 1,
        };
        assert!(matches!(
            t.admit(Skeleton::TYPE_NAME, layout_hash::<Skeleton>()),
            Err(Refusal::Layout { got: 42, .. })
        ));
        let ok = WireTag {
            type_name: Skeleton::TYPE_NAME,
            layout: layout_hash::<Skeleton>(),
            origin: 1,
        };
        assert_eq!(
            ok.admit(Skeleton::TYPE_NAME, layout_hash::<Skeleton>()),
            Ok(())
        );
    }
}
