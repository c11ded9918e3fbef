//! Opaque fixed-size payloads for counters, relays and bus benchmarks.

use crate::Header;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

macro_rules! blob {
    ($(#[$doc:meta])* $name:ident, $type_name:literal, $n:expr) => {
        $(#[$doc])*
        ///
        /// C layout: `struct { ambit_Header header; uint32_t len; uint32_t reserved; uint8_t data[N]; }`,
        /// align 8. JSON form: `{"header":{..},"len":n,"data":[first len bytes]}`.
        #[repr(C)]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
        #[type_name($type_name)]
        pub struct $name {
            /// Common header.
            pub header: Header,
            /// Number of meaningful bytes in `data` (at most `N`).
            pub len: u32,
            /// Explicit padding, always 0.
            pub reserved: u32,
            /// Payload bytes; only the first `len` are meaningful.
            pub data: [u8; $n],
        }

        impl $name {
            /// Capacity of `data`, bytes.
            pub const CAPACITY: usize = $n;
        }

        impl Default for $name {
            fn default() -> Self {
                Self { header: Header::default(), len: 0, reserved: 0, data: [0; $n] }
            }
        }

        crate::impl_message!($name, $type_name);

        impl Serialize for $name {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                let n = (self.len as usize).min($n);
                BlobRef { header: self.header, len: self.len, data: &self.data[..n] }.serialize(s)
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let o = BlobOwned::deserialize(d)?;
                if o.data.len() > $n {
                    return Err(serde::de::Error::custom(format!(
                        "{} holds at most {} bytes, got {}", $type_name, $n, o.data.len()
                    )));
                }
                let mut b = Self::default();
                b.header = o.header;
                b.len = o.data.len() as u32;
                b.data[..o.data.len()].copy_from_slice(&o.data);
                Ok(b)
            }
        }
    };
}

#[derive(Serialize)]
struct BlobRef<'a> {
    header: Header,
    len: u32,
    data: &'a [u8],
}

#[derive(Deserialize)]
struct BlobOwned {
    header: Header,
    data: Vec<u8>,
}

blob!(
    /// A 64-byte opaque payload (whole message 96 bytes).
    Blob64, "ambit::Blob64", 64
);
blob!(
    /// A 256-byte opaque payload (the context-throughput benchmark's size).
    Blob256, "ambit::Blob256", 256
);
blob!(
    /// A 1 KiB opaque payload.
    Blob1K, "ambit::Blob1K", 1024
);
blob!(
    /// A 4 KiB opaque payload.
    Blob4K, "ambit::Blob4K", 4096
);

/// Common access to the blob payloads, so generic actors can fill and read any size.
pub trait Blob: crate::Message {
    /// Capacity of the payload, bytes.
    const CAPACITY: usize;
    /// The meaningful bytes.
    fn bytes(&self) -> &[u8];
    /// Sets `len` and returns the whole data buffer to fill (only `..len` is meaningful).
    fn fill(&mut self, len: usize) -> &mut [u8];
}

macro_rules! impl_blob {
    ($($t:ty),*) => {$(
        impl Blob for $t {
            const CAPACITY: usize = <$t>::CAPACITY;
            fn bytes(&self) -> &[u8] {
                &self.data[..(self.len as usize).min(Self::CAPACITY)]
            }
            fn fill(&mut self, len: usize) -> &mut [u8] {
                let len = len.min(Self::CAPACITY);
                self.len = len as u32;
                &mut self.data[..len]
            }
        }
    )*};
}
impl_blob!(Blob64, Blob256, Blob1K, Blob4K);
