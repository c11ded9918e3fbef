//! The actor contract: a typed config, a setup step that declares ports, a tick.

use std::cell::Cell;
use std::collections::BTreeMap;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};

use ambit_schemas::Message;
use rand_chacha::ChaCha8Rng;
use serde::de::DeserializeOwned;

use crate::bus::{Bus, Pub, Sub, TopicLimits};
use crate::error::ActorError;
use crate::metrics::TopicCounters;

/// A unit of computation ticked at a fixed rate by the scheduler.
///
/// `new` only declares ports and checks the config: `ambit check` calls it with
/// unconnected ports to learn every port's type, so it must have no side effects.
/// Sockets, files and threads are opened in `start`. `tick` must not block, sleep,
/// lock or allocate.
pub trait Actor: Sized + 'static {
    /// Registry name, `family.kind` (e.g. `core.counter`).
    const KIND: &'static str;
    /// The actor's `config` table; use `#[serde(deny_unknown_fields)]`, and give every
    /// field a default or make it required explicitly.
    type Config: DeserializeOwned;
    /// Declares ports and validates the config.
    fn new(config: Self::Config, ports: &mut Ports) -> Result<Self, ActorError>;
    /// Opens external resources; called once before the first tick of a real run.
    fn start(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        Ok(())
    }
    /// One period of work.
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError>;
    /// Called once after the last tick (clean stop).
    fn stop(&mut self, _ctx: &mut Context) {}
    /// Results merged into the report's `results` object (an object whose keys are
    /// result names, e.g. `{"balance": {...}}`).
    fn results(&self) -> Option<serde_json::Value> {
        None
    }
}

/// Object-safe face of [`Actor`] that the scheduler drives.
pub trait DynActor {
    /// See [`Actor::start`].
    fn start(&mut self, ctx: &mut Context) -> Result<(), ActorError>;
    /// See [`Actor::tick`].
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError>;
    /// See [`Actor::stop`].
    fn stop(&mut self, ctx: &mut Context);
    /// See [`Actor::results`].
    fn results(&self) -> Option<serde_json::Value>;
}

impl<A: Actor> DynActor for A {
    fn start(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        Actor::start(self, ctx)
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        Actor::tick(self, ctx)
    }
    fn stop(&mut self, ctx: &mut Context) {
        Actor::stop(self, ctx)
    }
    fn results(&self) -> Option<serde_json::Value> {
        Actor::results(self)
    }
}

/// Per-tick view of the run that an actor sees.
pub struct Context<'a> {
    pub(crate) now_ns: u64,
    pub(crate) period_ns: u64,
    pub(crate) tick: u64,
    pub(crate) rng: &'a mut ChaCha8Rng,
    pub(crate) stop: &'a AtomicBool,
    pub(crate) safe: &'a AtomicBool,
    pub(crate) name: &'a str,
}

impl Context<'_> {
    /// The run's clock at this tick's release time, ns (monotonic or simulated).
    pub fn now_ns(&self) -> u64 {
        self.now_ns
    }
    /// The actor's period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }
    /// The actor's period, s.
    pub fn period_s(&self) -> f64 {
        self.period_ns as f64 * 1e-9
    }
    /// Index of this tick, from 0.
    pub fn tick_index(&self) -> u64 {
        self.tick
    }
    /// The actor's own random stream, seeded from the run seed and the actor's name.
    pub fn rng(&mut self) -> &mut ChaCha8Rng {
        self.rng
    }
    /// The actor's name in the manifest.
    pub fn name(&self) -> &str {
        self.name
    }
    /// Whether the run is in safe mode: the walk stands still and the balancer holds a
    /// stable double-support stance; other actors may degrade as they see fit.
    pub fn safe_mode(&self) -> bool {
        self.safe.load(Ordering::Relaxed)
    }

    /// Puts the run (this process) in safe mode, e.g. a watchdog that sees stale inputs.
    pub fn enter_safe_mode(&self) {
        self.safe.store(true, Ordering::Relaxed);
    }

    /// Ends the run (every thread of this process) after this tick, e.g. a task whose
    /// episodes are done.
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// Direction of a port.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// The actor writes the topic.
    Publish,
    /// The actor reads the topic.
    Subscribe,
}

