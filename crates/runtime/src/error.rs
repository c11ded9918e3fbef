//! Errors of the runtime's library surface.

use thiserror::Error;

/// An error raised by an actor (construction, start or tick) or by one of its ports.
#[derive(Debug, Error)]
pub enum ActorError {
    /// The actor's `config` table does not fit its config type.
    #[error("invalid config: {0}")]
    Config(String),
    /// A port could not be created or used.
    #[error("port `{port}` (topic `{topic}`): {reason}")]
    Port {
        /// The actor-local port name.
        port: String,
        /// The bus topic it maps to.
        topic: String,
        /// What went wrong, with the fix where known.
        reason: String,
    },
    /// Input that the actor refuses (NaN, out of range, malformed), naming the field.
    #[error("bad input: {0}")]
    Input(String),
    /// An I/O failure (socket, file) while starting or ticking.
    #[error("io: {0}")]
    Io(#[from] std::io::Error),
    /// Any other failure, described.
    #[error("{0}")]
    Other(String),
}

impl ActorError {
    /// Shorthand for [`ActorError::Other`].
    pub fn other(msg: impl Into<String>) -> Self {
        ActorError::Other(msg.into())
    }
}

/// Errors of the run as a whole: launching processes, creating nodes, signals.
#[derive(Debug, Error)]
pub enum RunError {
    /// The manifest did not pass `ambit check`; the diagnostics are formatted.
    #[error("{0}")]
    Manifest(String),
    /// An actor failed to construct, start or tick.
    #[error("actor `{actor}`: {source}")]
    Actor {
        /// Actor name from the manifest.
        actor: String,
        /// The underlying error.
        #[source]
        source: ActorError,
    },
    /// An actor missed its deadline under `on_miss = "stop"`.
    #[error("actor `{actor}` missed its deadline by {late_ns} ns (on_miss = \"stop\")")]
    Deadline {
        /// Actor name.
        actor: String,
        /// How late, ns.
        late_ns: u64,
    },
    /// The bus (iceoryx2) refused an operation.
    #[error("bus: {0}")]
    Bus(String),
    /// A child process could not be spawned or reported a failure.
    #[error("process `{name}`: {reason}")]
    Process {
        /// Process group name.
        name: String,
        /// What happened.
        reason: String,
    },
    /// I/O error (report file, child pipes).
    #[error("io: {0}")]
    Io(#[from] std::io::Error),
}
