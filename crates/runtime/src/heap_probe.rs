//! Heap operations per actor tick, counted only where a test or a bench asks for it.
//!
//! The runtime installs no allocator. A binary that counts allocations (a test's or the
//! lab's counting global allocator) hands the scheduler a function that reads its running
//! totals; the scheduler then reads it around every tick and credits the difference to
//! the actor, and what the run loop allocates outside ticks to itself. Without a probe
//! (the `ambit` binary) nothing is read and the reports carry no counts.
//!
//! The totals a probe returns are the process's unless the allocator counts per thread:
//! with one scheduler thread and no other thread allocating meanwhile (the sim clock's
//! case) the split is exact; with several threads it is an upper bound per actor.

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

#[cfg(test)]
mod tests {
    use super::*;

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
