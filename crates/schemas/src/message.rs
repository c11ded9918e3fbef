//! The contract every bus payload satisfies.

use crate::Header;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// A typed, fixed-size, `#[repr(C)]` message that travels on the bus.
///
/// Implementors lead with a [`Header`], derive `ZeroCopySend` with
/// `#[type_name("ambit::X")]` (the same string as [`Message::TYPE_NAME`]), and have a
/// JSON form through serde. `Default` is the all-zero message.
///
/// Implementors are plain old data: only integers, floats and arrays/structs of them,
/// every padding byte an explicit field, so any bit pattern is a valid value
/// ([`crate::wire`] relies on this to send a message's bytes beyond the bus).
pub trait Message:
    ZeroCopySend + Copy + Default + core::fmt::Debug + Serialize + DeserializeOwned + Send + 'static
{
    /// The stable cross-language type name, identical to the `#[type_name]` attribute.
    const TYPE_NAME: &'static str;
    /// The type name iceoryx2 registers for this type (from `#[type_name]`); equal to
    /// [`Message::TYPE_NAME`] for every Ambit type (a test pins it).
    fn registered_type_name() -> &'static str {
        // SAFETY: `type_name` is `unsafe` only for implementors, who promise that the name
        // identifies one memory layout; calling it has no preconditions.
        unsafe { <Self as ZeroCopySend>::type_name() }
    }
    /// The header.
    fn header(&self) -> &Header;
    /// The header, mutable (the bus stamps `seq` and `stamp_ns` on publish).
    fn header_mut(&mut self) -> &mut Header;
}

/// Implements [`Message`] for a struct whose first field is `header: Header`.
#[macro_export]
macro_rules! impl_message {
    ($ty:ty, $name:literal) => {
        impl $crate::Message for $ty {
            const TYPE_NAME: &'static str = $name;
            fn header(&self) -> &$crate::Header {
                &self.header
            }
            fn header_mut(&mut self) -> &mut $crate::Header {
                &mut self.header
            }
        }
    };
}
