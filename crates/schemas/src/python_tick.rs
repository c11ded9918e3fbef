//! The tick protocol between the scheduler and a Python actor's process (`kind =
//! "python"`): the scheduler publishes a [`TickRelease`] and waits for the matching
//! [`TickDone`]. Both travel on the actor's own services
//! `ambit/<domain>/_python/<actor>/{release,done}`.

use crate::Header;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Capacity of a [`TickDone`]'s text (a traceback or the results' JSON), bytes.
pub const TICK_TEXT_CAPACITY: usize = 16384;

/// The scheduler releases one tick of a Python actor, or asks it to stop.
///
/// C layout (48 bytes, align 8):
/// ```c
/// struct ambit_TickRelease { ambit_Header header; uint64_t tick; uint64_t now_ns;
///                            uint32_t command; uint32_t safe_mode; };
/// ```
/// `tick` the tick index from 0; `now_ns` the run's clock at the release, ns; `command`
/// [`TickRelease::TICK`] or [`TickRelease::STOP`]; `safe_mode` 1 when the run is in
/// safe mode.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::TickRelease")]
pub struct TickRelease {
    /// Common header.
    pub header: Header,
    /// Tick index, from 0.
    pub tick: u64,
    /// The run's clock at this release, ns (monotonic or simulated).
    pub now_ns: u64,
    /// [`TickRelease::TICK`] or [`TickRelease::STOP`].
    pub command: u32,
    /// 1 when the run is in safe mode, else 0.
    pub safe_mode: u32,
}

crate::impl_message!(TickRelease, "ambit::TickRelease");

impl TickRelease {
    /// `command`: run one `tick`.
    pub const TICK: u32 = 0;
    /// `command`: call `stop`, report `results()` and exit.
    pub const STOP: u32 = 1;
}

/// A Python actor's answer to a [`TickRelease`] (or its report that it is ready).
///
/// C layout (16432 bytes, align 8):
/// ```c
/// struct ambit_TickDone { ambit_Header header; uint64_t tick; uint32_t status;
///                         uint32_t flags; uint32_t len; uint32_t reserved;
///                         uint8_t text[16384]; };
/// ```
/// `tick` echoes the release; `status` one of the `TickDone::*` statuses; `flags` bits
/// [`TickDone::FLAG_STOP_RUN`], [`TickDone::FLAG_SAFE_MODE`]; `text[..len]` UTF-8: the
/// Python traceback ([`TickDone::ERROR`]) or the JSON of `results()`
/// ([`TickDone::STOPPED`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::TickDone")]
pub struct TickDone {
    /// Common header.
    pub header: Header,
    /// The released tick this answers (`u64::MAX` for [`TickDone::READY`]).
    pub tick: u64,
    /// What happened.
    pub status: u32,
    /// Requests to the run, bits.
    pub flags: u32,
    /// Length of the text in `text`, bytes.
    pub len: u32,
    /// Explicit padding, always 0.
    pub reserved: u32,
    /// UTF-8 text (traceback or results JSON); the rest is zero.
    #[serde(with = "crate::serde_array")]
    pub text: [u8; TICK_TEXT_CAPACITY],
}

crate::impl_message!(TickDone, "ambit::TickDone");

impl Default for TickDone {
    fn default() -> Self {
        Self {
            header: Header::default(),
            tick: 0,
            status: 0,
            flags: 0,
            len: 0,
            reserved: 0,
            text: [0; TICK_TEXT_CAPACITY],
        }
    }
}

impl TickDone {
    /// `status`: the tick ran.
    pub const OK: u32 = 0;
    /// `status`: the tick (or `__init__`/`start`) raised; `text` holds the traceback.
    pub const ERROR: u32 = 1;
    /// `status`: the actor is built and started and waits for its first release.
    pub const READY: u32 = 2;
    /// `status`: `stop` ran; `text` holds the JSON of `results()` (or is empty).
    pub const STOPPED: u32 = 3;
    /// `flags`: the actor asked to end the run (`ctx.request_stop()`).
    pub const FLAG_STOP_RUN: u32 = 1;
    /// `flags`: the actor put the run in safe mode (`ctx.enter_safe_mode()`).
    pub const FLAG_SAFE_MODE: u32 = 2;

    /// The text, or `None` when `len` exceeds the capacity or the bytes are not UTF-8
    /// (the other side is another language: never trusted blindly).
    pub fn text(&self) -> Option<&str> {
        let n = self.len as usize;
        self.text
            .get(..n)
            .and_then(|b| core::str::from_utf8(b).ok())
    }
}
