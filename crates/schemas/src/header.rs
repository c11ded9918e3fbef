//! The header that leads every Ambit message.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Leads every message on the bus.
///
/// C layout (24 bytes, align 8):
/// ```c
/// struct ambit_Header { uint64_t seq; uint64_t stamp_ns; uint32_t frame; uint32_t reserved; };
/// ```
/// `seq` is per publisher and starts at 1 (0 means "never published"), so a subscriber
/// detects lost samples from gaps. `stamp_ns` is the publishing actor's clock (monotonic
/// or simulated) in ns. `frame` is a [`Frame`] id.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::Header")]
pub struct Header {
    /// Sequence number, per publisher, starting at 1.
    pub seq: u64,
    /// Time stamp of the sample, ns on the run's clock.
    pub stamp_ns: u64,
    /// Coordinate frame the payload is expressed in (see [`Frame`]).
    pub frame: u32,
    /// Explicit padding so that C, Python and Rust agree byte for byte; always 0.
    #[serde(skip)]
    pub reserved: u32,
}

/// Coordinate frames a message may be expressed in (the `frame` field of [`Header`]).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Frame {
    /// No spatial meaning (counters, telemetry).
    None = 0,
    /// The shared map frame that fusion maintains (x forward, y left, z up, m).
    Map = 1,
    /// The external Kinect's camera frame (Kinect convention: x left, y up, z forward, m).
    Kinect = 2,
    /// The robot's torso frame (NAO convention: x forward, y left, z up, m).
    Robot = 3,
    /// The robot's odometry frame (fixed at start, drifts).
    Odom = 4,
    /// The robot's head camera frame.
    HeadCamera = 5,
}

impl Frame {
    /// The frame for a raw header value, `None` if the value is unknown.
    pub fn from_u32(v: u32) -> Option<Self> {
        Some(match v {
            0 => Frame::None,
            1 => Frame::Map,
            2 => Frame::Kinect,
            3 => Frame::Robot,
            4 => Frame::Odom,
            5 => Frame::HeadCamera,
            _ => return None,
        })
    }
}
