//! # ambit-runtime
//!
//! Runs actors from a TOML manifest on a fixed-rate, lock-free scheduler over a
//! zero-copy iceoryx2 bus.
//!
//! Where things are:
//! - [`actor`]: the [`Actor`] trait, [`Ports`] (declare typed ports), [`Context`] (per tick).
//! - [`bus`]: iceoryx2 services `ambit/<domain>/<topic>`, typed [`Pub`]/[`Sub`] ports.
//! - [`registry`]: actor kinds by name.
//! - [`manifest`]: TOML parsing and `ambit check` diagnostics (file:line:column + hint).
//! - [`scheduler`]: the release table and the run loop (real or sim clock); the loop is
//!   `scheduler/run_loop.rs`.
//! - [`launcher`]: process groups as child processes, shared start time, merged report.
//! - [`children`]: spawning, watching and restarting child processes.
//! - [`metrics`]: histograms, counters and the JSON run report; [`heap_probe`]: heap
//!   operations per tick, when a test or bench installs a counting allocator.
//! - [`live_metrics`]: the once-a-second `_metrics/<process>` topic `ambit top` reads.
//! - [`recorder`]: MCAP recording through lock-free per-port queues and a writer thread
//!   (`recorder/write.rs`: the MCAP sink and that thread; `recorder/read.rs`: reading back).
//! - [`python`]: `kind = "python"`, an actor ticked in a supervised Python process
//!   (`python/ambit` is its side).
//! - [`supervisor`]: restart with backoff, give-up and deadline-miss policies.
//! - [`watchdog`]: safe mode on consecutive deadline misses or stale inputs.
//! - [`tick_panics`]: a tick's panic is logged in one line (no backtrace on the
//!   scheduler thread).
//! - [`replay`]: republishing MCAP recordings (`core.replay` in `replay/replay_actor.rs`,
//!   `--replay F --replace A` in `replay/replace.rs`).
//! - [`clock`], [`signals`]: CLOCK_MONOTONIC, absolute sleeps, RT knobs, SIGINT/SIGTERM.

pub mod actor;
pub mod bus;
pub mod children;
pub mod clock;
pub mod error;
pub mod heap_probe;
pub mod launcher;
pub mod live_metrics;
pub mod manifest;
pub mod metrics;
pub mod python;
pub mod recorder;
pub mod registry;
pub mod replay;
pub mod scheduler;
pub mod signals;
pub mod supervisor;
pub mod tick_panics;
pub mod watchdog;

pub use actor::{Actor, Context, Direction, DynActor, PortDecl, Ports};
pub use bus::{Bus, Overflow, Pub, Sub, TopicLimits};
pub use error::{ActorError, RunError};
pub use manifest::{CheckedManifest, ClockKind, Diagnostic, Diagnostics, Manifest};
pub use metrics::RunReport;
pub use registry::Registry;
