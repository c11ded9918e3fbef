//! The soak's same-run baseline for deadline misses: one bare loop per CPU, each pinned
//! to its CPU under the soak's scheduling policy, waking every [`SAMPLE_NS`] (a quarter
//! of the scheduler's 20 ms cycle) and doing nothing else. A bare loop that wakes later
//! than its period cannot blame Ambit: its CPU was taken from it (a vCPU the host
//! paused, an interrupt storm, the kernel busy for a process being torn down). The soak
//! counts the unaffected actors' misses that overlap such a stall apart from the rest,
//! so a miss is traced to the machine or to the runtime.
//!
//! Why a quarter of the cycle: loops at the cycle's own 20 ms see a stall only when one
//! of their wake-ups falls inside it, and their phase is not the scheduler's: a 30 soak
//! under load had both processes' schedulers miss at 29.86 s inside a run of stalls the
//! loops saw at 29.75 and 29.95 s but not between, so the misses were counted outside.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

use ambit_runtime::clock;

/// Late wakes kept per loop (preallocated: recording one never allocates).
const MAX_RECORDS: usize = 4096;

/// The bare loops' period, ns: a stall longer than this is seen by a wake-up inside it.
pub const SAMPLE_NS: u64 = 5_000_000;

/// One late wake of a bare loop.
#[derive(Debug, Clone, Copy)]
pub struct LateWake {
    /// The release it should have woken at, CLOCK_MONOTONIC ns.
    pub release_ns: u64,
    /// How far past its period it woke, ns.
    pub late_ns: u64,
}

/// What one CPU's loop saw.
#[derive(Debug, Clone)]
pub struct CpuBaseline {
    /// The CPU it was pinned to (`None`: pinning was refused and it floated).
    pub cpu: Option<usize>,
    /// What asking for SCHED_FIFO gave (`None`: not asked, `--fifo-priority 0`): the same
    /// call the scheduler threads make, so it tells what they got.
    pub fifo: Option<Result<(), String>>,
    /// Wakes in all.
    pub wakes: u64,
    /// Wakes later than one period after their release (the scheduler's deadline).
    pub late: Vec<LateWake>,
}

/// The running loops.
pub struct BareLoops {
    stop: Arc<AtomicBool>,
    loops: Vec<JoinHandle<CpuBaseline>>,
}

impl BareLoops {
    /// One loop per CPU of this machine, at `period_ns`, under SCHED_FIFO `fifo` when it
    /// is above 0 (and permitted).
    pub fn start(period_ns: u64, fifo: i32) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let loops = (0..cpus)
            .map(|cpu| {
                let stop = stop.clone();
                std::thread::spawn(move || bare_loop(cpu, period_ns, fifo, &stop))
            })
            .collect();
        Self { stop, loops }
    }

    /// Stops the loops and returns what each saw.
    pub fn finish(self) -> Vec<CpuBaseline> {
        self.stop.store(true, Ordering::Relaxed);
        self.loops
            .into_iter()
            .filter_map(|h| h.join().ok())
            .collect()
    }
}

fn bare_loop(cpu: usize, period_ns: u64, fifo: i32, stop: &AtomicBool) -> CpuBaseline {
    let pinned = clock::pin_to(&[cpu]).is_ok();
    let mut out = CpuBaseline {
        cpu: pinned.then_some(cpu),
        fifo: (fifo > 0).then(|| clock::set_fifo(fifo)),
        wakes: 0,
        late: Vec::with_capacity(MAX_RECORDS),
    };
    let mut release = clock::mono_ns() + period_ns;
    while !stop.load(Ordering::Relaxed) {
        clock::sleep_until(release, 200_000);
        let now = clock::mono_ns();
        out.wakes += 1;
        if now > release + period_ns && out.late.len() < MAX_RECORDS {
            out.late.push(LateWake {
                release_ns: release,
                late_ns: now - release - period_ns,
            });
        }
        // Skip the releases a stall swallowed, as the scheduler does.
        release += period_ns * (1 + now.saturating_sub(release) / period_ns);
    }
    out
}

/// The scheduling policy the soak's threads got, as the loops found it.
pub fn scheduling(fifo: i32, baselines: &[CpuBaseline]) -> String {
    match baselines.first().and_then(|b| b.fifo.as_ref()) {
        None if fifo == 0 => "SCHED_OTHER (--fifo-priority 0)".into(),
        None => "unknown (no bare loop ran)".into(),
        Some(Ok(())) => format!("SCHED_FIFO {fifo}"),
        Some(Err(e)) => format!("SCHED_OTHER (SCHED_FIFO {fifo} refused: {e})"),
    }
}

/// Whether a miss of a `cycle_ns` actor released at `release_ns` (CLOCK_MONOTONIC) and
/// `late_ns` late overlaps a stall some loop saw: the loop's CPU was gone from its
/// stalled release to its late wake, the actor was held from its release to its late
/// start or finish; one loop period of slack each side.
pub fn in_machine_stall(
    release_ns: u64,
    late_ns: u64,
    baselines: &[CpuBaseline],
    cycle_ns: u64,
) -> bool {
    let held = (
        release_ns.saturating_sub(SAMPLE_NS),
        release_ns + cycle_ns + late_ns + SAMPLE_NS,
    );
    baselines.iter().flat_map(|b| &b.late).any(|w| {
        let gone = (w.release_ns, w.release_ns + SAMPLE_NS + w.late_ns);
        gone.0 <= held.1 && held.0 <= gone.1
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_miss_overlapping_a_stall_is_the_machines() {
        // A loop released at 1.000 s woke 5 + 50 ms later: its CPU was gone until 1.055.
        let b = [CpuBaseline {
            cpu: Some(0),
            fifo: None,
            wakes: 10,
            late: vec![LateWake {
                release_ns: 1_000_000_000,
                late_ns: 50_000_000,
            }],
        }];
        let (cycle, ms) = (20_000_000, 1_000_000);
        assert!(in_machine_stall(1_000_000_000, ms, &b, cycle));
        // Released before the stall and held into it.
        assert!(in_machine_stall(975 * ms, ms, &b, cycle));
        // Released inside it, 30 ms late.
        assert!(in_machine_stall(1_050 * ms, 30 * ms, &b, cycle));
        // Well after: the runtime's.
        assert!(!in_machine_stall(1_070 * ms, ms, &b, cycle));
        // Well before.
        assert!(!in_machine_stall(950 * ms, ms, &b, cycle));
    }
}
