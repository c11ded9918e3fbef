//! Running the experiment's `ambit run` child processes, `--jobs` at a time, with progress.

use std::collections::VecDeque;
use std::io::{BufRead as _, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Instant;

use anyhow::{Context as _, Result, bail};

use super::Job;
use crate::cli::experiment_summary::{CONDITIONS, RunResult};
use crate::cli::progress::{Progress, ProgressLine};

/// What a child's stderr reader reports.
enum Event {
    Progress(usize, ProgressLine),
    /// The child's stderr closed; its last lines.
    Closed(usize, VecDeque<String>),
}

/// Lines of a child's stderr kept for error messages.
const TAIL: usize = 20;

struct Running {
    job: usize,
    child: Child,
    started: Instant,
    last: Option<ProgressLine>,
}

fn spawn(
    exe: &Path,
    manifest: &Path,
    job: &Job,
    id: usize,
    tx: &mpsc::Sender<Event>,
) -> Result<Child> {
    let mut child = Command::new(exe)
        .arg("run")
        .arg(manifest)
        .arg("--seed")
        .arg(job.seed.to_string())
        .arg("--report")
        .arg(&job.report)
        // Plain text: the tail goes into error messages.
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| {
            format!(
                "condition {} seed {}: cannot start {}",
                job.condition,
                job.seed,
                exe.display()
            )
        })?;
    let stderr = child.stderr.take().expect("stderr is piped");
    let tx = tx.clone();
    std::thread::spawn(move || {
        let mut tail = VecDeque::with_capacity(TAIL);
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(p) = ProgressLine::parse(&line) {
                let _ = tx.send(Event::Progress(id, p));
                continue;
            }
            if tail.len() == TAIL {
                tail.pop_front();
            }
            tail.push_back(line);
        }
        let _ = tx.send(Event::Closed(id, tail));
    });
    Ok(child)
}

/// Runs every job, `jobs` at a time; the first failure stops the others and is returned.
pub(super) fn run_all(
    exe: &Path,
    manifests: &[(PathBuf, Option<u64>); 2],
    jobs: &[Job],
    at_once: usize,
) -> Result<()> {
    let (tx, rx) = mpsc::channel();
    let mut progress = Progress::new();
    let mut next = 0;
    let mut running: Vec<Running> = Vec::new();
    let mut done = 0;
    let cond_index = |c: &str| CONDITIONS.iter().position(|x| *x == c).unwrap_or(0);
    let result = (|| -> Result<()> {
        while done < jobs.len() {
            while running.len() < at_once && next < jobs.len() {
                let m = &manifests[cond_index(jobs[next].condition)].0;
                let child = spawn(exe, m, &jobs[next], next, &tx)?;
                running.push(Running {
                    job: next,
                    child,
                    started: Instant::now(),
                    last: None,
                });
                next += 1;
            }
            match rx.recv().context("progress channel closed")? {
                Event::Progress(id, p) => {
                    let Some(r) = running.iter_mut().find(|r| r.job == id) else {
                        continue;
                    };
                    let first_criterion =
                        p.criterion_at.is_some() && r.last.is_none_or(|l| l.criterion_at.is_none());
                    r.last = Some(p);
                    let j = &jobs[id];
                    let bar = running
                        .iter()
                        .filter_map(|r| {
                            r.last.map(|p| {
                                let j = &jobs[r.job];
                                format!(
                                    "{} s{} ep {} {:.0}%{}",
                                    j.condition,
                                    j.seed,
                                    p.episode,
                                    p.window_success * 100.0,
                                    p.criterion_at
                                        .map_or(String::new(), |c| format!(" crit@{c}"))
                                )
                            })
                        })
                        .collect::<Vec<_>>()
                        .join(" | ");
                    if progress.is_tty() {
                        progress.draw_text(&format!("{done}/{} runs done | {bar}", jobs.len()), "");
                    } else if p.episode % 50 == 0 || first_criterion {
                        progress.draw_text(
                            "",
                            &format!("[{} seed {}] {}", j.condition, j.seed, p.plain()),
                        );
                    }
                }
                Event::Closed(id, tail) => {
                    let k = running
                        .iter()
                        .position(|r| r.job == id)
                        .expect("a closed job is running");
                    let mut r = running.swap_remove(k);
                    let status = r.child.wait()?;
                    let j = &jobs[id];
                    if !status.success() {
                        bail!(
                            "condition {} seed {}: `ambit run {}` failed ({status}); its stderr ends:\n{}",
                            j.condition,
                            j.seed,
                            manifests[cond_index(j.condition)].0.display(),
                            Vec::from(tail).join("\n")
                        );
                    }
                    if !j.report.is_file() {
                        bail!(
                            "condition {} seed {}: the run wrote no report {}; its stderr ends:\n{}",
                            j.condition,
                            j.seed,
                            j.report.display(),
                            Vec::from(tail).join("\n")
                        );
                    }
                    let what = format!("condition {} seed {}", j.condition, j.seed);
                    if let Err(e) = RunResult::from_file(&j.report, j.seed, &what) {
                        bail!(
                            "{e:#}; the run's stderr ends:\n{}",
                            Vec::from(tail).join("\n")
                        );
                    }
                    done += 1;
                    let line = format!(
                        "[{} seed {}] done in {:.1} s{}",
                        j.condition,
                        j.seed,
                        r.started.elapsed().as_secs_f64(),
                        r.last.map_or(String::new(), |p| format!(": {}", p.plain()))
                    );
                    progress.finish();
                    progress.draw_text("", &line);
                    if progress.is_tty() {
                        eprintln!("{line}");
                    }
                }
            }
        }
        Ok(())
    })();
    progress.finish();
    for mut r in running {
        // Only our own children, by handle: the run is over for them.
        let _ = r.child.kill();
        let _ = r.child.wait();
    }
    result
}
