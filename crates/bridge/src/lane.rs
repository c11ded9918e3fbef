//! Typed lanes: one bridged topic each, a bus port on one end and an [`Exporter`] or
//! [`Importer`] on the other. [`export_lane`] and [`import_lane`] pick the message type
//! from its name (every type of `ambit_schemas`).

use ambit_runtime::{ActorError, Ports, Pub, Sub};
use ambit_schemas::Message;
use ambit_schemas::wire::{as_bytes, from_bytes, layout_hash};
use serde_json::{Value, json};

use super::config::TopicSpec;
use super::link::{Exporter, Importer, ZenohLink};
use super::seq::SeqTracker;
use super::{BridgeError, key_expr};

/// One bridged topic, type-erased for the actor.
pub trait Lane {
    /// The topic (port name).
    fn topic(&self) -> &str;
    /// Declares the Zenoh side on `link` (called from the actor's `start`).
    fn attach(&mut self, link: &ZenohLink, domain: &str, queue: usize) -> Result<(), BridgeError>;
    /// Moves what arrived since the last tick; never blocks.
    fn pump(&mut self) -> Result<(), ActorError>;
    /// Counters for the run report.
    fn report(&self) -> Value;
}

/// The canonical type name for `Skeleton` or `ambit::Skeleton`.
fn canonical(name: &str) -> String {
    if name.contains("::") {
        name.to_string()
    } else {
        format!("ambit::{name}")
    }
}

fn unknown_type(spec: &TopicSpec) -> ActorError {
    let mut known = Vec::new();
    macro_rules! name {
        ($t:ty) => {
            known.push(<$t as Message>::TYPE_NAME.trim_start_matches("ambit::"));
        };
    }
    ambit_schemas::for_each_message_type!(name);
    ActorError::Config(format!(
        "topic `{}`: unknown type `{}` (hint: one of {})",
        spec.topic,
        spec.type_name,
        known.join(", ")
    ))
}

/// A lane that sends the local topic `spec.topic` to Zenoh.
pub fn export_lane(spec: &TopicSpec, ports: &mut Ports) -> Result<Box<dyn Lane>, ActorError> {
    let want = canonical(&spec.type_name);
    macro_rules! try_type {
        ($t:ty) => {
            if <$t as Message>::TYPE_NAME == want {
                return Ok(Box::new(ExportLane::<$t> {
                    topic: spec.topic.clone(),
                    sub: ports.subscribe(&spec.topic)?,
                    exporter: None,
                    failed: 0,
                }));
            }
        };
    }
    ambit_schemas::for_each_message_type!(try_type);
    Err(unknown_type(spec))
}

/// A lane that publishes what Zenoh delivers on `spec.topic` onto the local bus.
pub fn import_lane(spec: &TopicSpec, ports: &mut Ports) -> Result<Box<dyn Lane>, ActorError> {
    let want = canonical(&spec.type_name);
    macro_rules! try_type {
        ($t:ty) => {
            if <$t as Message>::TYPE_NAME == want {
                return Ok(Box::new(ImportLane::<$t> {
                    topic: spec.topic.clone(),
                    publisher: ports.publish(&spec.topic)?,
                    importer: None,
                    seq: SeqTracker::default(),
                    received: 0,
                    lost: 0,
                    joins: 0,
                    restarts: 0,
                    last_remote_seq: 0,
                    budget: 0,
                }));
            }
        };
    }
    ambit_schemas::for_each_message_type!(try_type);
    Err(unknown_type(spec))
}

/// Local bus -> Zenoh.
struct ExportLane<T: Message> {
    topic: String,
    sub: Sub<T>,
    exporter: Option<Exporter>,
    failed: u64,
}

impl<T: Message> Lane for ExportLane<T> {
    fn topic(&self) -> &str {
        &self.topic
    }

    fn attach(&mut self, link: &ZenohLink, domain: &str, _queue: usize) -> Result<(), BridgeError> {
        self.exporter = Some(link.exporter(
            &key_expr(domain, &self.topic),
            T::TYPE_NAME,
            layout_hash::<T>(),
        )?);
        Ok(())
    }

    fn pump(&mut self) -> Result<(), ActorError> {
        let Some(exporter) = self.exporter.as_mut() else {
            return Ok(());
        };
        let failed = &mut self.failed;
        self.sub.drain(|m| {
            if let Err(e) = exporter.send(as_bytes(m)) {
                if *failed == 0 {
                    tracing::warn!("bridge.zenoh: {e} (counted in the report as send_errors)");
                }
                *failed += 1;
            }
        })?;
        Ok(())
    }

    fn report(&self) -> Value {
        json!({
            "topic": self.topic,
            "direction": "export",
            "type": T::TYPE_NAME,
            "sent": self.exporter.as_ref().map_or(0, |e| e.sent()),
            "send_errors": self.failed,
        })
    }
}

/// Zenoh -> local bus.
struct ImportLane<T: Message> {
    topic: String,
    publisher: Pub<T>,
    importer: Option<Importer>,
    seq: SeqTracker,
    received: u64,
    lost: u64,
    joins: u64,
    restarts: u64,
    last_remote_seq: u64,
    budget: usize,
}

impl<T: Message> Lane for ImportLane<T> {
    fn topic(&self) -> &str {
        &self.topic
    }

    fn attach(&mut self, link: &ZenohLink, domain: &str, queue: usize) -> Result<(), BridgeError> {
        let key = key_expr(domain, &self.topic);
        self.importer = Some(link.importer(
            &key,
            T::TYPE_NAME,
            layout_hash::<T>(),
            size_of::<T>(),
            queue,
        )?);
        self.budget = queue;
        Ok(())
    }

    fn pump(&mut self) -> Result<(), ActorError> {
        let Some(importer) = self.importer.as_ref() else {
            return Ok(());
        };
        // At most one queue's worth per tick, so a flood cannot stretch a tick.
        for _ in 0..self.budget {
            let Some((origin, buf)) = importer.pop() else {
                break;
            };
            // The importer admitted only buffers of size_of::<T>().
            let msg = from_bytes::<T>(&buf);
            importer.recycle(buf);
            let msg = msg.map_err(|e| ActorError::Input(format!("topic `{}`: {e}", self.topic)))?;
            let remote_seq = msg.header().seq;
            let o = self.seq.observe(origin, remote_seq);
            if o.lost > 0 {
                tracing::debug!(
                    "bridge.zenoh `{}`: {} lost before remote seq {remote_seq}",
                    self.topic,
                    o.lost
                );
            }
            self.lost += o.lost;
            self.joins += u64::from(o.joined);
            self.restarts += u64::from(o.restarted);
            self.last_remote_seq = remote_seq;
            self.received += 1;
            // The remote seq stays in the header (loss and order end to end for every
            // subscriber here); the stamp is this host's clock.
            self.publisher.forward(&msg)?;
        }
        Ok(())
    }

    fn report(&self) -> Value {
        let stats = self
            .importer
            .as_ref()
            .map(|i| i.stats())
            .unwrap_or_default();
        json!({
            "topic": self.topic,
            "direction": "import",
            "type": T::TYPE_NAME,
            "received": self.received,
            "lost": self.lost,
            "overflow": stats.overflow,
            "refused": stats.refused,
            "looped": stats.looped,
            "last_refusal": stats.last_refusal,
            "senders_joined": self.joins,
            "sender_restarts": self.restarts,
            "last_remote_seq": self.last_remote_seq,
        })
    }
}
