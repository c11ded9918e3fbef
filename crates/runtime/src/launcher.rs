//! Launches a checked manifest: the `main` process group on this thread, every other
//! group in a child process (a re-exec of the same binary), one shared start time, and
//! one merged report. With the sim clock every group runs here, in one deterministic
//! schedule.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crate::children::{ChildProcess, ChildSpec, Monitor, part_base};
use crate::clock;
use crate::error::RunError;
use crate::manifest::{CheckedManifest, ClockKind};
use crate::metrics::{ProcessReport, RunReport};
use crate::registry::Registry;
use crate::scheduler::{GroupOptions, GroupOutcome, run_group};
use crate::signals;
use crate::supervisor::RestartPolicy;

/// Command-line overrides of the manifest's `[runtime]`.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Clock override.
    pub clock: Option<ClockKind>,
    /// Duration override, ns.
    pub duration_ns: Option<u64>,
    /// Seed override.
    pub seed: Option<u64>,
    /// Domain override.
    pub domain: Option<String>,
    /// Record published samples to this MCAP file.
    pub record: Option<PathBuf>,
    /// Record only these topics (`None`: all).
    pub record_topics: Option<Vec<String>>,
    /// `--replay FILE --replace A,B`: the manifest was rewritten by
    /// [`crate::replay::replace_with_replay`]; child processes are told to do the same.
    pub replay: Option<(PathBuf, Vec<String>)>,
}

/// The hidden sub-command a child process is started with.
pub const CHILD_COMMAND: &str = "__child";

/// A fresh domain name for a run: unique per process and start time.
pub fn fresh_domain() -> String {
    format!(
        "run{}x{}",
        std::process::id(),
        clock::mono_ns() % 1_000_000_000_000
    )
}

fn group_members(checked: &CheckedManifest, process: &str) -> Vec<usize> {
    (0..checked.manifest.actors.len())
        .filter(|&i| checked.manifest.actors[i].process == process)
        .collect()
}

/// Runs `members` of one process: one scheduler thread per `thread` name (the sim
/// clock keeps everything on this thread, in one deterministic schedule).
pub fn run_threads(
    checked: &CheckedManifest,
    registry: &Registry,
    members: &[usize],
    opts: &GroupOptions,
) -> Result<GroupOutcome, RunError> {
    let actors = &checked.manifest.actors;
    let mut threads: Vec<&str> = Vec::new();
    for &i in members {
        if !threads.contains(&actors[i].thread.as_str()) {
            threads.push(&actors[i].thread);
        }
    }
    if opts.clock == ClockKind::Sim || threads.len() <= 1 {
        return run_group(checked, registry, members, opts);
    }
    let outcomes: Vec<Result<GroupOutcome, RunError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = threads
            .iter()
            .map(|t| {
                let part: Vec<usize> = members
                    .iter()
                    .copied()
                    .filter(|&i| actors[i].thread == *t)
                    .collect();
                let mut o = opts.clone();
                o.who = format!("{}-{t}", opts.who);
                std::thread::Builder::new()
                    .name(format!("ambit-{t}"))
                    .spawn_scoped(scope, move || {
                        let r = run_group(checked, registry, &part, &o);
                        if r.is_err() {
                            o.stop.store(true, Ordering::Relaxed); // one failure ends the run
                        }
                        r
                    })
                    .map_err(|e| RunError::Process {
                        name: t.to_string(),
                        reason: format!("cannot start thread: {e}"),
                    })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.and_then(|h| {
                    h.join()
                        .map_err(|_| RunError::Bus("a scheduler thread panicked".into()))?
                })
            })
            .collect()
    });
    let mut all = GroupOutcome::default();
    for o in outcomes {
        let o = o?;
        all.actors.extend(o.actors);
        for t in o.topics {
            match all.topics.iter_mut().find(|x| x.name == t.name) {
                Some(x) => {
                    x.published += t.published;
                    x.received += t.received;
                    x.lost += t.lost;
                }
                None => all.topics.push(t),
            }
        }
        all.results.extend(o.results);
        all.scheduler_heap = crate::metrics::add_measured(all.scheduler_heap, o.scheduler_heap);
        all.scheduler_heap_window =
            crate::metrics::add_measured(all.scheduler_heap_window, o.scheduler_heap_window);
        all.window_time = crate::metrics::add_measured(all.window_time, o.window_time);
        all.elapsed_ns = all.elapsed_ns.max(o.elapsed_ns);
        all.start_ns = all.start_ns.max(o.start_ns); // the threads share one start
    }
    Ok(all)
}

