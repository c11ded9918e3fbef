//! Recording to MCAP: every published sample of a recorded topic is copied once into a
//! preallocated batch of its publisher port; full (or 100 ms old) batches go through a
//! lock-free queue (`crossbeam::ArrayQueue` of pointers) to a writer thread, which
//! serialises them as JSON into an MCAP file and returns the batch. An actor never
//! waits for the disk on the real clock: with every batch in use a sample is dropped
//! from the recording (counted), never from the bus.
//!
//! One channel per topic, JSON message encoding, a JSON Schema per Ambit type (so
//! Foxglove shows the fields), log and publish time from the header stamp. The writer
//! uses chunks, so a file cut short by a crash stays readable up to its last chunk.
//!
//! Here: the taps and the hub; `recorder/write.rs`: the MCAP sink and the writer thread;
//! `recorder/read.rs`: reading a recording back.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ambit_schemas::Message;
use crossbeam_queue::ArrayQueue;
use serde_json::Value;

mod read;
mod write;

pub use read::{ChannelInfo, RecordingInfo, read_recording};
pub use write::{RecordingWriter, Sink, json_schema};

/// Samples a port's recording queue holds before it drops.
pub const QUEUE_CAPACITY: usize = 4096;

/// Samples a tap collects before it hands them to the writer in one queue operation.
pub const BATCH: usize = 64;

/// A partly filled batch is handed over once its first sample is this old on the run's
/// clock (ns), so a slow topic reaches the file within about this time.
pub const BATCH_AGE_NS: u64 = 100_000_000;

/// `BATCH` preallocated samples, filled by a tap, written out by the writer.
struct Batch<T> {
    len: usize,
    first_ns: u64,
    items: Box<[T]>,
}

/// One port's recording buffers: `QUEUE_CAPACITY / BATCH` preallocated batches that
/// circulate between the tap (`free` -> filled -> `full`) and the writer (`full` ->
/// written -> `free`). A sample is copied once, from the published sample into the
/// tap's current batch (memory only this thread writes); the lock-free queues, whose
/// cache lines both threads touch, are used once per batch, not once per sample.
struct Slots<T> {
    free: ArrayQueue<Box<Batch<T>>>,
    full: ArrayQueue<Box<Batch<T>>>,
}

impl<T: Message> Slots<T> {
    fn new(batches: usize) -> Self {
        let free = ArrayQueue::new(batches);
        for _ in 0..batches {
            let _ = free.push(Box::new(Batch {
                len: 0,
                first_ns: 0,
                items: vec![T::default(); BATCH].into_boxed_slice(),
            }));
        }
        Self {
            free,
            full: ArrayQueue::new(batches),
        }
    }
}

/// The sending half a publisher port holds. Samples reach the writer a batch at a
/// time: when [`BATCH`] are collected, when the batch is [`BATCH_AGE_NS`] old at a
/// push, and when the tap is dropped (the port's actor ends, before the run's writer
/// stops). A process killed outright loses the batch in hand.
pub struct Tap<T: Message> {
    slots: Arc<Slots<T>>,
    current: Option<Box<Batch<T>>>,
    dropped: Arc<AtomicU64>,
    lossless: bool,
}

impl<T: Message> Tap<T> {
    /// Copies `msg`, published at `now_ns` on the run's clock, into the current batch.
    /// When every batch is in the writer's hands: on the real clock the sample is
    /// dropped from the recording (counted) so the actor never waits; on the sim clock
    /// (`lossless`) the tick waits for the writer, since simulated time does not pass
    /// meanwhile and a complete recording is what re-simulation needs.
    /// Allocation-free.
    #[inline]
    pub fn push(&mut self, msg: &T, now_ns: u64) {
        if self.current.is_none() {
            self.current = match self.slots.free.pop() {
                Some(b) => Some(b),
                None => self.wait_for_free(),
            };
        }
        let Some(batch) = self.current.as_mut() else {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            return;
        };
        if batch.len == 0 {
            batch.first_ns = now_ns;
        }
        batch.items[batch.len] = *msg;
        batch.len += 1;
        if batch.len == batch.items.len() || now_ns.saturating_sub(batch.first_ns) >= BATCH_AGE_NS {
            self.hand_over();
        }
    }

    /// Queues the current batch for the writer.
    fn hand_over(&mut self) {
        if let Some(b) = self.current.take() {
            let n = b.len as u64;
            // `full` holds as many entries as there are batches: this cannot fail.
            if self.slots.full.push(b).is_err() {
                self.dropped.fetch_add(n, Ordering::Relaxed);
            }
        }
    }

    /// The slow path: every batch is queued for the writer.
    #[cold]
    fn wait_for_free(&self) -> Option<Box<Batch<T>>> {
        if !self.lossless {
            return None;
        }
        loop {
            if let Some(b) = self.slots.free.pop() {
                return Some(b);
            }
            // The writer needs a few hundred microseconds per batch: sleep instead of
            // spinning, which would take CPU time from the writer and the actors.
            std::thread::sleep(Duration::from_micros(100));
        }
    }
}

impl<T: Message> Drop for Tap<T> {
    fn drop(&mut self) {
        self.hand_over();
    }
}

trait Drain: Send {
    fn drain(&mut self, sink: &mut Sink) -> Result<u64, String>;
}