/// A port an actor declared, as `ambit check` sees it.
#[derive(Debug, Clone)]
pub struct PortDecl {
    /// Actor-local port name.
    pub port: String,
    /// Bus topic it maps to.
    pub topic: String,
    /// Payload type name.
    pub type_name: &'static str,
    /// Payload size, bytes.
    pub size: usize,
    /// Publish or subscribe.
    pub direction: Direction,
}

/// The setup handle an actor declares its ports through.
///
/// The manifest's `publish`/`subscribe` maps rename ports to topics; a port the manifest
/// does not map uses its own name as the topic.
pub struct Ports<'a> {
    pub(crate) bus: Option<&'a Bus>,
    pub(crate) publish_map: &'a BTreeMap<String, String>,
    pub(crate) subscribe_map: &'a BTreeMap<String, String>,
    pub(crate) limits: &'a dyn Fn(&str) -> TopicLimits,
    pub(crate) clock: Rc<Cell<u64>>,
    pub(crate) declared: Vec<PortDecl>,
    pub(crate) counters: Vec<Rc<TopicCounters>>,
    pub(crate) recorder: Option<&'a crate::recorder::RecordingHub>,
    pub(crate) base_dir: Option<&'a std::path::Path>,
}

impl<'a> Ports<'a> {
    /// Ports for an actor outside any manifest (tests, benches, embedding): ports map to
    /// topics of their own name with default limits.
    pub fn standalone(
        bus: Option<&'a Bus>,
        publish_map: &'a BTreeMap<String, String>,
        subscribe_map: &'a BTreeMap<String, String>,
        limits: &'a dyn Fn(&str) -> TopicLimits,
        clock: Rc<Cell<u64>>,
    ) -> Self {
        Self {
            bus,
            publish_map,
            subscribe_map,
            limits,
            clock,
            declared: Vec::new(),
            counters: Vec::new(),
            recorder: None,
            base_dir: None,
        }
    }

    /// Relative file paths of this actor's config resolve against `dir` (the
    /// manifest's [`base_dir`](crate::Manifest::base_dir)).
    pub fn set_base_dir(&mut self, dir: &'a std::path::Path) {
        self.base_dir = Some(dir);
    }

    /// A file path from the actor's config: absolute as given, relative against the
    /// manifest's directory (or the working directory for an actor outside a manifest).
    pub fn resolve(&self, path: impl AsRef<std::path::Path>) -> std::path::PathBuf {
        let p = path.as_ref();
        match self.base_dir {
            Some(dir) if p.is_relative() => dir.join(p),
            _ => p.to_path_buf(),
        }
    }

    /// Maps `port` to its topic, records the declaration, and makes its counters.
    fn declare<T: Message>(
        &mut self,
        port: &str,
        direction: Direction,
    ) -> (String, Rc<TopicCounters>) {
        self.declare_named(port, direction, T::TYPE_NAME, core::mem::size_of::<T>())
    }

    fn declare_named(
        &mut self,
        port: &str,
        direction: Direction,
        type_name: &'static str,
        size: usize,
    ) -> (String, Rc<TopicCounters>) {
        let map = match direction {
            Direction::Publish => self.publish_map,
            Direction::Subscribe => self.subscribe_map,
        };
        let topic = map.get(port).cloned().unwrap_or_else(|| port.to_string());
        self.declared.push(PortDecl {
            port: port.to_string(),
            topic: topic.clone(),
            type_name,
            size,
            direction,
        });
        let c = Rc::new(TopicCounters {
            topic: topic.clone(),
            type_name,
            ..Default::default()
        });
        self.counters.push(c.clone());
        (topic, c)
    }

    /// Declares a port that another process opens (a Python actor's): its type is known
    /// by name only, and no bus port is created here. Counters are made as for any port.
    pub fn declare_typed(
        &mut self,
        port: &str,
        direction: Direction,
        type_name: &'static str,
        size: usize,
    ) {
        self.declare_named(port, direction, type_name, size);
    }

