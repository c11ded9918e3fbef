//! Live run metrics that every scheduler thread publishes once a second on
//! `ambit/<domain>/_metrics/<process>` (read by `ambit top`).

use crate::Header;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Longest actor, topic or process name carried, bytes (NUL-padded UTF-8; longer names
/// are cut at a character boundary).
pub const METRICS_NAME: usize = 48;
/// Most actors one [`RunMetrics`] carries.
pub const METRICS_ACTORS: usize = 32;
/// Most topics one [`RunMetrics`] carries.
pub const METRICS_TOPICS: usize = 32;

/// Writes `s` NUL-padded into `out`, cut at a character boundary to fit.
pub fn set_name(out: &mut [u8; METRICS_NAME], s: &str) {
    let mut n = s.len().min(METRICS_NAME);
    while !s.is_char_boundary(n) {
        n -= 1;
    }
    out[..n].copy_from_slice(&s.as_bytes()[..n]);
    out[n..].fill(0);
}

/// The name in a NUL-padded buffer (invalid UTF-8 yields the valid prefix).
pub fn name_of(b: &[u8; METRICS_NAME]) -> &str {
    let n = b.iter().position(|&c| c == 0).unwrap_or(METRICS_NAME);
    match core::str::from_utf8(&b[..n]) {
        Ok(s) => s,
        Err(e) => core::str::from_utf8(&b[..e.valid_up_to()]).unwrap_or(""),
    }
}

/// One actor's statistics since its run started.
///
/// C layout (104 bytes, align 8):
/// ```c
/// struct ambit_ActorMetrics { uint8_t name[48]; uint64_t ticks; uint64_t deadline_misses;
///     uint64_t tick_p50_ns; uint64_t tick_p99_ns; uint64_t jitter_p50_ns; uint64_t jitter_p99_ns;
///     uint64_t restarts; };
/// ```
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::ActorMetrics")]
pub struct ActorMetrics {
    /// Actor name, NUL-padded.
    #[serde(with = "crate::serde_array")]
    pub name: [u8; METRICS_NAME],
    /// Ticks run.
    pub ticks: u64,
    /// Deadline misses (skipped or overrun ticks).
    pub deadline_misses: u64,
    /// Median tick duration, ns.
    pub tick_p50_ns: u64,
    /// 99th percentile tick duration, ns.
    pub tick_p99_ns: u64,
    /// Median start jitter (start minus release), ns.
    pub jitter_p50_ns: u64,
    /// 99th percentile start jitter, ns.
    pub jitter_p99_ns: u64,
    /// Times the actor was rebuilt by its restart policy.
    pub restarts: u64,
}

impl Default for ActorMetrics {
    fn default() -> Self {
        Self {
            name: [0; METRICS_NAME],
            ticks: 0,
            deadline_misses: 0,
            tick_p50_ns: 0,
            tick_p99_ns: 0,
            jitter_p50_ns: 0,
            jitter_p99_ns: 0,
            restarts: 0,
        }
    }
}

/// One topic's counters in one scheduler thread since the run started.
///
/// C layout (72 bytes, align 8):
/// ```c
/// struct ambit_TopicMetrics { uint8_t name[48]; uint64_t published; uint64_t received; uint64_t lost; };
/// ```
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::TopicMetrics")]
pub struct TopicMetrics {
    /// Topic name, NUL-padded.
    #[serde(with = "crate::serde_array")]
    pub name: [u8; METRICS_NAME],
    /// Samples published by this thread's ports.
    pub published: u64,
    /// Samples received by this thread's ports.
    pub received: u64,
    /// Samples detected lost (header sequence gaps) by this thread's subscribers.
    pub lost: u64,
}

impl Default for TopicMetrics {
    fn default() -> Self {
        Self {
            name: [0; METRICS_NAME],
            published: 0,
            received: 0,
            lost: 0,
        }
    }
}

/// A scheduler thread's live metrics (cumulative since its start), published once a second.
///
/// C layout (5720 bytes, align 8):
/// ```c
/// struct ambit_RunMetrics { ambit_Header header; uint8_t process[48]; uint32_t actor_count;
///     uint32_t topic_count; uint64_t uptime_ns; ambit_ActorMetrics actors[32];
///     ambit_TopicMetrics topics[32]; };
/// ```
/// Only the first `actor_count` actors and `topic_count` topics are meaningful.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::RunMetrics")]
pub struct RunMetrics {
    /// Common header (`stamp_ns` is the run's clock when published).
    pub header: Header,
    /// Process (and thread) name, NUL-padded.
    #[serde(with = "crate::serde_array")]
    pub process: [u8; METRICS_NAME],
    /// Meaningful entries of `actors`.
    pub actor_count: u32,
    /// Meaningful entries of `topics`.
    pub topic_count: u32,
    /// Wall time since the thread's scheduler started, ns.
    pub uptime_ns: u64,
    /// Per-actor statistics.
    pub actors: [ActorMetrics; METRICS_ACTORS],
    /// Per-topic counters.
    pub topics: [TopicMetrics; METRICS_TOPICS],
}

impl Default for RunMetrics {
    fn default() -> Self {
        Self {
            header: Header::default(),
            process: [0; METRICS_NAME],
            actor_count: 0,
            topic_count: 0,
            uptime_ns: 0,
            actors: [ActorMetrics::default(); METRICS_ACTORS],
            topics: [TopicMetrics::default(); METRICS_TOPICS],
        }
    }
}

crate::impl_message!(RunMetrics, "ambit::RunMetrics");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_cut_at_char_boundaries() {
        let mut b = [0u8; METRICS_NAME];
        set_name(&mut b, "relay1");
        assert_eq!(name_of(&b), "relay1");
        let long = "é".repeat(30); // 60 bytes: cut to 24 characters = 48 bytes
        set_name(&mut b, &long);
        assert_eq!(name_of(&b), "é".repeat(24));
        set_name(&mut b, &"x".repeat(47));
        set_name(&mut b, "ab");
        assert_eq!(name_of(&b), "ab"); // the old tail is cleared
    }
}
