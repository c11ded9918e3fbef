//! The bus: one iceoryx2 publish-subscribe service per topic, named
//! `ambit/<domain>/<topic>`, with typed ports that stamp and check headers.
//!
//! Ports are created on the thread that ticks them (iceoryx2's `ipc::Service` ports are
//! single-threaded), so they use `Rc`/`Cell` for their counters: no locks anywhere.

use std::cell::Cell;
use std::rc::Rc;

use ambit_schemas::Message;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::error::ActorError;
use crate::metrics::TopicCounters;

/// What a publisher does when a subscriber's buffer is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Overflow {
    /// The oldest unread sample is replaced (control data: the newest value wins).
    /// Subscribers count the replaced samples as lost from header sequence gaps.
    #[default]
    DropOldest,
    /// The publisher waits until the subscriber has room: nothing is lost, the
    /// publisher can be slowed down (streams such as context events).
    Block,
}

/// iceoryx2 limits of one topic's service, set explicitly (never library defaults).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct TopicLimits {
    /// Samples a subscriber can hold unread.
    pub buffer: usize,
    /// Samples a late-joining subscriber receives on connect.
    pub history: usize,
    /// Publishers allowed on the topic.
    pub max_publishers: usize,
    /// Subscribers allowed on the topic.
    pub max_subscribers: usize,
    /// Nodes (processes/threads) allowed to open the topic.
    pub max_nodes: usize,
    /// Full-buffer policy.
    pub overflow: Overflow,
}

impl Default for TopicLimits {
    fn default() -> Self {
        Self {
            buffer: 8,
            history: 1,
            max_publishers: 1,
            max_subscribers: 8,
            max_nodes: 16,
            overflow: Overflow::DropOldest,
        }
    }
}

/// The full iceoryx2 service name of a topic in a domain.
pub fn service_name(domain: &str, topic: &str) -> String {
    format!("ambit/{domain}/{topic}")
}

/// One bus participant (an iceoryx2 node) in a domain.
pub struct Bus {
    node: Node<ipc::Service>,
    domain: String,
}

impl Bus {
    /// Creates a node named `ambit/<domain>/<who>` and removes the resources that dead
    /// nodes (for example of a run killed with SIGKILL) left behind.
    pub fn new(domain: &str, who: &str) -> Result<Self, String> {
        let name = format!("ambit/{domain}/{who}");
        let node_name =
            NodeName::new(&name).map_err(|e| format!("invalid node name `{name}`: {e:?}"))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            // Ambit handles SIGINT/SIGTERM itself (clean stop of every actor).
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| format!("cannot create iceoryx2 node `{name}`: {e:?}"))?;
        let _ = node.try_cleanup_dead_nodes();
        Ok(Self {
            node,
            domain: domain.to_string(),
        })
    }

    /// The run's domain.
    pub fn domain(&self) -> &str {
        &self.domain
    }

    /// The underlying iceoryx2 node.
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    fn service<T: Message>(
        &self,
        topic: &str,
        limits: &TopicLimits,
    ) -> Result<ServiceFactory<T>, String> {
        open_service::<T>(&self.node, &self.domain, topic, limits)
    }

    /// A typed publisher on `topic`.
    pub fn publisher<T: Message>(
        &self,
        topic: &str,
        limits: &TopicLimits,
        clock: Rc<Cell<u64>>,
        counters: Rc<TopicCounters>,
    ) -> Result<Pub<T>, String> {
        let service = self.service::<T>(topic, limits)?;
        let publisher = service
            .publisher_builder()
            .backpressure_strategy(match limits.overflow {
                Overflow::DropOldest => BackpressureStrategy::DiscardData,
                Overflow::Block => BackpressureStrategy::RetryUntilDelivered,
            })
            .max_loaned_samples(2)
            .create()
            .map_err(|e| format!("cannot create publisher on `{topic}`: {e:?} (hint: raise max_publishers in [[topic]] if more than one actor publishes it)"))?;
        Ok(Pub {
            inner: Some(publisher),
            seq: 0,
            clock,
            frame: 0,
            counters,
            tap: None,
        })
    }

    /// A typed subscriber on `topic`.
    pub fn subscriber<T: Message>(
        &self,
        topic: &str,
        limits: &TopicLimits,
        counters: Rc<TopicCounters>,
    ) -> Result<Sub<T>, String> {
        let service = self.service::<T>(topic, limits)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(limits.buffer)
            .create()
            .map_err(|e| format!("cannot create subscriber on `{topic}`: {e:?} (hint: raise max_subscribers in [[topic]])"))?;
        Ok(Sub::live(subscriber, counters))
    }
}

