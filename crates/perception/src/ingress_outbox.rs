//! A WebSocket subscriber's outbox (see [`Outbox`]).

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Bytes each slot is made with: a `map/human` or `map/robot` sample's JSON fits, so
/// the bus side's copy into a slot never allocates (a longer one grows its slot once).
pub(super) const SLOT_BYTES: usize = 4096;

/// Messages an outbox holds before the oldest is dropped.
pub(super) const SLOTS: usize = 64;

/// What one subscriber has yet to be sent: a ring of JSON texts, written by the bus side
/// and read by the client's thread.
///
/// The bus side only ever `try_lock`s it and copies into a slot's own buffer, so a
/// tick never waits on a client thread (a client preempted while it holds the lock
/// costs that one message, counted) and never allocates: the slots are made by the
/// client thread when it subscribes, and the client takes a message by swapping its own
/// spare buffer into the slot, so every buffer keeps its capacity. The
/// `ArrayQueue<String>` this replaces took a `String` per message and per subscriber
/// from the tick, and its push could spin on a slot a preempted client thread was
/// halfway through reading.
pub(super) struct Outbox {
    ring: Mutex<Ring>,
    /// Messages dropped: the oldest when the ring was full, or the new one when a
    /// client thread held the ring that instant.
    dropped: AtomicU64,
}

struct Ring {
    slots: Vec<String>,
    /// Index of the oldest message.
    head: usize,
    /// Messages held.
    len: usize,
}

impl Outbox {
    /// An empty outbox of `slots` buffers of `bytes` each.
    pub(super) fn new(slots: usize, bytes: usize) -> Self {
        let slots = slots.max(1);
        Self {
            ring: Mutex::new(Ring {
                slots: (0..slots).map(|_| String::with_capacity(bytes)).collect(),
                head: 0,
                len: 0,
            }),
            dropped: AtomicU64::new(0),
        }
    }

    /// The bus side: appends a copy of `json`, dropping the oldest message if the ring
    /// is full; never waits (dropped and counted if a client thread holds the ring).
    pub(super) fn offer(&self, json: &str) {
        let Ok(mut r) = self.ring.try_lock() else {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            return;
        };
        let n = r.slots.len();
        if r.len == n {
            r.head = (r.head + 1) % n;
            r.len -= 1;
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
        let at = (r.head + r.len) % n;
        let slot = &mut r.slots[at];
        slot.clear();
        slot.push_str(json);
        r.len += 1;
    }

    /// The client thread: moves the oldest message into `into` (its previous content is
    /// given to the ring as a spare buffer); `false` when there is none.
    pub(super) fn take(&self, into: &mut String) -> bool {
        let mut r = self.ring.lock().unwrap_or_else(|p| p.into_inner());
        if r.len == 0 {
            return false;
        }
        let head = r.head;
        std::mem::swap(&mut r.slots[head], into);
        r.head = (head + 1) % r.slots.len();
        r.len -= 1;
        true
    }

    /// Messages dropped so far.
    pub(super) fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_come_out_in_order_and_a_full_ring_drops_the_oldest() {
        let o = Outbox::new(3, 16);
        for m in ["a", "b", "c", "d"] {
            o.offer(m);
        }
        assert_eq!(o.dropped(), 1);
        let mut s = String::with_capacity(16);
        let mut got = Vec::new();
        while o.take(&mut s) {
            got.push(s.clone());
        }
        assert_eq!(got, ["b", "c", "d"]);
        o.offer("e");
        assert!(o.take(&mut s));
        assert_eq!(s, "e");
        assert!(!o.take(&mut s));
    }

    #[test]
    fn a_ring_held_by_the_client_drops_the_new_message_instead_of_waiting() {
        let o = Outbox::new(4, 16);
        let held = o.ring.lock().unwrap();
        o.offer("x");
        drop(held);
        assert_eq!(o.dropped(), 1);
        assert!(!o.take(&mut String::new()));
    }

    #[test]
    fn buffers_keep_their_capacity_as_they_go_round() {
        let o = Outbox::new(2, 64);
        let mut spare = String::with_capacity(64);
        for i in 0..10 {
            o.offer(&format!("message {i}"));
            assert!(o.take(&mut spare));
            assert_eq!(spare, format!("message {i}"));
        }
        let r = o.ring.lock().unwrap();
        assert!(r.slots.iter().all(|s| s.capacity() >= 64));
    }
}
