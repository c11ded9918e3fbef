//! A bounded JSON-LD context document, for context that is not one of the typed
//! messages (see `schemas/context/ambit.jsonld` for the vocabulary).

use crate::Header;
use crate::validate::{Validate, ValidationError};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The IRI under which Ambit's JSON-LD `@context` is known; documents say
/// `"@context": AMBIT_CONTEXT_IRI`. The `.invalid` host never resolves: processors get
/// the context from [`AMBIT_JSONLD_CONTEXT`] (a document loader), not the network.
pub const AMBIT_CONTEXT_IRI: &str = "https://ambit.invalid/context/ambit.jsonld";

/// Ambit's JSON-LD context (`schemas/context/ambit.jsonld`): W3C SOSA/SSN terms
/// (`Observation`, `madeBySensor`, `observedProperty`, `hasResult`, `resultTime`, ...)
/// plus Ambit's own (`stampNs`, `frame`, `position`, ...).
pub const AMBIT_JSONLD_CONTEXT: &str = include_str!("../context/ambit.jsonld");

/// Capacity of a [`ContextEvent`]'s document, bytes.
pub const CONTEXT_CAPACITY: usize = 4096;

/// A UTF-8 JSON-LD document of at most 4096 bytes.
///
/// C layout (4128 bytes, align 8):
/// ```c
/// struct ambit_ContextEvent { ambit_Header header; uint32_t len; uint32_t reserved;
///                             uint8_t data[4096]; };
/// ```
/// Only `data[..len]` is meaningful (no terminating NUL); the rest is zero. The bytes may
/// come from another language, so read them with [`ContextEvent::document`], which
/// checks `len` and UTF-8. JSON form: `{"header":{..},"document":"<the JSON-LD text>"}`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("ambit::ContextEvent")]
pub struct ContextEvent {
    /// Common header.
    pub header: Header,
    /// Length of the document in `data`, bytes.
    pub len: u32,
    /// Explicit padding, always 0.
    pub reserved: u32,
    /// The document's UTF-8 bytes.
    pub data: [u8; CONTEXT_CAPACITY],
}

crate::impl_message!(ContextEvent, "ambit::ContextEvent");

impl Default for ContextEvent {
    fn default() -> Self {
        Self {
            header: Header::default(),
            len: 0,
            reserved: 0,
            data: [0; CONTEXT_CAPACITY],
        }
    }
}

impl ContextEvent {
    /// A message holding `doc`; `Err` if it exceeds [`CONTEXT_CAPACITY`] bytes.
    pub fn from_document(header: Header, doc: &str) -> Result<Self, ValidationError> {
        let mut m = Self {
            header,
            ..Self::default()
        };
        m.set_document(doc)?;
        Ok(m)
    }

    /// Replaces the document (zeroing the unused tail); `Err`, leaving `self`
    /// unchanged, if `doc` exceeds [`CONTEXT_CAPACITY`] bytes.
    pub fn set_document(&mut self, doc: &str) -> Result<(), ValidationError> {
        let n = doc.len();
        if n > CONTEXT_CAPACITY {
            return Err(ValidationError::OutOfRange {
                field: "document".into(),
                value: n as f64,
                min: 0.0,
                max: CONTEXT_CAPACITY as f64,
                unit: "bytes (shorten the document or send typed messages)",
            });
        }
        self.data[..n].copy_from_slice(doc.as_bytes());
        self.data[n..].fill(0);
        self.len = n as u32;
        Ok(())
    }

    /// The document, after checking `len` and UTF-8.
    pub fn document(&self) -> Result<&str, ValidationError> {
        let n = self.len as usize;
        if n > CONTEXT_CAPACITY {
            return Err(ValidationError::OutOfRange {
                field: "len".into(),
                value: n as f64,
                min: 0.0,
                max: CONTEXT_CAPACITY as f64,
                unit: "bytes",
            });
        }
        core::str::from_utf8(&self.data[..n]).map_err(|e| ValidationError::Invalid {
            field: format!("data[{}]", e.valid_up_to()),
            reason: "document is not valid UTF-8 (encode the text as UTF-8)".into(),
        })
    }
}

impl Validate for ContextEvent {
    /// Checks length, UTF-8, and that the document is one JSON object.
    fn validate(&self) -> Result<(), ValidationError> {
        let doc = self.document()?;
        if !doc.trim_start().starts_with('{') {
            return Err(ValidationError::Invalid {
                field: "document".into(),
                reason: "a JSON-LD document is a JSON object: it starts with '{'".into(),
            });
        }
        serde_json::from_str::<serde::de::IgnoredAny>(doc).map_err(|e| {
            ValidationError::Invalid {
                field: format!("document:{}:{}", e.line(), e.column()),
                reason: format!("not JSON: {e}"),
            }
        })?;
        Ok(())
    }
}

#[derive(Serialize)]
struct Ref<'a> {
    header: Header,
    document: &'a str,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Owned {
    header: Header,
    document: String,
}

impl Serialize for ContextEvent {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let document = self.document().map_err(serde::ser::Error::custom)?;
        Ref {
            header: self.header,
            document,
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for ContextEvent {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let o = Owned::deserialize(d)?;
        ContextEvent::from_document(o.header, &o.document).map_err(D::Error::custom)
    }
}
