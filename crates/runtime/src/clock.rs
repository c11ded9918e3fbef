//! CLOCK_MONOTONIC time, absolute sleeps, and the OS knobs a real-time loop wants
//! (timer slack, SCHED_FIFO, CPU pinning). Thin, audited wrappers over libc.

/// Now on CLOCK_MONOTONIC, ns. System-wide, so processes of one run share it.
pub fn mono_ns() -> u64 {
    read_clock_ns(libc::CLOCK_MONOTONIC)
}

/// CPU time of the calling thread, ns (CLOCK_THREAD_CPUTIME_ID: user and kernel time,
/// exact; a system call on most kernels, so read it at window edges, not per tick).
pub fn thread_cpu_ns() -> u64 {
    read_clock_ns(libc::CLOCK_THREAD_CPUTIME_ID)
}

/// `clock_gettime(id)`, ns.
fn read_clock_ns(id: libc::clockid_t) -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; both clocks used here always exist on
    // Linux, and clock_gettime writes only into `ts`.
    unsafe { libc::clock_gettime(id, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until `spin_ns` before the absolute `deadline_ns` (CLOCK_MONOTONIC,
/// TIMER_ABSTIME: no drift from relative sleeps), then spins to the deadline.
pub fn sleep_until(deadline_ns: u64, spin_ns: u64) {
    let wake = deadline_ns.saturating_sub(spin_ns);
    loop {
        let now = mono_ns();
        if now >= wake {
            break;
        }
        let ts = libc::timespec {
            tv_sec: (wake / 1_000_000_000) as libc::time_t,
            tv_nsec: (wake % 1_000_000_000) as libc::c_long,
        };
        // SAFETY: `ts` is a valid timespec and the remainder pointer may be null with
        // TIMER_ABSTIME; an EINTR return just loops and sleeps again.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != 0 && rc != libc::EINTR {
            break;
        }
    }
    while mono_ns() < deadline_ns {
        std::hint::spin_loop();
    }
}

/// Sets this thread's timer slack to 1 ns so that sleeps wake on time.
pub fn minimise_timer_slack() -> Result<(), String> {
    // SAFETY: PR_SET_TIMERSLACK takes an integer argument and touches no memory.
    let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

/// Puts this thread under SCHED_FIFO at `priority` (1..=99), with
/// `SCHED_RESET_ON_FORK`: the threads and processes it starts (an actor's I/O or
/// client threads, a Python actor's process, whether at a first start, a supervisor's
/// restart or in a tick) begin under SCHED_OTHER instead of inheriting real-time
/// priority and competing with the scheduler threads. The thread itself keeps its
/// priority throughout: dropping it around a restart would let a busy machine preempt
/// the loop there (measured: 9 misses at one release under load).
pub fn set_fifo(priority: i32) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param; pid 0 means this thread.
    let rc = unsafe {
        libc::sched_setscheduler(0, libc::SCHED_FIFO | libc::SCHED_RESET_ON_FORK, &param)
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(format!(
            "{} (hint: needs CAP_SYS_NICE or an rtprio limit; the run continues under SCHED_OTHER)",
            std::io::Error::last_os_error()
        ))
    }
}

/// Whether this thread runs under SCHED_FIFO.
pub fn is_fifo() -> bool {
    // SAFETY: sched_getscheduler takes a pid only (0: this thread) and reads nothing of ours.
    let policy = unsafe { libc::sched_getscheduler(0) };
    policy >= 0 && policy & !libc::SCHED_RESET_ON_FORK == libc::SCHED_FIFO
}

/// Locks this process's memory, what is mapped now and what is mapped later
/// (`mlockall(MCL_CURRENT | MCL_FUTURE)`), and touches `stack_bytes` of this thread's
/// stack: a real-time thread then takes no page fault on its way. A fault needs the
/// process's memory-map lock, which a normal-priority thread of the same process may
/// hold (creating a thread, growing or trimming the heap) while a busy machine keeps it
/// off its CPU: the real-time thread then waits for it, a priority inversion.
///
/// Only where locking is unbounded (`RLIMIT_MEMLOCK` unlimited, or root, which has
/// CAP_IPC_LOCK): under a finite limit, MCL_FUTURE would make later allocations past
/// it fail.
pub fn lock_memory(stack_bytes: usize) -> Result<(), String> {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: `lim` is a valid, writable rlimit; getrlimit writes only into it.
    let rc = unsafe { libc::getrlimit(libc::RLIMIT_MEMLOCK, &mut lim) };
    // SAFETY: geteuid has no arguments and cannot fail.
    let root = unsafe { libc::geteuid() } == 0;
    if rc != 0 || !(root || lim.rlim_cur == libc::RLIM_INFINITY) {
        return Err(format!(
            "RLIMIT_MEMLOCK is {} bytes (hint: `ulimit -l unlimited`, or LimitMEMLOCK=infinity \
             in a systemd unit; the run continues with its memory unlocked)",
            lim.rlim_cur
        ));
    }
    // SAFETY: mlockall takes flags only and touches no memory of ours.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        return Err(format!(
            "mlockall: {} (the run continues with its memory unlocked)",
            std::io::Error::last_os_error()
        ));
    }
    touch_stack(stack_bytes);
    Ok(())
}

/// Writes `bytes` of this thread's stack, 4 KiB at a time, so that its pages exist.
fn touch_stack(bytes: usize) {
    const CHUNK: usize = 4096;
    fn page(left: usize) {
        let mut buf = [0u8; CHUNK];
        std::hint::black_box(&mut buf);
        if left > CHUNK {
            page(left - CHUNK);
        }
        std::hint::black_box(&buf);
    }
    page(bytes);
}

/// Pins this thread to `cpus`.
pub fn pin_to(cpus: &[usize]) -> Result<(), String> {
    // SAFETY: cpu_set_t is plain data; zeroed is the empty set, CPU_SET writes within it
    // for indices below CPU_SETSIZE (checked), and sched_setaffinity reads `size_of` bytes.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for &c in cpus {
            if c >= libc::CPU_SETSIZE as usize {
                return Err(format!("cpu {c} is out of range"));
            }
            libc::CPU_SET(c, &mut set);
        }
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0 {
            Ok(())
        } else {
            Err(format!(
                "{} (hint: list only CPUs this machine has: nproc)",
                std::io::Error::last_os_error()
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[ignore = "needs CAP_SYS_NICE (root, or an rtprio limit) for SCHED_FIFO; .ci/run runs it"]
    fn threads_a_scheduler_thread_starts_do_not_inherit_sched_fifo() {
        // On a thread of its own, so the test harness's thread keeps its policy.
        std::thread::spawn(|| {
            assert!(!is_fifo());
            set_fifo(10).expect("SCHED_FIFO needs CAP_SYS_NICE: run as root, or `ulimit -r 10`");
            assert!(is_fifo());
            let child = std::thread::spawn(is_fifo).join().unwrap();
            assert!(
                !child,
                "a thread started from a scheduler thread is SCHED_OTHER"
            );
            let grandchild = std::thread::spawn(|| std::thread::spawn(is_fifo).join().unwrap())
                .join()
                .unwrap();
            assert!(!grandchild);
            assert!(is_fifo(), "the scheduler thread keeps SCHED_FIFO");
        })
        .join()
        .unwrap();
    }
}