fn base_report(checked: &CheckedManifest, clock: ClockKind, seed: u64) -> RunReport {
    RunReport {
        manifest: checked.manifest.file.clone(),
        clock: clock.as_str().into(),
        cycle_ns: checked.manifest.runtime.cycle_ns,
        duration_ns: 0,
        seed,
        processes: Vec::new(),
        actors: Vec::new(),
        topics: Vec::new(),
        results: Default::default(),
        safe_mode: false,
        recording: None,
        start_mono_ns: 0,
        scheduler_heap: None,
        scheduler_heap_window: None,
        window_time: None,
    }
}

/// Runs the manifest to its end and returns the merged report.
/// `exe` is the binary that children re-exec (normally `std::env::current_exe()`).
pub fn run(
    checked: &CheckedManifest,
    registry: &Registry,
    opts: &RunOptions,
    exe: &Path,
) -> Result<RunReport, RunError> {
    signals::install();
    let rt = &checked.manifest.runtime;
    let clock = opts.clock.unwrap_or(rt.clock);
    let seed = opts.seed.unwrap_or(rt.seed);
    let duration_ns = opts.duration_ns.or(rt.duration_ns);
    let domain = opts
        .domain
        .clone()
        .or(rt.domain.clone())
        .unwrap_or_else(fresh_domain);
    tracing::info!(
        domain = domain.as_str(),
        clock = clock.as_str(),
        "starting run of {}",
        checked.manifest.file
    );
    let mut report = base_report(checked, clock, seed);
    report.processes.push(ProcessReport {
        name: "main".into(),
        pid: std::process::id(),
        failure: None,
        restarts: 0,
    });

    let processes = checked.manifest.processes();
    let (here, children): (Vec<usize>, Vec<String>) = if clock == ClockKind::Sim {
        ((0..checked.manifest.actors.len()).collect(), Vec::new())
    } else {
        (
            group_members(checked, "main"),
            processes.into_iter().filter(|p| p != "main").collect(),
        )
    };
    // Children need time to start and open their ports before cycle 0.
    let threads_here = {
        let mut t: Vec<&str> = here
            .iter()
            .map(|&i| checked.manifest.actors[i].thread.as_str())
            .collect();
        t.sort();
        t.dedup();
        t.len()
    };
    let start_ns = if !children.is_empty() {
        clock::mono_ns() + 400_000_000
    } else if threads_here > 1 && clock == ClockKind::Real {
        clock::mono_ns() + 200_000_000
    } else {
        0 // a single scheduler starts as soon as its actors are ready
    };
    let tmp = std::env::temp_dir().join(format!("ambit-{domain}"));
    if !children.is_empty() {
        std::fs::create_dir_all(&tmp)?;
    }
    let mut spawned = Vec::new();
    for name in &children {
        let members = group_members(checked, name);
        let actors = &checked.manifest.actors;
        // A process restarts under the most permissive policy of its actors.
        let restart = members
            .iter()
            .map(|&i| actors[i].supervision.restart)
            .max_by_key(|r| match r {
                RestartPolicy::Never => 0,
                RestartPolicy::OnFailure => 1,
                RestartPolicy::Always => 2,
            });
        let restart_limit = members
            .iter()
            .map(|&i| actors[i].supervision.restart_limit)
            .max()
            .unwrap_or(0);
        let mut args: Vec<String> = vec![CHILD_COMMAND.into(), checked.manifest.file.clone()];
        args.extend([
            "--process".into(),
            name.clone(),
            "--domain".into(),
            domain.clone(),
            "--seed".into(),
            seed.to_string(),
        ]);
        args.extend(["--start-ns".into(), start_ns.to_string()]);
        if let Some(d) = duration_ns {
            args.extend(["--duration-ns".into(), d.to_string()]);
        }
        if let Some(t) = &opts.record_topics {
            args.extend(["--record-topics".into(), t.join(",")]);
        }
        if let Some((file, actors)) = &opts.replay {
            args.extend(["--replay".into(), file.display().to_string()]);
            args.extend(["--replace".into(), actors.join(",")]);
        }
        let spec = ChildSpec {
            name: name.clone(),
            exe: exe.to_path_buf(),
            args,
            report_out: tmp.join(format!("{name}.json")),
            record_part: opts.record.as_ref().map(|r| part_base(r, name)),
            restart: restart.unwrap_or_default(),
            restart_limit,
        };
        let child = ChildProcess::spawn(spec).map_err(|reason| RunError::Process {
            name: name.clone(),
            reason,
        })?;
        report.processes.push(ProcessReport {
            name: name.clone(),
            pid: child.pid,
            failure: None,
            restarts: 0,
        });
        spawned.push(child);
    }
    let all_children_ended = Arc::new(AtomicBool::new(false));
    let monitor =
        (!spawned.is_empty()).then(|| Monitor::start(spawned, all_children_ended.clone()));

    let recording = match &opts.record {
        Some(path) => {
            let hub = crate::recorder::RecordingHub::new(opts.record_topics.clone());
            hub.set_lossless(clock == ClockKind::Sim);
            let writer = crate::recorder::RecordingWriter::start(hub.clone(), path)
                .map_err(RunError::Bus)?;
            Some((writer, path.clone(), hub))
        }
        None => None,
    };
    let opts_here = GroupOptions {
        clock,
        duration_ns,
        seed,
        domain: domain.clone(),
        who: "main".into(),
        start_ns,
        stop: Default::default(),
        safe_mode: Default::default(),
        record: recording.as_ref().map(|(_, _, hub)| hub.clone()),
    };
    let outcome = if here.is_empty() {
        // Nothing runs in the launcher: wait for the children (or a signal).
        while !signals::stop_requested() && !all_children_ended.load(Ordering::Acquire) {
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(Default::default())
    } else {
        run_threads(checked, registry, &here, &opts_here)
    };

    let mut finished = monitor.map(Monitor::stop).unwrap_or_default();
    for c in finished.iter_mut() {
        let failure = c.finish(Duration::from_secs(5));
        let name = c.spec.name.clone();
        if let Some(f) = &failure {
            tracing::error!("process `{name}` (pid {}) failed: {f}", c.pid);
        }
        if let Some(p) = report.processes.iter_mut().find(|p| p.name == name) {
            p.failure = failure;
            p.restarts = c.restarts;
            p.pid = c.pid;
        }
        let out = &c.spec.report_out;
        match std::fs::read_to_string(out)
            .ok()
            .and_then(|s| serde_json::from_str::<RunReport>(&s).ok())
        {
            Some(part) => report.merge(part),
            None => tracing::warn!("process `{name}` left no report at {}", out.display()),
        }
        let _ = std::fs::remove_file(out);
    }
    let _ = std::fs::remove_dir(&tmp);
    if let Some((writer, path, _)) = recording {
        let (mut sink, dropped) = writer.stop().map_err(RunError::Bus)?;
        for part in finished.iter().flat_map(|c| c.parts.iter()) {
            if let Err(e) = sink.append_file(part) {
                tracing::warn!("recording part {} not merged: {e}", part.display());
            }
            let _ = std::fs::remove_file(part);
        }
        let messages = sink.finish().map_err(RunError::Bus)?;
        let r = report.recording.get_or_insert_with(Default::default);
        r.file = path.display().to_string();
        r.messages = messages;
        r.dropped += dropped;
    }
    report.safe_mode |= opts_here.safe_mode.load(Ordering::Relaxed);
    let outcome = outcome?;
    report.duration_ns = outcome.elapsed_ns;
    report.start_mono_ns = outcome.start_ns;
    let mut main = base_report(checked, clock, seed);
    main.actors = outcome.actors;
    main.topics = outcome.topics;
    main.results = outcome.results;
    main.scheduler_heap = outcome.scheduler_heap;
    main.scheduler_heap_window = outcome.scheduler_heap_window;
    main.window_time = outcome.window_time;
    report.merge(main);
    let order = |name: &str| {
        checked
            .manifest
            .actors
            .iter()
            .position(|a| a.name == name)
            .unwrap_or(usize::MAX)
    };
    report.actors.sort_by_key(|a| order(&a.name));
    Ok(report)
}

/// The body of a child process: runs one process group and writes its partial report.
pub fn run_child(
    checked: &CheckedManifest,
    registry: &Registry,
    process: &str,
    mut opts: GroupOptions,
    report_out: &Path,
    record: Option<(&Path, Option<Vec<String>>)>,
) -> Result<(), RunError> {
    signals::install();
    let members = group_members(checked, process);
    let writer = match record {
        Some((path, topics)) => {
            let hub = crate::recorder::RecordingHub::new(topics);
            opts.record = Some(hub.clone());
            Some(crate::recorder::RecordingWriter::start(hub, path).map_err(RunError::Bus)?)
        }
        None => None,
    };
    let outcome = run_threads(checked, registry, &members, &opts);
    let mut part = base_report(checked, opts.clock, opts.seed);
    if let Some(w) = writer {
        let (sink, dropped) = w.stop().map_err(RunError::Bus)?;
        sink.finish().map_err(RunError::Bus)?;
        part.recording = Some(crate::metrics::RecordingReport {
            dropped,
            ..Default::default()
        });
    }
    part.safe_mode = opts.safe_mode.load(Ordering::Relaxed);
    let outcome = outcome?;
    part.actors = outcome.actors;
    part.topics = outcome.topics;
    part.results = outcome.results;
    part.scheduler_heap = outcome.scheduler_heap;
    part.scheduler_heap_window = outcome.scheduler_heap_window;
    part.window_time = outcome.window_time;
    std::fs::write(
        report_out,
        serde_json::to_vec(&part).map_err(|e| RunError::Bus(e.to_string()))?,
    )?;
    Ok(())
}
