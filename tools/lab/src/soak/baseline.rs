//! The soak's same-run baseline for deadline misses: one bare loop per CPU, each pinned
//! to its CPU under the soak's scheduling policy, waking at the same 20 ms period as the
//! scheduler and doing nothing else. A bare loop that wakes later than its period cannot
//! blame Ambit: its CPU was taken from it (a vCPU the host paused, an interrupt storm).
//! The soak counts the unaffected actors' misses that fall inside such a stall apart from
//! the rest, so a miss is traced to the machine or to the runtime.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

use ambit_runtime::clock;

/// Late wakes kept per loop (preallocated: recording one never allocates).
const MAX_RECORDS: usize = 4096;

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

/// Whether an event at `t_ns` (CLOCK_MONOTONIC) falls inside a stall some loop saw:
/// between the stalled release and its late wake, with one period of slack each side.
pub fn in_machine_stall(t_ns: u64, baselines: &[CpuBaseline], period_ns: u64) -> bool {
    baselines.iter().flat_map(|b| &b.late).any(|w| {
        let from = w.release_ns.saturating_sub(period_ns);
        let to = w.release_ns + 2 * period_ns + w.late_ns;
        (from..=to).contains(&t_ns)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_miss_inside_a_stall_is_the_machines() {
        let b = [CpuBaseline {
            cpu: Some(0),
            fifo: None,
            wakes: 10,
            late: vec![LateWake {
                release_ns: 1_000_000_000,
                late_ns: 50_000_000,
            }],
        }];
        let p = 20_000_000;
        assert!(in_machine_stall(1_000_000_000, &b, p));
        assert!(in_machine_stall(1_080_000_000, &b, p)); // caught up 2 periods later
        assert!(!in_machine_stall(1_200_000_000, &b, p));
        assert!(!in_machine_stall(900_000_000, &b, p));
    }
}