    /// Declares a publisher port of type `T`.
    pub fn publish<T: Message>(&mut self, port: &str) -> Result<Pub<T>, ActorError> {
        let (topic, counters) = self.declare::<T>(port, Direction::Publish);
        let Some(bus) = self.bus else {
            return Ok(Pub::dry(counters));
        };
        let mut p = bus
            .publisher::<T>(&topic, &(self.limits)(&topic), self.clock.clone(), counters)
            .map_err(|reason| ActorError::Port {
                port: port.to_string(),
                topic: topic.clone(),
                reason,
            })?;
        if let Some(tap) = self.recorder.and_then(|r| r.tap::<T>(&topic)) {
            p.set_tap(tap);
        }
        Ok(p)
    }

    /// Declares a subscriber port of type `T`.
    pub fn subscribe<T: Message>(&mut self, port: &str) -> Result<Sub<T>, ActorError> {
        let (topic, counters) = self.declare::<T>(port, Direction::Subscribe);
        let Some(bus) = self.bus else {
            return Ok(Sub::dry(counters));
        };
        bus.subscriber::<T>(&topic, &(self.limits)(&topic), counters)
            .map_err(|reason| ActorError::Port {
                port: port.to_string(),
                topic,
                reason,
            })
    }

    /// Declares a subscriber port of type `T` that the actor reads only when the
    /// manifest wires it (`subscribe = { port = "topic" }`): unwired, it opens no topic,
    /// is not reported, and never receives. For inputs a graph may leave out (an
    /// episode's restarts for a body that has none to reset, a simulator's truth).
    pub fn subscribe_if_wired<T: Message>(&mut self, port: &str) -> Result<Sub<T>, ActorError> {
        if self.subscribe_map.contains_key(port) {
            return self.subscribe(port);
        }
        Ok(Sub::dry(Rc::new(TopicCounters {
            topic: port.to_string(),
            type_name: T::TYPE_NAME,
            ..Default::default()
        })))
    }

    /// Records the samples of every publisher declared from now on into `hub`.
    pub fn record_into(&mut self, hub: &'a crate::recorder::RecordingHub) {
        self.recorder = Some(hub);
    }

    /// The ports declared so far.
    pub fn declared(&self) -> &[PortDecl] {
        &self.declared
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ambit_schemas::TaskEpisode;

    #[test]
    fn an_unwired_optional_port_opens_no_topic_and_a_wired_one_receives() {
        let domain = crate::launcher::fresh_domain();
        let bus = Bus::new(&domain, "optional-ports").expect("a bus");
        let topic = |t: &str| BTreeMap::from([(t.to_string(), "task/episode".to_string())]);
        let (publish, subscribe) = (topic("out"), topic("wired"));
        let limits = |_: &str| TopicLimits::default();
        let mut ports = Ports::standalone(
            Some(&bus),
            &publish,
            &subscribe,
            &limits,
            Rc::new(Cell::new(1)),
        );
        let mut unwired = ports.subscribe_if_wired::<TaskEpisode>("episode").unwrap();
        let mut wired = ports.subscribe_if_wired::<TaskEpisode>("wired").unwrap();
        let mut out = ports.publish::<TaskEpisode>("out").unwrap();
        // A bare-named topic, the one an unwired `subscribe` would have opened.
        let mut bare = ports.publish::<TaskEpisode>("episode").unwrap();
        let ports_declared: Vec<_> = ports.declared().iter().map(|d| d.port.as_str()).collect();
        assert_eq!(ports_declared, ["wired", "out", "episode"]);
        assert_eq!(ports.declared()[2].direction, Direction::Publish);
        out.publish_with(|e| e.phase = TaskEpisode::START).unwrap();
        bare.publish_with(|e| e.phase = TaskEpisode::START).unwrap();
        assert!(wired.latest().unwrap().is_some_and(|e| e.is_start()));
        assert!(unwired.latest().unwrap().is_none());
    }
}
