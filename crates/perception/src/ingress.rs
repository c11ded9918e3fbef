//! The context-aware middleware's intermediary (paper, Fig. 10) as a plain server type:
//! a WebSocket server (RFC 6455, tungstenite) on 127.0.0.1 that accepts Kinect frames
//! in the usual JSON shape and JSON-LD context documents, turns valid ones into typed
//! values ([`BodyFrame`], [`ContextDocument`]) on a bounded queue for the bus side to
//! drain (one it never waits on; the bus binding turns them into its messages), and
//! answers everything else with an error frame naming the problem.
//!
//! Protocol (text frames, one JSON document each):
//! - a Kinect frame `{"bodies": [...]}` -> `Ingested::Bodies`;
//! - a context document `{"@context": ..., "type": "Observation", ...}` ->
//!   `Ingested::Context`;
//! - `{"subscribe": "topic"}` -> the client receives, as text frames, the JSON that
//!   the bus side hands to [`IngressServer::broadcast`] for that topic.
//!
//! Accepted producer messages get no reply (so producers can stream); refused ones get
//! `{"error": "<reason>", "detail": "<what and where>"}`. Reasons: `syntax`,
//! `missing_joint`, `non_finite`, `out_of_range`, `invalid`, `invalid_context`,
//! `oversize` (> 64 KiB), `binary`, `unknown_kind`, `throttled`, `queue_full`,
//! `unauthorized` (a connection without the token), `protocol` (a broken
//! acknowledged-form exchange). Excess over the throttle is rejected, never queued (see
//! [`super::throttle`]); a full queue is rejected the same way for an old-form producer.
//!
//! That old form is at most once: a frame in the kernel's socket buffers or on the
//! queue when the ingress's process dies is gone, and the producer cannot tell. The
//! acknowledged form ([`super::ingress_ack`], docs/context-protocol.md) is at least once
//! on the wire and exactly once on the bus: a `hello` names the producer, every frame
//! carries its sequence number, the ingress acknowledges cumulatively once a frame is on
//! the bus, the producer resends what was not acknowledged after a reconnect, and the
//! ingress drops what it already has by sequence number (across its own restarts with a
//! `state_file`). A full queue holds an acknowledged producer back (its frames wait in
//! the socket) instead of refusing them. Old-form connections and what they sent are
//! counted apart (`unacknowledged_*` in [`IngressStats`]).
//! A bad client never stops the server or other clients; each client has its own
//! thread (up to `max_clients`, served by `ingress_client`). With a `token` configured,
//! a client must present it in its handshake or is closed with code 1008 and counted
//! as `unauthorized` before anything of it is read (see [`super::ingress_token`]).

use super::body_frame::BodyFrame;
use super::context_document::ContextDocument;
use super::ingress_ack::{Producers, Receipt, StateFileError};
use super::ingress_client::{serve_client, thread_cpu_ns};
use super::ingress_outbox::Outbox;
use super::ingress_queue::Queue;
use super::throttle::{Rate, TokenBucket};
use serde::Deserialize;
use std::io::ErrorKind;
use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Queue polls [`IngressServer::pop_wait`] spins before parking (a few microseconds).
const SPIN_POLLS: usize = 100;

/// Largest accepted frame, bytes.
pub const MAX_FRAME: usize = 64 * 1024;

/// Configuration of the ingress server.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IngressConfig {
    /// Address to listen on (`127.0.0.1:9870`; port 0 picks a free one).
    pub listen: String,
    /// Throttle: messages per second over all producers, or `"off"`.
    pub rate: Rate,
    /// Throttle burst, messages.
    pub burst: f64,
    /// Capacity of the queue to the bus side, messages.
    pub queue: usize,
    /// Most messages the actor moves from the queue to the bus per tick (the rest wait
    /// in the queue for the next tick). Keep it at most the `buffer` of the `skeleton`
    /// and `context` topics: a backlog (e.g. producers that connected before the first
    /// tick) then reaches subscribers that drain every tick without overflowing their
    /// buffers. At 50 Hz, 64 drains 3200 msg/s.
    pub publish_per_tick: usize,
    /// Simultaneous clients.
    pub max_clients: usize,
    /// Shared token producers and subscribers must present in the handshake
    /// (`Authorization: Bearer <token>` or `?token=<token>`); `None`: open to anyone
    /// who can reach `listen` (loopback by default). See [`super::ingress_token`].
    pub token: Option<String>,
    /// Name of an environment variable holding the token, to keep it out of the
    /// manifest (exclusive with `token`).
    pub token_env: Option<String>,
    /// File recording, per acknowledged producer, the last sequence number on the bus
    /// (4608 bytes, created if missing), so that an ingress restarted after a crash drops
    /// the producer's resends of what it had published; `None`: kept in memory only
    /// (exactly once across reconnects, not across a crash of the ingress).
    pub state_file: Option<String>,
}