/// The iceoryx2 factory of a publish-subscribe service carrying `T`.
pub type ServiceFactory<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>;

/// Opens (or creates) the iceoryx2 service behind `topic` of the run `domain` with
/// `limits`: what Ambit's ports open, and what the benches' raw-iceoryx2 baselines open,
/// so that both sides of a comparison use one service configuration.
pub fn open_service<T: Message>(
    node: &Node<ipc::Service>,
    domain: &str,
    topic: &str,
    limits: &TopicLimits,
) -> Result<ServiceFactory<T>, String> {
    let full = service_name(domain, topic);
    let name = ServiceName::new(&full).map_err(|e| format!("invalid topic name: {e:?}"))?;
    node.service_builder(&name)
        .publish_subscribe::<T>()
        .max_publishers(limits.max_publishers)
        .max_subscribers(limits.max_subscribers)
        .max_nodes(limits.max_nodes)
        .subscriber_max_buffer_size(limits.buffer)
        .history_size(limits.history)
        .subscriber_max_borrowed_samples(2)
        .enable_safe_overflow(limits.overflow == Overflow::DropOldest)
        .open_or_create()
        .map_err(|e| match format!("{e:?}").as_str() {
            s if s.contains("IncompatibleTypes") => format!(
                "`{full}` already exists with another payload type than {} \
                 (hint: every publisher and subscriber of a topic must use one type)",
                T::TYPE_NAME
            ),
            s => format!("cannot open `{full}`: {s} (hint: all processes of a run must use the same [[topic]] limits)"),
        })
}

/// A typed publisher port. `publish*` stamps the header's `seq` (per port, from 1) and
/// `stamp_ns` (the run's clock at this tick) so subscribers can detect loss and age.
pub struct Pub<T: Message> {
    inner: Option<Publisher<ipc::Service, T, ()>>,
    seq: u64,
    clock: Rc<Cell<u64>>,
    frame: u32,
    counters: Rc<TopicCounters>,
    tap: Option<crate::recorder::Tap<T>>,
}

impl<T: Message> Pub<T> {
    /// A port that is declared but not connected (used by `ambit check`).
    pub(crate) fn dry(counters: Rc<TopicCounters>) -> Self {
        Self {
            inner: None,
            seq: 0,
            clock: Rc::new(Cell::new(0)),
            frame: 0,
            counters,
            tap: None,
        }
    }

    /// Sets the frame id written into every header (see `ambit_schemas::Frame`).
    pub fn set_frame(&mut self, frame: ambit_schemas::Frame) {
        self.frame = frame as u32;
    }

    /// Publishes a copy of `msg` (header fields `seq`, `stamp_ns` are overwritten;
    /// `frame` too when [`Pub::set_frame`] was called).
    pub fn publish(&mut self, msg: &T) -> Result<(), ActorError> {
        self.publish_with(|m| *m = *msg)
    }

    /// Loans a zero-initialised sample in shared memory, lets `fill` write it in place,
    /// stamps the header and sends it. Allocation-free.
    pub fn publish_with(&mut self, fill: impl FnOnce(&mut T)) -> Result<(), ActorError> {
        let seq = self.seq + 1;
        self.send(seq, fill)
    }

    /// Publishes a copy of a sample that another bus published first (a bridge from
    /// another host, a replay), keeping its header `seq` and `frame` (unless [`Pub::set_frame`] was called), so subscribers
    /// here count loss and order end to end, against the original publisher's
    /// numbering. `stamp_ns` is this run's clock at this tick, as on every publish:
    /// another host's monotonic clock does not share this one's epoch.
    ///
    /// The numbering is the source's: one source per forwarding port (two sources
    /// interleaved would look like loss), and a source that restarts from 1 shows as a
    /// sequence going backwards. Allocation-free.
    pub fn forward(&mut self, msg: &T) -> Result<(), ActorError> {
        self.send(msg.header().seq, |m| *m = *msg)
    }

