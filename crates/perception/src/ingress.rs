//! The context-aware middleware's intermediary (paper, Fig. 10) as a plain server type:
//! a WebSocket server (RFC 6455, tungstenite) on 127.0.0.1 that accepts Kinect frames
//! in the usual JSON shape and JSON-LD context documents, turns valid ones into typed
//! values ([`BodyFrame`], [`ContextDocument`]) on a bounded lock-free queue for the bus
//! side to drain (the bus binding turns them into its messages), and answers everything
//! else with an error frame naming the problem.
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
//! `unauthorized` (a connection without the token). Excess over the throttle is
//! rejected, never queued (see [`super::throttle`]); a full queue is rejected the same
//! way, so nothing valid is ever dropped silently. A producer that
//! disconnects and reconnects simply continues: the server keeps no per-stream state.
//! A bad client never stops the server or other clients; each client has its own
//! thread (up to `max_clients`, served by `ingress_client`). With a `token` configured,
//! a client must present it in its handshake or is closed with code 1008 and counted
//! as `unauthorized` before anything of it is read (see [`super::ingress_token`]).

use super::body_frame::BodyFrame;
use super::context_document::ContextDocument;
use super::ingress_client::{serve_client, thread_cpu_ns};
use super::throttle::{Rate, TokenBucket};
use crossbeam_queue::ArrayQueue;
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
pub const REASONS: [&str; 12] = [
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
];

/// Index of `unauthorized` in [`REASONS`]: a connection refused for its token.
pub(super) const UNAUTHORIZED: usize = 11;

#[derive(Default)]
pub(super) struct Counters {
    pub(super) connections: AtomicU64,
    pub(super) accepted: AtomicU64,
    pub(super) rejected: AtomicU64,
    pub(super) by_reason: [AtomicU64; REASONS.len()],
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
}

pub(super) struct Shared {
    pub(super) queue: ArrayQueue<Ingested>,
    pub(super) bucket: Mutex<TokenBucket>,
    pub(super) counters: Counters,
    pub(super) stop: AtomicBool,
    pub(super) clients: AtomicU64,
    pub(super) max_clients: u64,
    pub(super) epoch: Instant,
    /// The token clients must present, if any.
    pub(super) token: Option<String>,
    /// Per topic, the subscribers' outboxes (each a bounded queue of JSON text).
    pub(super) subscribers: Mutex<Vec<(String, Arc<ArrayQueue<String>>)>>,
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
            queue: ArrayQueue::new(c.queue.max(1)),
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

    /// Takes the next valid message, if any (lock-free; for the bus side's tick).
    pub fn pop(&self) -> Option<Ingested> {
        self.shared.queue.pop()
    }

    /// Takes the next valid message, waiting up to `timeout` for one: spins a few
    /// microseconds (a message in flight arrives without a wake-up), then parks until a
    /// client thread pushes. For a bus side that has nothing else to do (benchmarks, a
    /// dedicated forwarding thread). The first thread that waits is the one woken:
    /// call it from one thread only.
    pub fn pop_wait(&self, timeout: Duration) -> Option<Ingested> {
        let deadline = Instant::now() + timeout;
        for _ in 0..SPIN_POLLS {
            if let Some(m) = self.shared.queue.pop() {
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
            if let Some(m) = self.shared.queue.pop() {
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
    /// outbox is full: subscribers get the newest data, like the bus's drop-oldest).
    pub fn broadcast(&self, topic: &str, json: &str) {
        if let Ok(subs) = self.shared.subscribers.lock() {
            for (t, outbox) in subs.iter() {
                if t == topic {
                    let _ = outbox.force_push(json.to_string());
                }
            }
        }
    }

    /// Whether any client subscribed to `topic`. Without subscribers (the usual case,
    /// checked every tick) this reads one atomic and takes no lock.
    pub fn has_subscribers(&self, topic: &str) -> bool {
        if self.shared.subscriber_count.load(Ordering::Relaxed) == 0 {
            return false;
        }
        self.shared
            .subscribers
            .lock()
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
