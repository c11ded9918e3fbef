//! The soak's machine load: one busy thread per CPU, each pinned to its CPU under
//! SCHED_OTHER at nice 0 (the normal priority of a build, a browser or a learning run
//! sharing the robot's computer), spinning for the whole run. Threads of the soak's own,
//! so nothing needs installing; what they got of their CPUs is measured from the
//! kernel's per-thread CPU time and put in the report.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Instant;

use ambit_runtime::clock;

/// The load to run beside the soak.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LoadKind {
    /// No load of the soak's own (whatever else runs on the machine).
    None,
    /// One busy thread per CPU, pinned, SCHED_OTHER nice 0.
    Busy,
}

/// What one busy thread got.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BusyThread {
    /// The CPU it was pinned to (`None`: pinning was refused and it floated).
    pub cpu: Option<usize>,
    /// Its CPU time over the wall time it ran (1.0: it had its CPU the whole time).
    pub cpu_share: f64,
}

/// The running load.
pub struct Load {
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<BusyThread>>,
}

impl Load {
    /// Starts `kind` (nothing for [`LoadKind::None`]).
    pub fn start(kind: LoadKind) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let cpus = match kind {
            LoadKind::None => 0,
            LoadKind::Busy => std::thread::available_parallelism().map_or(1, |n| n.get()),
        };
        let threads = (0..cpus)
            .filter_map(|cpu| {
                let stop = stop.clone();
                std::thread::Builder::new()
                    .name(format!("soak-load-{cpu}"))
                    .spawn(move || busy(cpu, &stop))
                    .ok()
            })
            .collect();
        Self { stop, threads }
    }

    /// Stops the load; what it was, for the report.
    pub fn finish(self, kind: LoadKind) -> serde_json::Value {
        self.stop.store(true, Ordering::Relaxed);
        let threads: Vec<BusyThread> = self
            .threads
            .into_iter()
            .filter_map(|h| h.join().ok())
            .collect();
        match kind {
            LoadKind::None => serde_json::json!({ "kind": "none" }),
            LoadKind::Busy => serde_json::json!({
                "kind": "busy",
                "what": "one spinning thread per CPU, pinned, SCHED_OTHER nice 0, for the whole run",
                "threads": threads,
            }),
        }
    }
}

/// This thread's CPU time, ns (`/proc/thread-self/schedstat`; 0 where there is none).
fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

fn busy(cpu: usize, stop: &AtomicBool) -> BusyThread {
    let pinned = clock::pin_to(&[cpu]).is_ok();
    let (t0, c0) = (Instant::now(), thread_cpu_ns());
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    while !stop.load(Ordering::Relaxed) {
        for _ in 0..10_000 {
            x = x.rotate_left(5) ^ x.wrapping_mul(31);
        }
        std::hint::black_box(x);
    }
    let wall = t0.elapsed().as_nanos().max(1) as f64;
    BusyThread {
        cpu: pinned.then_some(cpu),
        cpu_share: (thread_cpu_ns().saturating_sub(c0)) as f64 / wall,
    }
}
