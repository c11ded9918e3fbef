//! The queue from the ingress's client threads to its bus side (see [`Queue`]).

use super::body_frame::BodyFrame;
use super::ingress::Ingested;
use super::ingress_ack::Receipt;
use std::collections::VecDeque;
use std::sync::Mutex;

/// The queue from the client threads to the bus side. Client threads lock it to push;
/// the bus side only ever `try_lock`s it, so a client thread preempted while it holds
/// the lock costs the bus side one tick's delay, never a wait: the lock-free
/// `ArrayQueue` this replaces made a popper spin until a preempted pusher finished
/// writing its claimed slot, which a SCHED_FIFO scheduler thread on the pusher's CPU
/// could hold off for milliseconds (a priority inversion: deadline misses under load).
pub(super) struct Queue {
    pub(super) items: Mutex<VecDeque<(Ingested, Receipt)>>,
    pub(super) capacity: usize,
}

impl Queue {
    /// A queue of `capacity` messages, its memory written once now (about 5.5 KiB a
    /// message) so that the process's resident size is whole from the start instead of
    /// growing while the ring is first gone round.
    pub(super) fn new(capacity: usize) -> Self {
        let mut items = VecDeque::with_capacity(capacity);
        items.resize(
            capacity,
            (Ingested::Bodies(BodyFrame::default()), Receipt::NONE),
        );
        items.clear();
        Self {
            items: Mutex::new(items),
            capacity,
        }
    }

    /// Appends `m` unless the queue is full (then hands it back).
    #[allow(clippy::result_large_err)] // the message back, inline: no allocation per frame
    pub(super) fn push(&self, m: (Ingested, Receipt)) -> Result<(), (Ingested, Receipt)> {
        let mut q = self.items.lock().unwrap_or_else(|p| p.into_inner());
        if q.len() >= self.capacity {
            return Err(m);
        }
        q.push_back(m);
        Ok(())
    }

    /// The next message, `Err(())` if a client thread holds the queue right now.
    pub(super) fn try_pop(&self) -> Result<Option<(Ingested, Receipt)>, ()> {
        match self.items.try_lock() {
            Ok(mut q) => Ok(q.pop_front()),
            Err(std::sync::TryLockError::Poisoned(p)) => Ok(p.into_inner().pop_front()),
            Err(std::sync::TryLockError::WouldBlock) => Err(()),
        }
    }
}
