//! A counting global allocator that also traps: every heap operation is counted, and
//! the first few inside a scheduler's steady-state window
//! ([`ambit_runtime::heap_probe::in_window`]) keep a backtrace, so a test that finds
//! one can name the call site.
//!
//! The allocator is `tracking_allocator`'s (it runs the tracker with tracking suspended
//! on that thread, so taking a backtrace there does not recurse). A binary installs it:
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: ambit_testkit::heap::Allocator = ambit_testkit::heap::Allocator::system();
//! fn main() { ambit_testkit::heap::install(); /* ... */ }
//! ```
//!
//! Counts: an allocation is one allocation; a reallocation is one allocation and one
//! free (the wrapper does not forward `realloc`); a free of memory allocated before
//! [`install`] is not seen.

use std::backtrace::Backtrace;
use std::cell::Cell;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use ambit_runtime::heap_probe::{self, HeapCounts};
use tracking_allocator::{AllocationGroupId, AllocationRegistry, AllocationTracker};

/// The global allocator type to install with `#[global_allocator]`.
pub type Allocator = tracking_allocator::Allocator<std::alloc::System>;

/// Backtraces kept per process: the first operations in a window say where; more
/// would only repeat them.
pub const MAX_SITES: usize = 4;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
static FREES: AtomicU64 = AtomicU64::new(0);

thread_local! {
    // This thread's operations (const-initialised, no destructor: reading them in the
    // tracker neither allocates nor registers anything).
    static THREAD_ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    static THREAD_FREES: Cell<u64> = const { Cell::new(0) };
}

fn bump(c: &'static std::thread::LocalKey<Cell<u64>>) {
    // A thread being torn down has no thread-locals any more: then only the process's
    // totals see it.
    let _ = c.try_with(|n| n.set(n.get() + 1));
}
static TRAPPED: AtomicUsize = AtomicUsize::new(0);
static SITES: Mutex<Vec<String>> = Mutex::new(Vec::new());

struct Trap;

fn trap(what: &str, bytes: usize) {
    // Only a scheduler thread inside its window: what other threads do is not a tick's.
    if !heap_probe::in_window() || TRAPPED.fetch_add(1, Ordering::Relaxed) >= MAX_SITES {
        return;
    }
    let thread = std::thread::current();
    let site = format!(
        "{what} of {bytes} B on thread `{}` inside the heap window:\n{}",
        thread.name().unwrap_or("?"),
        Backtrace::force_capture()
    );
    SITES.lock().unwrap_or_else(|e| e.into_inner()).push(site);
}

impl AllocationTracker for Trap {
    fn allocated(&self, _addr: usize, size: usize, _wrapped: usize, _group: AllocationGroupId) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        bump(&THREAD_ALLOCATIONS);
        trap("allocation", size);
    }

    fn deallocated(
        &self,
        _addr: usize,
        size: usize,
        _wrapped: usize,
        _source: AllocationGroupId,
        _current: AllocationGroupId,
    ) {
        FREES.fetch_add(1, Ordering::Relaxed);
        bump(&THREAD_FREES);
        trap("free", size);
    }
}

/// Starts counting (call first thing in `main`, with [`Allocator`] installed) and hands
/// the scheduler the probe ([`heap_probe::install`]): this thread's counts, so a
/// scheduler thread's readings around a tick see that tick's operations and nothing
/// that another thread (a WebSocket client's, an I/O thread) does meanwhile.
/// Idempotent.
pub fn install() {
    if AllocationRegistry::set_global_tracker(Trap).is_ok() {
        AllocationRegistry::enable_tracking();
    }
    heap_probe::install(thread_totals);
}

/// This thread's running totals since [`install`].
pub fn thread_totals() -> HeapCounts {
    HeapCounts {
        allocations: THREAD_ALLOCATIONS.with(Cell::get),
        frees: THREAD_FREES.with(Cell::get),
    }
}

/// The process's running totals since [`install`] (every thread).
pub fn totals() -> HeapCounts {
    HeapCounts {
        allocations: ALLOCATIONS.load(Ordering::Relaxed),
        frees: FREES.load(Ordering::Relaxed),
    }
}

/// Heap operations seen inside a window so far.
pub fn trapped() -> usize {
    TRAPPED.load(Ordering::Relaxed)
}

/// The backtraces of the first [`MAX_SITES`] operations inside a window.
pub fn sites() -> Vec<String> {
    SITES.lock().unwrap_or_else(|e| e.into_inner()).clone()
}
