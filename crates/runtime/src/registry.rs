//! Actor kinds by name, so a manifest can say `kind = "core.relay"`.

use std::collections::BTreeMap;

use crate::actor::{Actor, DynActor, Ports};
use crate::error::ActorError;

/// Builds an actor of one kind from its `config` table.
pub type Factory = fn(toml::Value, &mut Ports) -> Result<Box<dyn DynActor>, ActorError>;

/// The actor kinds a run can instantiate.
#[derive(Default, Clone)]
pub struct Registry {
    kinds: BTreeMap<&'static str, Factory>,
}

fn build<A: Actor>(
    config: toml::Value,
    ports: &mut Ports,
) -> Result<Box<dyn DynActor>, ActorError> {
    let config: A::Config = serde::Deserialize::deserialize(config)
        .map_err(|e: toml::de::Error| ActorError::Config(e.message().to_string()))?;
    Ok(Box::new(A::new(config, ports)?))
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds actor type `A` under `A::KIND` (a later registration of the same kind wins).
    pub fn register<A: Actor>(&mut self) -> &mut Self {
        self.kinds.insert(A::KIND, build::<A>);
        self
    }

    /// The factory for `kind`.
    pub fn get(&self, kind: &str) -> Option<Factory> {
        self.kinds.get(kind).copied()
    }

    /// All registered kinds, sorted.
    pub fn kinds(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.kinds.keys().copied()
    }
}
