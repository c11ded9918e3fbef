//! # ambit-schemas
//!
//! Every message that travels on Ambit's bus. Each type is `#[repr(C)]`, fixed-size,
//! `ZeroCopySend` with a stable `#[type_name("ambit::X")]` (so Python, C and C++ iceoryx2
//! clients can read it), leads with a [`Header`], and has a JSON form through serde.
//!
//! Where things are:
//! - [`header`]: [`Header`] (seq, stamp, frame) and [`Frame`] ids.
//! - [`message`]: the [`Message`] trait the bus is generic over.
//! - [`blob`]: opaque fixed-size payloads for counters and benchmarks.
//! - [`registry`]: type name -> JSON decoder, for `ambit echo` and recorders.

pub mod blob;
pub mod header;
pub mod message;
pub mod registry;

pub use blob::{Blob, Blob1K, Blob4K, Blob64, Blob256};
pub use header::{Frame, Header};
pub use message::Message;