impl Default for IngressConfig {
    fn default() -> Self {
        Self {
            listen: "127.0.0.1:9870".into(),
            rate: Rate::default(),
            burst: 50.0,
            queue: 1024,
            publish_per_tick: 64,
            max_clients: 16,
            token: None,
            token_env: None,
            state_file: None,
        }
    }
}

impl IngressConfig {
    /// The token clients must present, from `token` or `token_env`.
    pub fn resolve_token(&self) -> Result<Option<String>, IngressError> {
        let token = match (&self.token, &self.token_env) {
            (Some(_), Some(_)) => {
                return Err(IngressError::BadToken(
                    "token and token_env are both set: give one".into(),
                ));
            }
            (Some(t), None) => Some(t.clone()),
            (None, Some(var)) => Some(std::env::var(var).map_err(|_| {
                IngressError::BadToken(format!(
                    "token_env = {var:?}: the variable is not set (export it, or give token)"
                ))
            })?),
            (None, None) => None,
        };
        if token.as_deref().is_some_and(|t| t.trim().is_empty()) {
            return Err(IngressError::BadToken(
                "the ingress token is empty: give a non-empty shared secret".into(),
            ));
        }
        Ok(token)
    }
}

/// A valid message from a producer.
/// Held inline (no allocation between the socket and the bus).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::large_enum_variant)] // both variants are ~4-5 KiB
pub enum Ingested {
    /// A Kinect frame (`stamp_ns` the frame's, if it carried one, else its arrival).
    Bodies(BodyFrame),
    /// A context document (`stamp_ns` its arrival).
    Context(ContextDocument),
}

