//! What `ambit soak` reads of its host: its own RSS, the pid of a child process group
//! and a free loopback port.

use anyhow::{Context as _, Result, anyhow};

/// Resident set size of this process, bytes (from /proc/self/status).
pub fn rss_bytes() -> Result<i64> {
    status_rss("/proc/self/status")
}

/// Resident set size of process `pid`, bytes.
pub fn pid_rss_bytes(pid: u32) -> Result<i64> {
    status_rss(&format!("/proc/{pid}/status"))
}

fn status_rss(path: &str) -> Result<i64> {
    let s = std::fs::read_to_string(path).with_context(|| format!("reading {path}"))?;
    let kb: i64 = s
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .ok_or_else(|| anyhow!("no VmRSS in {path}"))?;
    Ok(kb * 1024)
}

/// The pid of this process's child that runs process group `group`.
pub fn child_pid(group: &str) -> Option<u32> {
    let me = std::process::id().to_string();
    for e in std::fs::read_dir("/proc").ok()?.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
        // Fields after the ")" of the command name: state, ppid, ...
        let ppid = stat
            .rsplit(')')
            .next()
            .and_then(|r| r.split_whitespace().nth(1));
        if ppid != Some(me.as_str()) {
            continue;
        }
        let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
        let args: Vec<&[u8]> = cmd.split(|&b| b == 0).collect();
        if args
            .windows(2)
            .any(|w| w[0] == b"--process" && w[1] == group.as_bytes())
        {
            return Some(pid);
        }
    }
    None
}

/// A free loopback TCP port (bound, then released for the ingress to take).
pub fn free_port() -> Result<u16> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").context("no free loopback port")?;
    Ok(l.local_addr()?.port())
}

/// Page faults and involuntary context switches of one thread, since it started.
#[derive(Debug, Clone, Copy, Default)]
pub struct ThreadFaults {
    /// Minor page faults (a page mapped on first touch, or copied on write).
    pub minor: u64,
    /// Major page faults (a page read from disk).
    pub major: u64,
    /// Times it was switched out while runnable (preempted).
    pub involuntary: u64,
}

impl ThreadFaults {
    /// What happened between `self` and the later sample `end`.
    pub fn since(self, end: ThreadFaults) -> serde_json::Value {
        serde_json::json!({
            "minor_faults": end.minor.saturating_sub(self.minor),
            "major_faults": end.major.saturating_sub(self.major),
            "involuntary_switches": end.involuntary.saturating_sub(self.involuntary),
        })
    }
}

/// [`ThreadFaults`] of the thread `/proc/{pid}/task/{tid}`.
pub fn thread_faults(pid: u32, tid: u32) -> Option<ThreadFaults> {
    let dir = format!("/proc/{pid}/task/{tid}");
    let stat = std::fs::read_to_string(format!("{dir}/stat")).ok()?;
    // Fields after the ")" of the name: state(0) ... minflt(7) cminflt(8) majflt(9).
    let f: Vec<&str> = stat.rsplit(')').next()?.split_whitespace().collect();
    let status = std::fs::read_to_string(format!("{dir}/status")).ok()?;
    let involuntary = status
        .lines()
        .find_map(|l| l.strip_prefix("nonvoluntary_ctxt_switches:"))
        .and_then(|v| v.trim().parse().ok())?;
    Some(ThreadFaults {
        minor: f.get(7)?.parse().ok()?,
        major: f.get(9)?.parse().ok()?,
        involuntary,
    })
}

/// The id of this process's thread named `name`.
pub fn thread_named(name: &str) -> Option<u32> {
    let me = std::process::id();
    std::fs::read_dir(format!("/proc/{me}/task"))
        .ok()?
        .flatten()
        .find_map(|e| {
            let tid: u32 = e.file_name().to_string_lossy().parse().ok()?;
            let comm = std::fs::read_to_string(e.path().join("comm")).ok()?;
            (comm.trim() == name).then_some(tid)
        })
}