struct TypedDrain<T: Message> {
    topic: String,
    slots: Arc<Slots<T>>,
    channel: Option<u16>,
    /// Serialisation buffer, reused across samples.
    json: Vec<u8>,
}

impl<T: Message> Drain for TypedDrain<T> {
    fn drain(&mut self, sink: &mut Sink) -> Result<u64, String> {
        let mut n = 0;
        while let Some(mut batch) = self.slots.full.pop() {
            let channel = match self.channel {
                Some(c) => c,
                None => {
                    let c = sink.channel(
                        &self.topic,
                        T::TYPE_NAME,
                        &serde_json::to_value(T::default()).unwrap_or(Value::Null),
                    )?;
                    self.channel = Some(c);
                    c
                }
            };
            let len = batch.len;
            batch.len = 0;
            let mut result = Ok(());
            for msg in &batch.items[..len] {
                self.json.clear();
                result = serde_json::to_writer(&mut self.json, msg)
                    .map_err(|e| e.to_string())
                    .and_then(|()| {
                        let h = msg.header();
                        sink.write(channel, h.seq, h.stamp_ns, &self.json)
                    });
                if result.is_err() {
                    break;
                }
                n += 1;
            }
            let _ = self.slots.free.push(batch);
            result?;
        }
        Ok(n)
    }
}

/// The recording of one process: taps registered at setup, drained by a writer thread.
pub struct RecordingHub {
    topics: Option<Vec<String>>,
    drains: Mutex<Vec<Box<dyn Drain>>>,
    dropped: Arc<AtomicU64>,
    lossless: std::sync::atomic::AtomicBool,
}

impl std::fmt::Debug for RecordingHub {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordingHub")
            .field("topics", &self.topics)
            .field("dropped", &self.dropped())
            .finish()
    }
}

impl RecordingHub {
    /// A hub recording `topics` (`None`: all).
    pub fn new(topics: Option<Vec<String>>) -> Arc<Self> {
        Arc::new(Self {
            topics,
            drains: Mutex::new(Vec::new()),
            dropped: Arc::new(AtomicU64::new(0)),
            lossless: std::sync::atomic::AtomicBool::new(false),
        })
    }

    /// A tap for a publisher of `topic`, if the topic is recorded. Called at setup only.
    pub fn tap<T: Message>(&self, topic: &str) -> Option<Tap<T>> {
        if self
            .topics
            .as_ref()
            .is_some_and(|t| !t.iter().any(|x| x == topic))
        {
            return None;
        }
        let slots = Arc::new(Slots::new(QUEUE_CAPACITY / BATCH));
        let drain = TypedDrain::<T> {
            topic: topic.to_string(),
            slots: slots.clone(),
            channel: None,
            json: Vec::with_capacity(4096),
        };
        self.drains.lock().ok()?.push(Box::new(drain));
        Some(Tap {
            slots,
            current: None,
            dropped: self.dropped.clone(),
            lossless: self.lossless.load(Ordering::Relaxed),
        })
    }

    /// Makes taps created from now on wait for the writer instead of dropping (sim clock).
    pub fn set_lossless(&self, lossless: bool) {
        self.lossless.store(lossless, Ordering::Relaxed);
    }

    /// Samples dropped from the recording so far.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ambit_schemas::Blob64;

    fn sample(seq: u64) -> Blob64 {
        let mut b = Blob64::default();
        b.header.seq = seq;
        b
    }

    #[test]
    fn a_tap_hands_over_full_batches_old_batches_and_its_last_batch_on_drop() {
        let hub = RecordingHub::new(None);
        let mut tap = hub.tap::<Blob64>("t").unwrap();
        let slots = tap.slots.clone();
        for seq in 1..=BATCH as u64 {
            assert_eq!(slots.full.len(), 0, "handed over before {seq} samples");
            tap.push(&sample(seq), 0);
        }
        assert_eq!(slots.full.len(), 1); // a full batch
        // Three samples, the last one BATCH_AGE_NS after the first: handed over at once.
        tap.push(&sample(65), 1_000);
        tap.push(&sample(66), 2_000);
        assert_eq!(slots.full.len(), 1);
        tap.push(&sample(67), 1_000 + BATCH_AGE_NS);
        assert_eq!(slots.full.len(), 2);
        tap.push(&sample(68), 1_000 + BATCH_AGE_NS);
        drop(tap);
        assert_eq!(slots.full.len(), 3); // the partial batch, at drop
        let seqs: Vec<Vec<u64>> = std::iter::from_fn(|| slots.full.pop())
            .map(|b| b.items[..b.len].iter().map(|m| m.header.seq).collect())
            .collect();
        assert_eq!(seqs[0], (1..=64).collect::<Vec<_>>());
        assert_eq!(seqs[1..], [vec![65, 66, 67], vec![68]]);
        assert_eq!(hub.dropped(), 0);
    }

    #[test]
    fn on_the_real_clock_a_tap_with_no_free_batch_drops_and_counts() {
        let hub = RecordingHub::new(None);
        let mut tap = hub.tap::<Blob64>("t").unwrap();
        let n = (QUEUE_CAPACITY + 10) as u64;
        for seq in 1..=n {
            tap.push(&sample(seq), 0);
        }
        // Nobody drains: every batch fills, then the rest is dropped, never waited for.
        assert_eq!(hub.dropped(), 10);
    }
}
