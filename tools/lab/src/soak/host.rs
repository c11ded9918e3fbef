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
