//! `bridge.zenoh`: forwards chosen topics between the local iceoryx2 bus and Zenoh key
//! expressions `ambit/<domain>/<topic>`, so runtimes on different hosts share topics.
//!
//! Where things are:
//! - [`config`]: [`BridgeConfig`] (mode, endpoints, exported/imported topics), its checks
//!   and the Zenoh configuration it builds.
//! - [`tag`]: [`WireTag`], the attachment every sample carries (type name, layout hash,
//!   origin), and [`Refusal`], why a receiver refuses a sample.
//! - [`seq`]: [`SeqTracker`], loss and restart detection from header sequence numbers.
//! - [`link`]: [`ZenohLink`] (one Zenoh session), [`Exporter`] and [`Importer`] (byte
//!   level, lock-free handoff from Zenoh's threads to the tick).
//! - [`lane`]: typed lanes, one per bridged topic (a bus port plus an exporter/importer).
//! - [`actor`]: [`ZenohBridge`], the actor that ticks the lanes.
//! - [`router`]: [`ZenohRouter`], a Zenoh router from the crate itself, for `client`
//!   mode bridges where no `zenohd` is installed.
//!
//! Payloads travel as their C layout bytes ([`ambit_schemas::wire`]) and keep the
//! sender's header `seq` ([`ambit_runtime::Pub::forward`]), so subscribers on the
//! receiving host count loss end to end; a sample the bridge
//! imported is never exported back (a topic is either exported or imported by a bridge,
//! exporters do not deliver to their own session, and receivers drop their own origin).
//!
//! Everything is behind the feature `zenoh` (Zenoh roughly doubles the build), so
//! `cargo test --workspace` builds this crate empty; `.ci/run` builds it with the feature.
#![cfg(feature = "zenoh")]

pub mod actor;
pub mod config;
pub mod lane;
pub mod link;
pub mod router;
pub mod seq;
pub mod tag;

pub use actor::ZenohBridge;
pub use config::{BridgeConfig, BridgeMode, TopicSpec};
pub use link::{Exporter, ImportStats, Importer, ZenohLink};
pub use router::ZenohRouter;
pub use seq::SeqTracker;
pub use tag::{Refusal, WireTag};

/// Errors of the bridge outside a tick (config, session, declarations).
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// The config is invalid.
    #[error("bridge.zenoh config: {0}")]
    Config(String),
    /// Zenoh refused something (session, publisher, subscriber, put).
    #[error("zenoh: {what}: {reason}")]
    Zenoh {
        /// What the bridge was doing.
        what: String,
        /// Zenoh's error.
        reason: String,
    },
}

/// The Zenoh key expression of a topic: `ambit/<domain>/<topic>`.
pub fn key_expr(domain: &str, topic: &str) -> String {
    format!("ambit/{domain}/{topic}")
}