    /// Loans, fills, stamps with `seq` and sends (the one path of every publish).
    fn send(&mut self, seq: u64, fill: impl FnOnce(&mut T)) -> Result<(), ActorError> {
        self.seq = seq;
        let Some(publisher) = &self.inner else {
            return Ok(());
        };
        let sample = publisher
            .loan_uninit()
            .map_err(|e| self.err(format!("loan failed: {e:?}")))?;
        let mut sample = sample.write_payload(T::default());
        let msg = sample.payload_mut();
        fill(msg);
        let frame = if self.frame != 0 {
            self.frame
        } else {
            msg.header().frame
        };
        let stamp_ns = self.clock.get();
        let h = msg.header_mut();
        h.seq = self.seq;
        h.stamp_ns = stamp_ns;
        h.frame = frame;
        if let Some(tap) = &mut self.tap {
            tap.push(sample.payload(), stamp_ns);
        }
        sample
            .send()
            .map_err(|e| self.err(format!("send failed: {e:?}")))?;
        self.counters
            .published
            .set(self.counters.published.get() + 1);
        Ok(())
    }

    /// Records every sample this port publishes through `tap`.
    pub fn set_tap(&mut self, tap: crate::recorder::Tap<T>) {
        self.tap = Some(tap);
    }

    /// Sequence number of the last published sample (0 before the first).
    pub fn seq(&self) -> u64 {
        self.seq
    }

    fn err(&self, reason: String) -> ActorError {
        ActorError::Port {
            port: String::new(),
            topic: self.counters.topic.clone(),
            reason,
        }
    }
}

/// Most publishers a subscriber tracks sequence numbers for (loss detection).
const MAX_ORIGINS: usize = 8;

/// A typed subscriber port. It keeps a copy of the newest sample, counts received
/// samples, and counts lost ones from gaps in each publisher's header sequence.
pub struct Sub<T: Message> {
    inner: Option<Subscriber<ipc::Service, T, ()>>,
    last: Box<T>,
    has_last: bool,
    origins: [(u128, u64); MAX_ORIGINS],
    counters: Rc<TopicCounters>,
}

impl<T: Message> Sub<T> {
    fn live(s: Subscriber<ipc::Service, T, ()>, counters: Rc<TopicCounters>) -> Self {
        Self {
            inner: Some(s),
            last: Box::default(),
            has_last: false,
            origins: [(0, 0); MAX_ORIGINS],
            counters,
        }
    }

    pub(crate) fn dry(counters: Rc<TopicCounters>) -> Self {
        Self {
            inner: None,
            last: Box::default(),
            has_last: false,
            origins: [(0, 0); MAX_ORIGINS],
            counters,
        }
    }

    fn account(&mut self, origin: u128, seq: u64, stamp_ns: u64) {
        let c = &self.counters;
        c.received.set(c.received.get() + 1);
        c.last_stamp_ns.set(Some(
            c.last_stamp_ns.get().map_or(stamp_ns, |s| s.max(stamp_ns)),
        ));
        let slot = match self.origins.iter().position(|(o, _)| *o == origin) {
            Some(i) => i,
            None => match self.origins.iter().position(|(o, _)| *o == 0) {
                Some(i) => {
                    // First sample from this publisher: a late join is not a loss.
                    self.origins[i] = (origin, seq);
                    return;
                }
                None => return, // more publishers than tracked: skip loss accounting
            },
        };
        let prev = self.origins[slot].1;
        if seq > prev + 1 {
            c.lost.set(c.lost.get() + (seq - prev - 1));
        }
        self.origins[slot].1 = seq;
    }

    /// The next queued sample, not yet counted (see [`Self::count`]).
    fn receive(
        &mut self,
    ) -> Result<Option<iceoryx2::sample::Sample<ipc::Service, T, ()>>, ActorError> {
        let Some(sub) = &self.inner else {
            return Ok(None);
        };
        sub.receive().map_err(|e| ActorError::Port {
            port: String::new(),
            topic: self.counters.topic.clone(),
            reason: format!("receive failed: {e:?} (hint: a publisher process may have died)"),
        })
    }

