//! Run metrics: per-actor tick and start-jitter histograms, per-topic counters, and the
//! JSON report that `ambit run --report FILE` writes.

use std::cell::Cell;

use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

/// Counters of one port's topic. Shared (`Rc`) between the port and the run's report.
#[derive(Debug, Default)]
pub struct TopicCounters {
    /// Topic name (without the `ambit/<domain>/` prefix).
    pub topic: String,
    /// Payload type name.
    pub type_name: &'static str,
    /// Samples sent by publishers in this process.
    pub published: Cell<u64>,
    /// Samples received by subscribers in this process.
    pub received: Cell<u64>,
    /// Samples detected as lost (gaps in header sequence numbers) by subscribers here.
    pub lost: Cell<u64>,
    /// Newest header `stamp_ns` a subscriber here received, ns on the run's clock (the
    /// watchdog judges staleness from it).
    pub last_stamp_ns: Cell<Option<u64>>,
}

/// Latency/jitter summary, ns.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
pub struct Quantiles {
    /// Median, ns.
    pub p50: u64,
    /// 99th percentile, ns.
    pub p99: u64,
    /// Maximum, ns.
    pub max: u64,
}

impl Quantiles {
    /// Summary of a histogram (zeros when empty).
    pub fn of(h: &Histogram<u64>) -> Self {
        if h.is_empty() {
            return Self::default();
        }
        Self {
            p50: h.value_at_quantile(0.5),
            p99: h.value_at_quantile(0.99),
            max: h.max(),
        }
    }
}

/// A histogram of ns values from 1 ns to 100 s at 3 significant digits. Recording
/// never allocates (values beyond the range are clamped).
pub fn ns_histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 100_000_000_000, 3).expect("static histogram bounds are valid")
}

/// Per-actor runtime statistics, owned by the scheduler thread.
pub struct ActorStats {
    /// Ticks run.
    pub ticks: u64,
    /// Deadline misses: ticks skipped because they would start after their deadline,
    /// plus ticks that finished after it.
    pub deadline_misses: u64,
    /// Tick durations, ns.
    pub tick_ns: Histogram<u64>,
    /// Start delay after the release time, ns.
    pub start_jitter_ns: Histogram<u64>,
    /// The first [`MAX_MISS_RECORDS`] misses, for tracing a stall to its moment.
    pub first_misses: Vec<MissRecord>,
    /// Heap operations inside this actor's ticks (counted only with a
    /// [`crate::heap_probe`] installed).
    pub heap: crate::heap_probe::HeapCounts,
    /// The part of `heap` inside the [`crate::heap_probe::HeapWindow`].
    pub heap_window: crate::heap_probe::HeapCounts,
}

/// Misses kept per actor with their time (preallocated: recording one never allocates).
pub const MAX_MISS_RECORDS: usize = 256;

impl ActorStats {
    /// Counts a miss and keeps its record while there is room.
    pub fn miss(&mut self, record: MissRecord) {
        self.deadline_misses += 1;
        if self.first_misses.len() < MAX_MISS_RECORDS {
            self.first_misses.push(record);
        }
    }
}

impl Default for ActorStats {
    fn default() -> Self {
        Self {
            ticks: 0,
            deadline_misses: 0,
            tick_ns: ns_histogram(),
            start_jitter_ns: ns_histogram(),
            first_misses: Vec::with_capacity(MAX_MISS_RECORDS),
            heap: Default::default(),
            heap_window: Default::default(),
        }
    }
}

/// One deadline miss: when (from the run's start) and by how much.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct MissRecord {
    /// Release time of the missed tick, ns after the run's start (cycle 0).
    pub release_ns: u64,
    /// How far past the deadline the tick would have started (`start`) or finished
    /// (`finish`), ns.
    pub late_ns: u64,
    /// `true`: the tick would have started after its deadline; `false`: it finished after it.
    pub late_start: bool,
}

/// One process of the run.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ProcessReport {
    /// Process group name from the manifest (`main` is the launcher).
    pub name: String,
    /// OS process id.
    pub pid: u32,
    /// How the process ended, when it did not end cleanly (e.g. "killed by signal 9").
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub failure: Option<String>,
    /// Times the process was restarted after dying.
    #[serde(default)]
    pub restarts: u32,
}