/// Why the server could not start.
#[derive(Debug, thiserror::Error)]
pub enum IngressError {
    /// The listen address is not an address.
    #[error("listen = {0:?}: not an address, use e.g. \"127.0.0.1:9870\"")]
    BadAddress(String),
    /// The token settings are unusable.
    #[error("{0}")]
    BadToken(String),
    /// The state file cannot be used.
    #[error(transparent)]
    StateFile(#[from] StateFileError),
    /// Binding failed (port taken, not permitted).
    #[error("cannot listen on {addr}: {source} (pick another port, or 0 for any free one)")]
    Bind {
        /// Address tried.
        addr: String,
        /// OS error.
        source: std::io::Error,
    },
}

/// Rejection reasons, in counter order.
pub const REASONS: [&str; 13] = [
    "syntax",
    "missing_joint",
    "non_finite",
    "out_of_range",
    "invalid",
    "invalid_context",
    "oversize",
    "binary",
    "unknown_kind",
    "throttled",
    "queue_full",
    "unauthorized",
    "protocol",
];

/// Index of `unauthorized` in [`REASONS`]: a connection refused for its token.
pub(super) const UNAUTHORIZED: usize = 11;

/// Index of `protocol` in [`REASONS`]: a broken acknowledged-form exchange.
pub(super) const PROTOCOL: usize = 12;

#[derive(Default)]
pub(super) struct Counters {
    pub(super) connections: AtomicU64,
    pub(super) accepted: AtomicU64,
    pub(super) rejected: AtomicU64,
    pub(super) by_reason: [AtomicU64; REASONS.len()],
    pub(super) acknowledged_connections: AtomicU64,
    pub(super) duplicates: AtomicU64,
    pub(super) unacknowledged_connections: AtomicU64,
    pub(super) unacknowledged_accepted: AtomicU64,
    /// Ticks at which the bus side found the queue locked by a client and moved on.
    pub(super) queue_busy: AtomicU64,
    /// Outbound messages dropped by outboxes that are gone (their clients left).
    pub(super) outbox_dropped_closed: AtomicU64,
    /// Broadcasts skipped because a client thread was changing the subscriptions.
    pub(super) broadcast_busy: AtomicU64,
}

/// A snapshot of the counters, in the run report's `results.ingress` shape.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct IngressStats {
    /// Clients that connected.
    pub connections: u64,
    /// Messages that became typed messages.
    pub accepted: u64,
    /// Messages refused for any reason (throttled included), plus one per connection
    /// refused for its token (`unauthorized`).
    pub rejected: u64,
    /// Of `rejected`, refused by the throttle.
    pub throttled: u64,
    /// Refusals per reason (every reason listed, zeros included).
    pub rejected_by_reason: std::collections::BTreeMap<String, u64>,
    /// Connections that said `hello` (the acknowledged form).
    pub acknowledged_connections: u64,
    /// Frames of acknowledged producers dropped as already handled (resends).
    pub duplicates: u64,
    /// Connections of the old, unacknowledged form (no `hello`).
    pub unacknowledged_connections: u64,
    /// Of `accepted`, from unacknowledged connections: at most once, lost unnoticed
    /// if the ingress's process dies with them in its socket buffers or queue.
    pub unacknowledged_accepted: u64,
    /// Times the bus side found the queue held by a client thread and left the rest
    /// for its next tick rather than wait (it never waits on a client).
    pub queue_busy: u64,
    /// Messages to WebSocket subscribers dropped: an outbox full (the oldest goes, as
    /// on the bus) or held by its client thread, or the subscriptions being changed
    /// at that instant (the bus side never waits on a client).
    pub outbound_dropped: u64,
}

pub(super) struct Shared {
    pub(super) queue: Queue,
    pub(super) producers: Producers,
    pub(super) bucket: Mutex<TokenBucket>,
    pub(super) counters: Counters,
    pub(super) stop: AtomicBool,
    pub(super) clients: AtomicU64,
    pub(super) max_clients: u64,
    pub(super) epoch: Instant,
    /// The token clients must present, if any.
    pub(super) token: Option<String>,
    /// Per topic, the subscribers' outboxes.
    pub(super) subscribers: Mutex<Vec<(String, Arc<Outbox>)>>,
    /// `subscribers.len()`, readable without the lock (the bus side checks it per tick).
    pub(super) subscriber_count: AtomicU64,
    /// A bus-side thread parked in [`IngressServer::pop_wait`], woken by each push.
    pub(super) waiter: std::sync::OnceLock<std::thread::Thread>,
    /// Whether `waiter` is parked (or about to): pushes skip the wake-up otherwise.
    pub(super) waiting: AtomicBool,
    /// CPU time of finished client threads, ns (from `/proc/thread-self/schedstat`).
    pub(super) client_cpu_ns: AtomicU64,
}

/// The running server; dropping it stops it.
pub struct IngressServer {
    shared: Arc<Shared>,
    addr: SocketAddr,
    accept: Option<JoinHandle<()>>,
}

impl IngressServer {
    /// Binds and starts serving on a background thread.
    pub fn start(c: &IngressConfig) -> Result<Self, IngressError> {
        let addr: SocketAddr = c
            .listen
            .parse()
            .map_err(|_| IngressError::BadAddress(c.listen.clone()))?;
        let token = c.resolve_token()?;
        let producers = Producers::open(c.state_file.as_deref().map(std::path::Path::new))?;
        let listener = TcpListener::bind(addr).map_err(|source| IngressError::Bind {
            addr: c.listen.clone(),
            source,
        })?;
        let addr = listener.local_addr().map_err(|source| IngressError::Bind {
            addr: c.listen.clone(),
            source,
        })?;
        listener
            .set_nonblocking(true)
            .map_err(|source| IngressError::Bind {
                addr: c.listen.clone(),
                source,
            })?;
        let shared = Arc::new(Shared {
            queue: Queue::new(c.queue.max(1)),
            producers,
            bucket: Mutex::new(TokenBucket::new(c.rate, c.burst)),
            counters: Counters::default(),
            stop: AtomicBool::new(false),
            clients: AtomicU64::new(0),
            max_clients: c.max_clients as u64,
            epoch: Instant::now(),
            token,
            subscribers: Mutex::new(Vec::new()),
            subscriber_count: AtomicU64::new(0),
            waiter: std::sync::OnceLock::new(),
            waiting: AtomicBool::new(false),
            client_cpu_ns: AtomicU64::new(0),
        });
        let s = shared.clone();
        let accept = std::thread::Builder::new()
            .name("ambit-ingress".into())
            .spawn(move || accept_loop(listener, s))
            .map_err(|source| IngressError::Bind {
                addr: addr.to_string(),
                source,
            })?;
        tracing::info!(%addr, "context ingress listening");
        Ok(Self {
            shared,
            addr,
            accept: Some(accept),
        })
    }

