//! Child processes of a run: spawning (a re-exec of the same binary), a monitor thread
//! that notices a child that died (e.g. SIGKILL) and restarts it when its actors'
//! policy allows, and a clean stop (SIGTERM, then SIGKILL after a grace period).
//!
//! A restarted child joins the run's common schedule at its next whole cycle; its
//! `Bus` removes the dead node's stale iceoryx2 resources, and the other processes'
//! ports reconnect to the new ports by topic name.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::signals;
use crate::supervisor::RestartPolicy;

/// How to (re)start one child process.
#[derive(Debug, Clone)]
pub struct ChildSpec {
    /// Process group name.
    pub name: String,
    /// The binary to re-exec.
    pub exe: PathBuf,
    /// Arguments, without the per-incarnation report and recording paths.
    pub args: Vec<String>,
    /// Where the child writes its partial report (JSON).
    pub report_out: PathBuf,
    /// Base path of the child's recording part (`None`: not recording).
    pub record_part: Option<PathBuf>,
    /// Restart policy (the most permissive of the process's actors).
    pub restart: RestartPolicy,
    /// Most restarts under `on-failure`.
    pub restart_limit: u32,
}

/// A child and what happened to it.
#[derive(Debug)]
pub struct ChildProcess {
    /// How it is started.
    pub spec: ChildSpec,
    child: Child,
    /// Current pid.
    pub pid: u32,
    /// Restarts after unexpected deaths.
    pub restarts: u32,
    /// Deaths that were not followed by a restart, described.
    pub failure: Option<String>,
    /// Every incarnation's recording part.
    pub parts: Vec<PathBuf>,
    exited: Option<ExitStatus>,
}

impl ChildProcess {
    /// Starts incarnation 0.
    pub fn spawn(spec: ChildSpec) -> Result<Self, String> {
        let (child, part) = start(&spec, 0)?;
        Ok(Self {
            pid: child.id(),
            child,
            spec,
            restarts: 0,
            failure: None,
            parts: part.into_iter().collect(),
            exited: None,
        })
    }

    fn respawn(&mut self) -> Result<(), String> {
        let (child, part) = start(&self.spec, self.restarts + 1)?;
        self.restarts += 1;
        self.pid = child.id();
        self.child = child;
        self.parts.extend(part);
        self.exited = None;
        Ok(())
    }

    fn may_restart(&self) -> bool {
        match self.spec.restart {
            RestartPolicy::Never => false,
            RestartPolicy::OnFailure => self.restarts < self.spec.restart_limit,
            RestartPolicy::Always => true,
        }
    }

    /// Waits for the child to end, sending SIGTERM at once when `stop` and SIGKILL after
    /// `grace`.
    pub fn finish(&mut self, grace: Duration) -> Option<String> {
        if let Some(s) = self.exited {
            return self
                .failure
                .clone()
                .or_else(|| (!s.success()).then(|| describe(s)));
        }
        let deadline = Instant::now() + grace;
        let mut termed = false;
        loop {
            match self.child.try_wait() {
                Ok(Some(s)) => {
                    return self
                        .failure
                        .clone()
                        .or_else(|| (!s.success()).then(|| describe(s)));
                }
                Ok(None) => {}
                Err(e) => return Some(e.to_string()),
            }
            if !termed && (signals::stop_requested() || Instant::now() > deadline - grace / 2) {
                signals::terminate(self.pid);
                termed = true;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                return self
                    .child
                    .wait()
                    .ok()
                    .map(describe)
                    .or(Some("killed".into()));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

fn start(spec: &ChildSpec, incarnation: u32) -> Result<(Child, Option<PathBuf>), String> {
    let mut cmd = Command::new(&spec.exe);
    cmd.args(&spec.args)
        .arg("--report-out")
        .arg(&spec.report_out)
        .stdin(Stdio::null());
    if let Some(w) = crate::heap_probe::window() {
        cmd.env(crate::heap_probe::WINDOW_ENV, w.to_string());
    }
    let part = spec.record_part.as_ref().map(|p| {
        let mut s = p.as_os_str().to_owned();
        s.push(format!(".{incarnation}"));
        PathBuf::from(s)
    });
    if let Some(p) = &part {
        cmd.arg("--record").arg(p);
    }
    let child = cmd
        .spawn()
        .map_err(|e| format!("cannot spawn {}: {e}", spec.exe.display()))?;
    Ok((child, part))
}

/// Describes how a process ended.
pub fn describe(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exited with code {c}"),
        (None, Some(s)) => format!("killed by signal {s}"),
        _ => "ended abnormally".into(),
    }
}

/// Watches children while the run lasts.
pub struct Monitor {
    done: Arc<AtomicBool>,
    handle: std::thread::JoinHandle<Vec<ChildProcess>>,
}

impl Monitor {
    /// Starts watching `children`; `all_ended` is set when every child has ended for good.
    pub fn start(children: Vec<ChildProcess>, all_ended: Arc<AtomicBool>) -> Self {
        let done = Arc::new(AtomicBool::new(false));
        let d = done.clone();
        let handle = std::thread::spawn(move || {
            let mut children = children;
            while !d.load(Ordering::Acquire) && !signals::stop_requested() {
                let mut alive = 0;
                for c in children.iter_mut() {
                    if c.exited.is_some() {
                        continue;
                    }
                    match c.child.try_wait() {
                        Ok(None) => alive += 1,
                        Ok(Some(status)) if d.load(Ordering::Acquire) => c.exited = Some(status),
                        Ok(Some(status)) if status.success() => c.exited = Some(status),
                        Ok(Some(status)) => {
                            let what = describe(status);
                            if c.may_restart() {
                                tracing::error!(
                                    "process `{}` (pid {}) {what}: restarting it",
                                    c.spec.name,
                                    c.pid
                                );
                                match c.respawn() {
                                    Ok(()) => alive += 1,
                                    Err(e) => {
                                        c.failure = Some(format!("{what}; restart failed: {e}"));
                                        c.exited = Some(status);
                                    }
                                }
                            } else {
                                tracing::error!("process `{}` (pid {}) {what}", c.spec.name, c.pid);
                                c.failure = Some(what);
                                c.exited = Some(status);
                            }
                        }
                        Err(e) => {
                            c.failure = Some(e.to_string());
                            c.exited = Some(ExitStatus::default());
                        }
                    }
                }
                if alive == 0 {
                    all_ended.store(true, Ordering::Release);
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            children
        });
        Self { done, handle }
    }

    /// Stops watching and hands the children back (for their clean stop).
    pub fn stop(self) -> Vec<ChildProcess> {
        self.done.store(true, Ordering::Release);
        self.handle.join().unwrap_or_default()
    }
}

/// The part files of a child's recording, given its base path.
pub fn part_base(record: &Path, process: &str) -> PathBuf {
    let mut p = record.as_os_str().to_owned();
    p.push(format!(".{process}.part"));
    PathBuf::from(p)
}
