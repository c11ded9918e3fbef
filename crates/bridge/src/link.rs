//! The byte level of the bridge: one Zenoh session, publishers that send C layout bytes
//! with a [`WireTag`], and subscribers that hand admitted samples from Zenoh's threads
//! to the tick through lock-free queues.

use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use crossbeam_queue::ArrayQueue;
use zenoh::Wait;
use zenoh::qos::CongestionControl;
use zenoh::sample::{Locality, Sample};

use super::BridgeError;
use super::config::BridgeConfig;
use super::tag::{Refusal, WireTag};

fn zerr(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> BridgeError {
    let what = what.into();
    move |e| BridgeError::Zenoh {
        what,
        reason: e.to_string(),
    }
}

/// One Zenoh session (its own threads) and the id it stamps on what it sends.
pub struct ZenohLink {
    session: zenoh::Session,
    origin: u64,
}

impl ZenohLink {
    /// Opens a session for `config` (peer mode returns at once and keeps connecting in
    /// the background; client mode fails if the router does not answer).
    pub fn open(config: &BridgeConfig) -> Result<Self, BridgeError> {
        config.validate()?;
        let session = zenoh::open(config.zenoh_config()?)
            .wait()
            .map_err(zerr(format!(
                "open a {:?} session (connect {:?}, listen {:?})",
                config.mode, config.connect, config.listen
            )))?;
        let zid = session.zid().to_string();
        // FNV-1a of the session id: unique per session, never 0.
        let origin = ambit_schemas::wire::layout_hash_of(&zid, 0, 0).max(1);
        Ok(Self { session, origin })
    }

    /// The id this session stamps on every sample it sends.
    pub fn origin(&self) -> u64 {
        self.origin
    }

    /// Closes the session (peers are told at once); later sends fail.
    pub fn close(&self) {
        if let Err(e) = self.session.close().wait() {
            tracing::warn!("bridge.zenoh: closing the session: {e}");
        }
    }

    /// The Zenoh session.
    pub fn session(&self) -> &zenoh::Session {
        &self.session
    }

    /// A sender of `type_name` samples on `key`.
    pub fn exporter(
        &self,
        key: &str,
        type_name: &'static str,
        layout: u64,
    ) -> Result<Exporter, BridgeError> {
        let publisher = self
            .session
            .declare_publisher(key.to_string())
            // Newest data wins and the tick never waits for the network.
            .congestion_control(CongestionControl::Drop)
            // No batching: one sample per message, lowest latency.
            .express(true)
            // Never to this session's own subscribers (no local loop).
            .allowed_destination(Locality::Remote)
            .wait()
            .map_err(zerr(format!("declare publisher `{key}`")))?;
        let tag = WireTag {
            type_name,
            layout,
            origin: self.origin,
        }
        .encode();
        Ok(Exporter {
            publisher,
            tag,
            sent: 0,
            errors: 0,
        })
    }

    /// A receiver of `type_name` samples of `size` bytes on `key`, holding up to
    /// `capacity` samples between two [`Importer::pop`] sweeps.
    pub fn importer(
        &self,
        key: &str,
        type_name: &'static str,
        layout: u64,
        size: usize,
        capacity: usize,
    ) -> Result<Importer, BridgeError> {
        let free = ArrayQueue::new(capacity + 2);
        for _ in 0..capacity + 2 {
            let _ = free.push(Vec::with_capacity(size));
        }
        let shared = Arc::new(Shared {
            queue: ArrayQueue::new(capacity),
            free,
            type_name,
            layout,
            size,
            own_origin: self.origin,
            key: key.to_string(),
            arrived: AtomicU64::new(0),
            refused: AtomicU64::new(0),
            looped: AtomicU64::new(0),
            overflow: AtomicU64::new(0),
            last_refusal: Mutex::new(None),
        });
        let cb = shared.clone();
        let subscriber = self
            .session
            .declare_subscriber(key.to_string())
            .callback(move |s| cb.on_sample(s))
            .wait()
            .map_err(zerr(format!("declare subscriber `{key}`")))?;
        Ok(Importer {
            _subscriber: subscriber,
            shared,
        })
    }
}

/// Sends one topic's samples.
pub struct Exporter {
    publisher: zenoh::pubsub::Publisher<'static>,
    tag: Vec<u8>,
    sent: u64,
    errors: u64,
}

impl Exporter {
    /// Sends a sample's bytes (non-blocking: dropped if Zenoh's queue is full).
    pub fn send(&mut self, bytes: &[u8]) -> Result<(), BridgeError> {
        let r = self
            .publisher
            .put(bytes)
            .attachment(self.tag.clone())
            .wait();
        match r {
            Ok(()) => {
                self.sent += 1;
                Ok(())
            }
            Err(e) => {
                self.errors += 1;
                Err(zerr(format!("put on `{}`", self.publisher.key_expr()))(e))
            }
        }
    }

    /// Samples sent so far.
    pub fn sent(&self) -> u64 {
        self.sent
    }

    /// Sends that Zenoh refused.
    pub fn errors(&self) -> u64 {
        self.errors
    }
}

struct Shared {
    queue: ArrayQueue<(u64, Vec<u8>)>,
    free: ArrayQueue<Vec<u8>>,
    type_name: &'static str,
    layout: u64,
    size: usize,
    own_origin: u64,
    key: String,
    arrived: AtomicU64,
    refused: AtomicU64,
    looped: AtomicU64,
    overflow: AtomicU64,
    last_refusal: Mutex<Option<String>>,
}

impl Shared {
    /// Runs on a Zenoh thread: admit or refuse, then hand over without blocking.
    fn on_sample(&self, s: Sample) {
        self.arrived.fetch_add(1, Ordering::Relaxed);
        let admitted = s
            .attachment()
            .ok_or(Refusal::BadTag("no attachment"))
            .and_then(|a| {
                let raw = a.to_bytes();
                let tag = WireTag::decode(&raw)?;
                tag.admit(self.type_name, self.layout)?;
                Ok(tag.origin)
            });
        let origin = match admitted {
            Ok(o) if o == self.own_origin => {
                self.looped.fetch_add(1, Ordering::Relaxed);
                return;
            }
            Ok(o) => o,
            Err(r) => return self.refuse(r),
        };
        let payload = s.payload().to_bytes();
        if payload.len() != self.size {
            return self.refuse(Refusal::Size(format!(
                "{} is {} bytes but {} bytes arrived (hint: both sides must use the same schemas version)",
                self.type_name,
                self.size,
                payload.len()
            )));
        }
        let mut buf = self.free.pop().unwrap_or_default();
        buf.clear();
        buf.extend_from_slice(&payload);
        if let Err((_, buf)) = self.queue.push((origin, buf)) {
            self.overflow.fetch_add(1, Ordering::Relaxed);
            let _ = self.free.push(buf);
        }
    }

    fn refuse(&self, r: Refusal) {
        let n = self.refused.fetch_add(1, Ordering::Relaxed);
        let text = format!("{}: {r}", self.key);
        if n == 0 {
            tracing::error!("bridge.zenoh refused a sample on {text}");
        }
        if let Ok(mut last) = self.last_refusal.lock() {
            *last = Some(text);
        }
    }
}

/// Counters of one importer (read from any thread).
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct ImportStats {
    /// Samples Zenoh delivered on the key.
    pub arrived: u64,
    /// Samples refused (bad attachment, type, layout or size mismatch).
    pub refused: u64,
    /// Samples of this bridge itself, dropped.
    pub looped: u64,
    /// Admitted samples dropped because the queue was full between two ticks.
    pub overflow: u64,
    /// The last refusal, with the key and a hint.
    pub last_refusal: Option<String>,
}

/// Receives one topic's samples; [`Importer::pop`] never blocks.
pub struct Importer {
    _subscriber: zenoh::pubsub::Subscriber<()>,
    shared: Arc<Shared>,
}

impl Importer {
    /// The oldest admitted sample: (origin, C layout bytes of the expected size).
    /// Give the buffer back with [`Importer::recycle`].
    pub fn pop(&self) -> Option<(u64, Vec<u8>)> {
        self.shared.queue.pop()
    }

    /// Returns a buffer from [`Importer::pop`] to the pool (no allocation per sample).
    pub fn recycle(&self, buf: Vec<u8>) {
        let _ = self.shared.free.push(buf);
    }

    /// A snapshot of the counters.
    pub fn stats(&self) -> ImportStats {
        let s = &self.shared;
        ImportStats {
            arrived: s.arrived.load(Ordering::Relaxed),
            refused: s.refused.load(Ordering::Relaxed),
            looped: s.looped.load(Ordering::Relaxed),
            overflow: s.overflow.load(Ordering::Relaxed),
            last_refusal: s.last_refusal.lock().ok().and_then(|l| l.clone()),
        }
    }
}