    /// Counts a received sample (loss, age).
    fn count(&mut self, s: &iceoryx2::sample::Sample<ipc::Service, T, ()>) {
        // The receiver's own record of the sender (no read of the chunk's header in
        // shared memory, a cache line the publisher's core wrote).
        let origin = s.origin().value();
        let h = s.payload().header();
        self.account(origin, h.seq, h.stamp_ns);
    }

    /// Calls `f` for every sample that arrived since the last call, oldest first, in
    /// place in shared memory (no copy). Returns how many arrived.
    pub fn drain(&mut self, mut f: impl FnMut(&T)) -> Result<usize, ActorError> {
        let mut n = 0;
        while let Some(sample) = self.receive()? {
            f(sample.payload());
            // Counted after `f`: the payload's first line is in this core's cache by then.
            self.count(&sample);
            n += 1;
        }
        Ok(n)
    }

    /// The newest sample if at least one arrived since the last call, else `None`.
    /// Older queued samples are consumed (and counted); only the newest is copied.
    pub fn latest(&mut self) -> Result<Option<&T>, ActorError> {
        let mut held = None;
        while let Some(sample) = self.receive()? {
            self.count(&sample);
            held = Some(sample); // the previous one is released here
        }
        Ok(match held {
            Some(s) => {
                *self.last = *s.payload();
                self.has_last = true;
                Some(&*self.last)
            }
            None => None,
        })
    }

    /// The newest sample that [`Sub::latest`] returned (held across ticks), if any.
    pub fn last(&self) -> Option<&T> {
        self.has_last.then_some(&*self.last)
    }

    /// The topic name this port reads.
    pub fn topic(&self) -> &str {
        &self.counters.topic
    }
}

/// A live topic found on this machine.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LiveTopic {
    /// Domain part of the service name.
    pub domain: String,
    /// Topic part of the service name.
    pub topic: String,
    /// Payload type name as registered with iceoryx2.
    pub type_name: String,
    /// Payload size, bytes.
    pub size: usize,
    /// Nodes (processes, tools) attached to the topic now.
    pub nodes: usize,
}

/// Lists Ambit publish-subscribe services (`ambit/<domain>/<topic>`), optionally of one domain.
pub fn live_topics(domain: Option<&str>) -> Result<Vec<LiveTopic>, String> {
    use iceoryx2::service::Service as _;
    let mut out = Vec::new();
    ipc::Service::list(Config::global_config(), |s| {
        let name = s.static_details.name().to_string();
        if let Some(rest) = name.strip_prefix("ambit/")
            && let Some((d, t)) = rest.split_once('/')
                && let (true, iceoryx2::service::static_config::messaging_pattern::MessagingPattern::PublishSubscribe(ps)) =
                    (domain.is_none_or(|want| want == d), s.static_details.messaging_pattern())
                {
                    let payload = &ps.message_type_details().payload;
                    let nodes = s.dynamic_details.as_ref().map(|d| d.nodes.len()).unwrap_or(0);
                    out.push(LiveTopic {
                        domain: d.to_string(),
                        topic: t.to_string(),
                        type_name: payload.type_name().to_string(),
                        size: payload.size(),
                        nodes,
                    });
                }
        CallbackProgression::Continue
    })
    .map_err(|e| format!("cannot list iceoryx2 services: {e:?}"))?;
    out.sort_by(|a, b| (&a.domain, &a.topic).cmp(&(&b.domain, &b.topic)));
    Ok(out)
}

impl Bus {
    /// Subscribes to an existing topic without asserting its limits (tools such as
    /// `ambit echo` join a running domain as one more subscriber).
    pub fn join<T: Message>(
        &self,
        topic: &str,
        counters: Rc<TopicCounters>,
    ) -> Result<Sub<T>, String> {
        let full = service_name(&self.domain, topic);
        let name = ServiceName::new(&full).map_err(|e| format!("invalid topic name: {e:?}"))?;
        let service = self
            .node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .open()
            .map_err(|e| {
                format!("cannot open `{full}`: {e:?} (hint: `ambit topics` lists live topics)")
            })?;
        let s = service
            .subscriber_builder()
            .create()
            .map_err(|e| format!("cannot subscribe to `{full}`: {e:?}"))?;
        Ok(Sub::live(s, counters))
    }
}
