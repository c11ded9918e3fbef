//! Heap operations per actor tick, counted only where a test or a bench asks for it.
//!
//! The runtime installs no allocator. A binary that counts allocations (a test's or the
//! lab's counting global allocator) hands the scheduler a function that reads its running
//! totals; the scheduler then reads it around every tick and credits the difference to
//! the actor, and what the run loop allocates outside ticks to itself. Without a probe
//! (the `ambit` binary) nothing is read and the reports carry no counts.
//!
//! A [`HeapWindow`] names the steady state: the cycles after a warm-up. The scheduler
//! counts the window's operations apart (`heap_window` in the reports) and raises
//! [`in_window`] while it runs, so a counting allocator can take a backtrace of any
//! operation there. Child processes of a run get the window through
//! [`WINDOW_ENV`].
//!
//! A probe should return the calling thread's totals (`ambit_testkit::heap`'s does):
//! the split is then exact whatever other threads (several scheduler threads, a
//! WebSocket client's thread, an actor's I/O thread) do meanwhile. A probe of the
//! process's totals makes each count an upper bound.

use std::cell::Cell;
use std::ops::{AddAssign, Sub};
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

/// Heap allocations (reallocations included) and frees.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct HeapCounts {
    /// Allocations and reallocations.
    pub allocations: u64,
    /// Frees.
    pub frees: u64,
}

impl AddAssign for HeapCounts {
    fn add_assign(&mut self, o: Self) {
        self.allocations += o.allocations;
        self.frees += o.frees;
    }
}

impl Sub for HeapCounts {
    type Output = HeapCounts;
    /// The operations between two readings (`self` the later one).
    fn sub(self, o: Self) -> HeapCounts {
        HeapCounts {
            allocations: self.allocations.saturating_sub(o.allocations),
            frees: self.frees.saturating_sub(o.frees),
        }
    }
}

/// Reads the running totals of a counting allocator.
pub type HeapCounter = fn() -> HeapCounts;

static COUNTER: OnceLock<HeapCounter> = OnceLock::new();

/// Makes every scheduler of this process count heap operations per tick with `counter`.
/// Returns `false` if a counter was installed before (the first one stays).
pub fn install(counter: HeapCounter) -> bool {
    COUNTER.set(counter).is_ok()
}

/// The counter's totals now, if one is installed.
pub fn read() -> Option<HeapCounts> {
    COUNTER.get().map(|f| f())
}

/// The environment variable that hands a [`HeapWindow`] to child processes
/// (`WARMUP+CYCLES`, e.g. `500+10000`).
pub const WINDOW_ENV: &str = "AMBIT_HEAP_WINDOW";

/// The steady-state cycles of a run: `cycles` cycles after the first `warmup` (cycle
/// numbers of the run's own clock, counted from cycle 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct HeapWindow {
    /// Cycles before the window (set-up, first connections, first episode).
    pub warmup: u64,
    /// Cycles in the window.
    pub cycles: u64,
}

impl HeapWindow {
    /// Whether cycle `c` is in the window.
    pub fn contains(&self, c: u64) -> bool {
        c >= self.warmup && c - self.warmup < self.cycles
    }

    /// Reads `WARMUP+CYCLES`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let bad = || format!("heap window `{s}`: expected WARMUP+CYCLES, e.g. 500+10000");
        let (w, c) = s.split_once('+').ok_or_else(bad)?;
        Ok(Self {
            warmup: w.trim().parse().map_err(|_| bad())?,
            cycles: c.trim().parse().map_err(|_| bad())?,
        })
    }
}

impl std::fmt::Display for HeapWindow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}+{}", self.warmup, self.cycles)
    }
}

static WINDOW: OnceLock<Option<HeapWindow>> = OnceLock::new();

thread_local! {
    // Whether this thread is a scheduler loop inside its window (const-initialised, no
    // destructor: an allocator may read it).
    static IN_WINDOW: Cell<bool> = const { Cell::new(false) };
}

/// Sets this process's window. Returns `false` if one was set (or read from
/// [`WINDOW_ENV`]) before.
pub fn set_window(w: HeapWindow) -> bool {
    WINDOW.set(Some(w)).is_ok()
}

/// This process's window: the one set, else [`WINDOW_ENV`]'s (a malformed value is
/// logged and ignored: it only narrows what a test counts), else none. Only
/// meaningful with a probe installed.
pub fn window() -> Option<HeapWindow> {
    *WINDOW.get_or_init(|| {
        let v = std::env::var(WINDOW_ENV).ok()?;
        HeapWindow::parse(&v)
            .map_err(|e| tracing::error!("{WINDOW_ENV}: {e}"))
            .ok()
    })
}

