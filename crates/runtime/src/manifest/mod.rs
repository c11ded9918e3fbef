//! The TOML manifest: `[runtime]`, `[[topic]]` limits and `[[actor]]` tables, parsed
//! with spans so that every problem is reported at its file:line:column with a hint.
//!
//! - [`parse`](self::parse): syntax, fields, units, rates.
//! - `python`: `kind = "python"`: `path`, `class`, `python` and typed ports, checked
//!   without starting the interpreter.
//! - `watchdog`: the `watchdog` field of an actor (misses, input ages, inputs).
//! - [`check`](self::check): what needs the registry: kinds, configs, port types,
//!   publisher counts, cycles; and the topological order the scheduler uses.

mod check;
mod diag;
mod expand;
mod parse;
mod ports;
mod python;
mod watchdog;

use std::collections::{BTreeMap, BTreeSet};
use std::ops::Range;

pub use check::{CheckedManifest, PortBinding};
pub use diag::{Diagnostic, Diagnostics};
pub use parse::parse_duration;
pub use python::{PYTHON_KIND, PortType, PythonSpec, schema_type, top_level_classes};

use crate::bus::TopicLimits;

/// Which clock drives the schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClockKind {
    /// CLOCK_MONOTONIC, absolute deadlines, sleep then spin.
    Real,
    /// Simulated: the same schedule, no sleeping, time advances by the schedule.
    Sim,
}

impl ClockKind {
    /// `real` or `sim`.
    pub fn as_str(self) -> &'static str {
        match self {
            ClockKind::Real => "real",
            ClockKind::Sim => "sim",
        }
    }
}

/// Real-time options (applied when the OS allows; a warning otherwise).
#[derive(Debug, Clone, Default)]
pub struct RealtimeSpec {
    /// SCHED_FIFO priority (1..=99) for scheduler threads.
    pub fifo_priority: Option<i32>,
    /// CPUs to pin scheduler threads to.
    pub cpus: Vec<usize>,
}

/// The `[runtime]` table.
#[derive(Debug, Clone)]
pub struct RuntimeSpec {
    /// Major cycle, ns: the schedule repeats every cycle.
    pub cycle_ns: u64,
    /// Clock kind.
    pub clock: ClockKind,
    /// Run length on the run's clock, ns (`None`: until SIGINT/SIGTERM or a stop request).
    pub duration_ns: Option<u64>,
    /// Seed for every actor's random stream.
    pub seed: u64,
    /// Bus domain (`None`: a fresh per-run domain).
    pub domain: Option<String>,
    /// How long before a release the scheduler stops sleeping and spins, ns.
    pub spin_ns: u64,
    /// Real-time options.
    pub realtime: RealtimeSpec,
    /// `base_dir`: where relative file paths in actor configs resolve (relative to the
    /// manifest's directory); `None`: the manifest's directory itself.
    pub base_dir: Option<String>,
}

/// One `[[actor]]` table.
#[derive(Debug, Clone)]
pub struct ActorSpec {
    /// Unique name.
    pub name: String,
    /// Registry kind.
    pub kind: String,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Period, ns (rounded).
    pub period_ns: u64,
    /// Ticks per major cycle (>= 1).
    pub ticks_per_cycle: u32,
    /// Ticks once every this many cycles (>= 1; > 1 only when `ticks_per_cycle` is 1).
    pub every_cycles: u32,
    /// Process group (`main` runs in the launcher).
    pub process: String,
    /// Scheduler thread within the process (default `main`); actors of one thread run
    /// in topological order, threads run side by side (real clock only).
    pub thread: String,
    /// A tick must finish within this time after its release, ns (default: the period).
    pub deadline_ns: u64,
    /// Restart, give-up and deadline-miss policies.
    pub supervision: crate::supervisor::Supervision,
    /// Safe mode on consecutive deadline misses or stale inputs (`watchdog` table).
    pub watchdog: Option<crate::watchdog::WatchdogSpec>,
    /// Port -> topic for publishers.
    pub publish: BTreeMap<String, String>,
    /// Port -> topic for subscribers.
    pub subscribe: BTreeMap<String, String>,
    /// Subscriber ports that close a loop: they read the previous cycle's sample and are
    /// left out of the topological order.
    pub feedback: BTreeSet<String>,
    /// The `config` table.
    pub config: toml::Value,
    /// The file, class, interpreter and port types of a `kind = "python"` actor.
    pub python: Option<PythonSpec>,
    pub(crate) span: Range<usize>,
    pub(crate) kind_span: Range<usize>,
    pub(crate) config_span: Option<Range<usize>>,
    pub(crate) port_spans: BTreeMap<String, Range<usize>>,
}

/// A parsed manifest (syntax and units checked; kinds and types not yet).
#[derive(Debug, Clone)]
pub struct Manifest {
    /// Path as given.
    pub file: String,
    /// Source text (kept for diagnostics).
    pub text: String,
    /// The `[runtime]` table.
    pub runtime: RuntimeSpec,
    /// Explicit topic limits.
    pub topics: BTreeMap<String, (TopicLimits, Range<usize>)>,
    /// Actors in manifest order.
    pub actors: Vec<ActorSpec>,
}

impl Manifest {
    /// Parses manifest text; `file` is used in diagnostics. Refuses the manifest on any
    /// problem of its own (every one found); [`CheckedManifest::parse`] also runs the
    /// registry checks in the same pass.
    pub fn parse(file: &str, text: &str) -> Result<Self, Diagnostics> {
        match parse::parse(file, text).map_err(Diagnostics)? {
            (m, d) if d.is_empty() => Ok(m),
            (_, d) => Err(Diagnostics(d)),
        }
    }

    /// Reads a manifest file's text; the diagnostic names the file when it cannot.
    fn read(path: &std::path::Path) -> Result<(String, String), Diagnostics> {
        let file = path.display().to_string();
        match std::fs::read_to_string(path) {
            Ok(text) => Ok((file, text)),
            Err(e) => Err(Diagnostics(vec![Diagnostic {
                file,
                line: 1,
                column: 1,
                message: format!("cannot read the manifest: {e}"),
                hint: "check the path (manifests live in manifests/)".into(),
            }])),
        }
    }

    /// The directory that relative file paths in actor configs (FIS files, URDFs,
    /// recordings, checkpoints) resolve against: `[runtime] base_dir`, itself relative
    /// to the manifest's directory, else the manifest's directory. A manifest parsed from
    /// text resolves against the directory of the name it was given (`manifests/x.toml`
    /// -> `manifests/`, relative to the working directory).
    pub fn base_dir(&self) -> std::path::PathBuf {
        let own = std::path::Path::new(&self.file)
            .parent()
            .unwrap_or(std::path::Path::new(""));
        match &self.runtime.base_dir {
            Some(d) => own.join(d),
            None => own.to_path_buf(),
        }
    }

    /// Reads and parses a manifest file.
    pub fn load(path: &std::path::Path) -> Result<Self, Diagnostics> {
        let (file, text) = Self::read(path)?;
        Self::parse(&file, &text)
    }

    /// The limits of `topic` (its `[[topic]]` table or the defaults).
    pub fn limits(&self, topic: &str) -> TopicLimits {
        self.topics.get(topic).map(|(l, _)| *l).unwrap_or_default()
    }

    /// Process groups in first-appearance order, `main` first.
    pub fn processes(&self) -> Vec<String> {
        let mut v = vec!["main".to_string()];
        for a in &self.actors {
            if !v.contains(&a.process) {
                v.push(a.process.clone());
            }
        }
        v
    }
}