    /// The address actually bound.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Takes the next valid message, if any, with its [`Receipt`], for the bus side's
    /// tick: never waits (a queue held by a client thread this instant reads as empty
    /// until the next call, and is counted in [`IngressStats::queue_busy`]). Once the
    /// message is published, hand the receipt to [`IngressServer::confirm`].
    pub fn pop(&self) -> Option<(Ingested, Receipt)> {
        match self.shared.queue.try_pop() {
            Ok(m) => m,
            Err(()) => {
                self.shared
                    .counters
                    .queue_busy
                    .fetch_add(1, Ordering::Relaxed);
                None
            }
        }
    }

    /// The message of `r` is on the bus: it will be acknowledged to its producer after
    /// the next [`IngressServer::commit`] (a no-op for old-form producers).
    pub fn confirm(&self, r: Receipt) {
        self.shared.producers.confirm(r);
    }

    /// Records what was confirmed since the last commit in the state file (one 8-byte
    /// positioned write per producer that had frames published, no allocation) and
    /// releases it to be acknowledged. Call once after a batch of publishes.
    pub fn commit(&self) {
        self.shared.producers.commit();
    }

    /// Takes the next valid message, waiting up to `timeout` for one: spins a few
    /// microseconds (a message in flight arrives without a wake-up), then parks until a
    /// client thread pushes. For a bus side that has nothing else to do (benchmarks, a
    /// dedicated forwarding thread). The first thread that waits is the one woken:
    /// call it from one thread only.
    pub fn pop_wait(&self, timeout: Duration) -> Option<(Ingested, Receipt)> {
        let deadline = Instant::now() + timeout;
        for _ in 0..SPIN_POLLS {
            if let Ok(Some(m)) = self.shared.queue.try_pop() {
                return Some(m);
            }
            std::hint::spin_loop();
        }
        self.shared.waiter.get_or_init(std::thread::current);
        loop {
            self.shared.waiting.store(true, Ordering::SeqCst);
            std::sync::atomic::fence(Ordering::SeqCst);
            // Re-check after announcing: a push in between either is seen here or
            // unparks us (park tokens are not lost).
            if let Ok(Some(m)) = self.shared.queue.try_pop() {
                self.shared.waiting.store(false, Ordering::Relaxed);
                return Some(m);
            }
            let now = Instant::now();
            if now >= deadline {
                self.shared.waiting.store(false, Ordering::Relaxed);
                return None;
            }
            std::thread::park_timeout(deadline - now);
        }
    }

    /// CPU time the client threads that have ended used, ns (0 where the OS does not
    /// report it): with [`IngressStats::accepted`], the server's cost per message.
    pub fn client_cpu_ns(&self) -> u64 {
        self.shared.client_cpu_ns.load(Ordering::Relaxed)
    }