/// Whether this thread is a scheduler loop inside its window now: a counting
/// allocator checks it to take a backtrace of an operation there (other threads'
/// operations are not a tick's).
pub fn in_window() -> bool {
    IN_WINDOW.try_with(Cell::get).unwrap_or(false)
}

/// Where a scheduler loop's time went in its window: the steady state's cost without the
/// run's set-up and teardown, for benches that compare it with a baseline. Summed over
/// the loops (threads, processes) of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct WindowTime {
    /// CPU time of the loop's thread (ticks and the loop around them), ns.
    pub cpu_ns: u64,
    /// CLOCK_MONOTONIC time from entering the window to leaving it, ns.
    pub wall_ns: u64,
    /// The ticks' own durations on CLOCK_MONOTONIC (as `tick_ns` measures them), summed,
    /// ns: `wall_ns - ticks_ns` is the loop outside its ticks (and, on the real clock,
    /// its sleeps).
    pub ticks_ns: u64,
}

impl AddAssign for WindowTime {
    fn add_assign(&mut self, o: Self) {
        self.cpu_ns += o.cpu_ns;
        self.wall_ns += o.wall_ns;
        self.ticks_ns += o.ticks_ns;
    }
}

/// One scheduler loop's window: when it is inside, what the process's heap did there,
/// and where the loop's time went ([`WindowTime`]).
pub(crate) struct LoopWindow {
    window: Option<HeapWindow>,
    inside: bool,
    at_entry: Option<HeapCounts>,
    seen: Option<HeapCounts>,
    /// Thread CPU and monotonic time at entry, ns.
    entry_ns: (u64, u64),
    ticks_ns: u64,
    time: Option<WindowTime>,
}

impl LoopWindow {
    /// The process's window, if a probe counts.
    pub(crate) fn new() -> Self {
        Self {
            window: read().and(window()),
            inside: false,
            at_entry: None,
            seen: None,
            entry_ns: (0, 0),
            ticks_ns: 0,
            time: None,
        }
    }

    /// At the start of cycle `c`: enters or leaves the window.
    pub(crate) fn cycle(&mut self, c: u64) {
        if let Some(w) = self.window
            && w.contains(c) != self.inside
        {
            self.toggle();
        }
    }

    fn toggle(&mut self) {
        self.inside = !self.inside;
        let now = read();
        let (cpu, wall) = (crate::clock::thread_cpu_ns(), crate::clock::mono_ns());
        if self.inside {
            IN_WINDOW.with(|w| w.set(true));
            self.at_entry = now;
            self.entry_ns = (cpu, wall);
        } else {
            self.seen = self.at_entry.zip(now).map(|(a, b)| b - a);
            self.time = Some(WindowTime {
                cpu_ns: cpu.saturating_sub(self.entry_ns.0),
                wall_ns: wall.saturating_sub(self.entry_ns.1),
                ticks_ns: self.ticks_ns,
            });
            IN_WINDOW.with(|w| w.set(false));
        }
    }

    /// A tick of `ns` (CLOCK_MONOTONIC) ended: counted when inside the window.
    pub(crate) fn ticked(&mut self, ns: u64) {
        if self.inside {
            self.ticks_ns += ns;
        }
    }

    /// Whether the loop is inside its window now.
    pub(crate) fn inside(&self) -> bool {
        self.inside
    }

    /// At the loop's end (leaving the window if the run ended in it): the heap
    /// operations in the window, `None` if it was never entered.
    pub(crate) fn finish(&mut self) -> Option<HeapCounts> {
        if self.inside {
            self.toggle();
        }
        self.seen
    }

    /// After [`Self::finish`]: where the loop's time went in the window (`None` if it
    /// was never entered).
    pub(crate) fn time(&self) -> Option<WindowTime> {
        self.time
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_parse_and_contain_their_cycles() {
        let w = HeapWindow::parse("500+10000").unwrap();
        assert_eq!(
            w,
            HeapWindow {
                warmup: 500,
                cycles: 10_000
            }
        );
        assert_eq!(w.to_string(), "500+10000");
        assert!(!w.contains(499) && w.contains(500) && w.contains(10_499));
        assert!(!w.contains(10_500));
        for bad in ["", "500", "a+1", "1+", "+1", "1+2+3"] {
            assert!(
                HeapWindow::parse(bad)
                    .unwrap_err()
                    .contains("WARMUP+CYCLES"),
                "{bad}"
            );
        }
    }

    #[test]
    fn differences_never_underflow() {
        let a = HeapCounts {
            allocations: 5,
            frees: 3,
        };
        let b = HeapCounts {
            allocations: 7,
            frees: 3,
        };
        assert_eq!(
            b - a,
            HeapCounts {
                allocations: 2,
                frees: 0
            }
        );
        assert_eq!(a - b, HeapCounts::default());
        let mut s = a;
        s += b;
        assert_eq!((s.allocations, s.frees), (12, 6));
    }
}
