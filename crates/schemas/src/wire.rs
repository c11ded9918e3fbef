//! Byte views of messages for transports outside iceoryx2 (the Zenoh bridge): the C
//! layout bytes of a message, and a layout hash a receiver checks before it trusts them.
//!
//! This is one of the two places in Ambit allowed `unsafe` (with the runtime). It relies
//! on the [`Message`] contract: every message is `#[repr(C)]` plain old data made of
//! integers, floats and arrays/structs of them, with every padding byte an explicit
//! field (`reserved`), so a message has no uninitialised bytes and every bit pattern of
//! `size_of::<T>()` bytes is a valid value. Enums and `bool` are stored as raw `u32`
//! (e.g. `Joint::tracking`) for exactly this reason; `crates/schemas/tests/schemas/layout.rs` pins the
//! layouts.

use crate::Message;

/// Why bytes could not be read as a message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// The byte count is not the message's size.
    #[error(
        "{type_name} is {expected} bytes but {got} bytes arrived (hint: both sides must use the same schemas version)"
    )]
    Size {
        /// The expected type.
        type_name: &'static str,
        /// `size_of` the type, bytes.
        expected: usize,
        /// Bytes that arrived.
        got: usize,
    },
}

/// The C layout bytes of `msg` (`size_of::<T>()` bytes, no copy).
pub fn as_bytes<T: Message>(msg: &T) -> &[u8] {
    // SAFETY: `msg` is a valid reference, so `size_of::<T>()` bytes from it are readable
    // for the lifetime of the borrow, and `u8` has alignment 1. The Message contract
    // (module docs) guarantees T has no padding, so every one of those bytes is
    // initialised.
    unsafe {
        core::slice::from_raw_parts((msg as *const T).cast::<u8>(), core::mem::size_of::<T>())
    }
}

/// A message from its C layout bytes. `bytes` may have any alignment (they are copied
/// into an aligned value); its length must be `size_of::<T>()`.
pub fn from_bytes<T: Message>(bytes: &[u8]) -> Result<T, WireError> {
    let size = core::mem::size_of::<T>();
    if bytes.len() != size {
        return Err(WireError::Size {
            type_name: T::TYPE_NAME,
            expected: size,
            got: bytes.len(),
        });
    }
    let mut out = T::default();
    // SAFETY: the source has exactly `size` readable bytes (checked above); the
    // destination is a valid, aligned, exclusively borrowed T of `size` bytes; they do
    // not overlap (`bytes` is a shared borrow, `out` a fresh local). The Message contract
    // guarantees that any `size` bytes are a valid T (no enums, bools, references or
    // padding), so the result is a valid value.
    unsafe {
        core::ptr::copy_nonoverlapping(bytes.as_ptr(), (&mut out as *mut T).cast::<u8>(), size);
    }
    Ok(out)
}

/// FNV-1a 64 of a type's name, size and alignment: two sides agree on a message's
/// layout when their hashes agree.
pub const fn layout_hash<T: Message>() -> u64 {
    layout_hash_of(
        T::TYPE_NAME,
        core::mem::size_of::<T>(),
        core::mem::align_of::<T>(),
    )
}

/// [`layout_hash`] from its parts: FNV-1a 64 over the UTF-8 name, then size and
/// alignment as little-endian `u64`.
pub const fn layout_hash_of(name: &str, size: usize, align: usize) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h = OFFSET;
    let name = name.as_bytes();
    let mut i = 0;
    while i < name.len() {
        h = (h ^ name[i] as u64).wrapping_mul(PRIME);
        i += 1;
    }
    let tail = [(size as u64).to_le_bytes(), (align as u64).to_le_bytes()];
    let mut k = 0;
    while k < 2 {
        let mut j = 0;
        while j < 8 {
            h = (h ^ tail[k][j] as u64).wrapping_mul(PRIME);
            j += 1;
        }
        k += 1;
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Blob256, Skeleton, WalkCommand};

    #[test]
    fn fnv1a_matches_the_published_test_vectors() {
        // FNV-1a 64 of "" and "a" (from the FNV reference, isthe.com/chongo/tech/comp/fnv).
        // Hashing only a name is not exposed, so rebuild the loop's first part by hand:
        // with size and align both 0 the hash continues over 16 zero bytes.
        let mut h: u64 = 0xaf63_dc4c_8601_ec8c; // FNV-1a("a")
        for _ in 0..16 {
            h = h.wrapping_mul(0x0000_0100_0000_01b3); // xor with a zero byte is a no-op
        }
        assert_eq!(layout_hash_of("a", 0, 0), h);
    }

    #[test]
    fn hash_separates_name_size_and_align() {
        let base = layout_hash_of("ambit::X", 24, 8);
        assert_ne!(base, layout_hash_of("ambit::Y", 24, 8));
        assert_ne!(base, layout_hash_of("ambit::X", 32, 8));
        assert_ne!(base, layout_hash_of("ambit::X", 24, 4));
        assert_ne!(layout_hash::<Blob256>(), layout_hash::<Skeleton>());
    }

    #[test]
    fn bytes_round_trip_and_follow_the_c_layout() {
        let mut m = WalkCommand::default();
        m.header.seq = 0x0102_0304_0506_0708;
        m.vx = 0.25;
        let b = as_bytes(&m);
        assert_eq!(b.len(), core::mem::size_of::<WalkCommand>());
        // seq is the first u64 of the header, little-endian on x86-64 / aarch64.
        assert_eq!(&b[..8], &0x0102_0304_0506_0708u64.to_le_bytes());
        // An unaligned copy reads back the same value.
        let mut shifted = vec![0u8; b.len() + 1];
        shifted[1..].copy_from_slice(b);
        let back: WalkCommand = from_bytes(&shifted[1..]).unwrap();
        assert_eq!(back.header.seq, m.header.seq);
        assert_eq!(back.vx, 0.25);
    }

    #[test]
    fn wrong_size_is_refused_with_the_sizes() {
        let e = from_bytes::<WalkCommand>(&[0u8; 3]).unwrap_err();
        assert!(e.to_string().contains("3 bytes arrived"), "{e}");
    }
}