/// One actor's line in the report.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ActorReport {
    /// Actor name.
    pub name: String,
    /// Registered kind.
    pub kind: String,
    /// Process group.
    pub process: String,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Ticks run.
    pub ticks: u64,
    /// Deadline misses (skipped or overrun).
    pub deadline_misses: u64,
    /// Times the actor was rebuilt after a failure.
    #[serde(default)]
    pub restarts: u64,
    /// Tick duration, ns.
    pub tick_ns: Quantiles,
    /// Start jitter (start time minus release time), ns.
    pub start_jitter_ns: Quantiles,
    /// The first misses with their times (at most [`MAX_MISS_RECORDS`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub first_misses: Vec<MissRecord>,
    /// Heap operations inside this actor's ticks, when the run counted them (a test or
    /// bench installed a [`crate::heap_probe`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heap: Option<crate::heap_probe::HeapCounts>,
    /// The part of `heap` inside the run's [`crate::heap_probe::HeapWindow`] (the steady
    /// state after a warm-up), when the run counted with one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heap_window: Option<crate::heap_probe::HeapCounts>,
}

/// One topic's line in the report, summed over all processes.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct TopicReport {
    /// Topic name.
    pub name: String,
    /// Payload type name.
    #[serde(rename = "type")]
    pub type_name: String,
    /// Samples published.
    pub published: u64,
    /// Samples received (summed over subscribers).
    pub received: u64,
    /// Samples lost (summed over subscribers).
    pub lost: u64,
}

/// The run report (`--report FILE`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RunReport {
    /// Manifest path as given.
    pub manifest: String,
    /// `real` or `sim`.
    pub clock: String,
    /// Major cycle, ns.
    pub cycle_ns: u64,
    /// Run duration on the run's clock, ns.
    pub duration_ns: u64,
    /// Seed of the run.
    pub seed: u64,
    /// Processes of the run.
    pub processes: Vec<ProcessReport>,
    /// Actors, in manifest order.
    pub actors: Vec<ActorReport>,
    /// Topics, sorted by name.
    pub topics: Vec<TopicReport>,
    /// Results that actors contribute (e.g. `balance`, `come_to_me`).
    pub results: serde_json::Map<String, serde_json::Value>,
    /// Whether any process of the run entered safe mode.
    #[serde(default)]
    pub safe_mode: bool,
    /// The MCAP recording, when the run recorded.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub recording: Option<RecordingReport>,
    /// Release time of cycle 0 on CLOCK_MONOTONIC, ns (real clock; 0 on the sim clock):
    /// the origin of the `first_misses` times, to line them up with other clocks' logs.
    #[serde(default)]
    pub start_mono_ns: u64,
    /// Heap operations of the scheduler loops themselves, outside every tick, when the
    /// run counted them (see [`crate::heap_probe`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scheduler_heap: Option<crate::heap_probe::HeapCounts>,
    /// The part of `scheduler_heap` inside the run's [`crate::heap_probe::HeapWindow`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scheduler_heap_window: Option<crate::heap_probe::HeapCounts>,
    /// Where the run's scheduler loops spent that window (CPU, wall, their ticks; set-up
    /// and teardown left out), summed over threads and processes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_time: Option<crate::heap_probe::WindowTime>,
}

/// What the recorder wrote.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct RecordingReport {
    /// The MCAP file.
    pub file: String,
    /// Messages written.
    pub messages: u64,
    /// Samples dropped from the recording because the writer fell behind (never from the bus).
    pub dropped: u64,
}

/// The sum of two optional counts or times (`None` when neither side measured).
pub fn add_measured<T: std::ops::AddAssign>(a: Option<T>, b: Option<T>) -> Option<T> {
    match (a, b) {
        (Some(mut a), Some(b)) => {
            a += b;
            Some(a)
        }
        (a, b) => a.or(b),
    }
}

impl RunReport {
    /// Merges a child process's partial report into this one.
    pub fn merge(&mut self, other: RunReport) {
        self.actors.extend(other.actors);
        for t in other.topics {
            match self.topics.iter_mut().find(|x| x.name == t.name) {
                Some(x) => {
                    x.published += t.published;
                    x.received += t.received;
                    x.lost += t.lost;
                }
                None => self.topics.push(t),
            }
        }
        self.topics.sort_by(|a, b| a.name.cmp(&b.name));
        self.results.extend(other.results);
        self.safe_mode |= other.safe_mode;
        self.scheduler_heap = add_measured(self.scheduler_heap, other.scheduler_heap);
        self.scheduler_heap_window =
            add_measured(self.scheduler_heap_window, other.scheduler_heap_window);
        self.window_time = add_measured(self.window_time, other.window_time);
        if let Some(r) = other.recording {
            let mine = self.recording.get_or_insert_with(Default::default);
            mine.dropped += r.dropped;
            if mine.file.is_empty() {
                mine.file = r.file;
            }
        }
    }
}