    /// Hands `json` to every client subscribed to `topic` (dropped for a client whose
    /// outbox is full: subscribers get the newest data, like the bus's drop-oldest; and
    /// this time when a client thread is changing the subscriptions: the bus side never
    /// waits on a client thread).
    /// Copies into buffers the subscribers' threads made: no allocation.
    pub fn broadcast(&self, topic: &str, json: &str) {
        match self.shared.subscribers.try_lock() {
            Ok(subs) => {
                for (t, outbox) in subs.iter() {
                    if t == topic {
                        outbox.offer(json);
                    }
                }
            }
            Err(_) => {
                self.shared
                    .counters
                    .broadcast_busy
                    .fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    /// Whether any client subscribed to `topic` (one atomic load when nobody did; never
    /// waits on a client thread: `false` while one is changing the subscriptions).
    pub fn has_subscribers(&self, topic: &str) -> bool {
        self.shared.subscriber_count.load(Ordering::Relaxed) > 0
            && self
                .shared
                .subscribers
                .try_lock()
                .is_ok_and(|s| s.iter().any(|(t, _)| t == topic))
    }

    /// The counters now.
    pub fn stats(&self) -> IngressStats {
        let c = &self.shared.counters;
        let get = |a: &AtomicU64| a.load(Ordering::Relaxed);
        IngressStats {
            connections: get(&c.connections),
            accepted: get(&c.accepted),
            rejected: get(&c.rejected),
            throttled: get(&c.by_reason[9]),
            rejected_by_reason: REASONS
                .iter()
                .zip(&c.by_reason)
                .map(|(r, n)| (r.to_string(), get(n)))
                .collect(),
            acknowledged_connections: get(&c.acknowledged_connections),
            duplicates: get(&c.duplicates),
            unacknowledged_connections: get(&c.unacknowledged_connections),
            unacknowledged_accepted: get(&c.unacknowledged_accepted),
            queue_busy: get(&c.queue_busy),
            outbound_dropped: get(&c.outbox_dropped_closed)
                + get(&c.broadcast_busy)
                + self
                    .shared
                    .subscribers
                    .lock()
                    .map(|s| s.iter().map(|(_, o)| o.dropped()).sum::<u64>())
                    .unwrap_or(0),
        }
    }
}

impl Drop for IngressServer {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.accept.take() {
            let _ = h.join();
        }
    }
}

fn accept_loop(listener: TcpListener, shared: Arc<Shared>) {
    let mut clients: Vec<JoinHandle<()>> = Vec::new();
    while !shared.stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, peer)) => {
                clients.retain(|h| !h.is_finished());
                if shared.clients.load(Ordering::Relaxed) >= shared.max_clients {
                    tracing::warn!(%peer, "ingress: too many clients, refusing");
                    drop(stream);
                    continue;
                }
                shared.counters.connections.fetch_add(1, Ordering::Relaxed);
                shared.clients.fetch_add(1, Ordering::Relaxed);
                let s = shared.clone();
                match std::thread::Builder::new()
                    .name("ambit-ingress-client".into())
                    .spawn(move || {
                        serve_client(stream, &s);
                        s.client_cpu_ns
                            .fetch_add(thread_cpu_ns(), Ordering::Relaxed);
                        s.clients.fetch_sub(1, Ordering::Relaxed);
                    }) {
                    Ok(h) => clients.push(h),
                    Err(e) => {
                        tracing::warn!(%peer, "ingress: cannot start a client thread: {e}");
                        shared.clients.fetch_sub(1, Ordering::Relaxed);
                    }
                }
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(5))
            }
            Err(e) => {
                tracing::warn!("ingress: accept failed: {e}");
                std::thread::sleep(Duration::from_millis(50));
            }
        }
    }
    for h in clients {
        let _ = h.join();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A client thread holding the queue (preempted mid-push, say) never makes the bus
    /// side wait: `pop` returns at once, the message comes on the next call.
    #[test]
    fn the_bus_side_never_waits_on_a_client_thread() {
        let s = IngressServer::start(&IngressConfig {
            listen: "127.0.0.1:0".into(),
            queue: 4,
            ..Default::default()
        })
        .unwrap();
        let item = (Ingested::Bodies(BodyFrame::default()), Receipt::NONE);
        s.shared.queue.push(item).unwrap();
        let held = s.shared.queue.items.lock().unwrap();
        assert!(s.pop().is_none(), "the held queue reads as empty for now");
        assert_eq!(s.stats().queue_busy, 1);
        drop(held);
        assert_eq!(s.pop(), Some(item));
        assert!(s.pop().is_none());
    }
}
