//! The learning progress a person sees on stderr: episode, success rate over the
//! criterion's window, and the episode at which the criterion was reached.
//!
//! - [`ProgressLine`]: one state, as a bar (stderr is a TTY) or a plain line (it is
//!   not: logs, and the experiment's parent process, which parses the plain form), with
//!   the wall time so far and the whole run's expected wall time (display only: timing
//!   never feeds back into the run).
//! - [`EpisodeWatch`]: `ambit run`'s hook: a thread that subscribes to the run's
//!   `task/episode` topic ([`TaskEpisode`], the task's own window rate and criterion)
//!   on the bus and draws the progress at each episode end.

use std::io::{IsTerminal as _, Write as _};
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use ambit_runtime::Bus;
use ambit_runtime::metrics::TopicCounters;
use ambit_schemas::{Message, TaskEpisode};

use super::plot::WINDOW;

/// The topic the task actor publishes one outcome per episode on.
pub const EPISODE_TOPIC: &str = "task/episode";

/// One progress state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProgressLine {
    /// Episodes done.
    pub episode: u64,
    /// The episode budget, if known.
    pub budget: Option<u64>,
    /// Success rate over the last [`WINDOW`] episodes, 0..1.
    pub window_success: f64,
    /// Episode count at which the criterion was reached.
    pub criterion_at: Option<u64>,
    /// Wall time since the run started, s (`None`: not measured).
    pub elapsed_s: Option<f64>,
}

const PLAIN_PREFIX: &str = "progress: episode ";

/// Whole seconds of a wall time for display, s.
fn secs(s: f64) -> String {
    format!("{:.0} s", s.max(0.0))
}

impl ProgressLine {
    /// The whole run's expected wall time, s: the time so far extrapolated from the
    /// episodes done to the budget (`None` without a budget, a time or an episode).
    pub fn expected_s(&self) -> Option<f64> {
        let (b, t) = (self.budget?, self.elapsed_s?);
        (self.episode > 0).then(|| t * b as f64 / self.episode as f64)
    }

    /// `elapsed 31 s  expected ~103 s` (`sep` between the two), or `elapsed 31 s`
    /// without a budget; empty when not timed.
    fn timing(&self, sep: &str) -> String {
        let Some(t) = self.elapsed_s else {
            return String::new();
        };
        match self.expected_s() {
            Some(e) => format!("elapsed {}{sep}expected ~{}", secs(t), secs(e)),
            None => format!("elapsed {}", secs(t)),
        }
    }

    /// The plain form, e.g. `progress: episode 37/400 success(last 20) 0.450 criterion
    /// at 30 elapsed 9 s expected ~97 s` (or `criterion -`; no times when not timed).
    pub fn plain(&self) -> String {
        let timing = self.timing(" ");
        format!(
            "{PLAIN_PREFIX}{}/{} success(last {WINDOW}) {:.3} criterion {}{}{timing}",
            self.episode,
            self.budget.map_or("?".into(), |b| b.to_string()),
            self.window_success,
            self.criterion_at.map_or("-".into(), |c| format!("at {c}")),
            if timing.is_empty() { "" } else { " " },
        )
    }

    /// Parses [`ProgressLine::plain`] (anywhere in `line`); `None` for other lines.
    pub fn parse(line: &str) -> Option<Self> {
        let rest = &line[line.find(PLAIN_PREFIX)? + PLAIN_PREFIX.len()..];
        let mut w = rest.split_whitespace();
        let (ep, budget) = w.next()?.split_once('/')?;
        let _ = w.next()?; // success(last N)
        let _ = w.next()?;
        let window_success = w.next()?.parse().ok()?;
        if w.next()? != "criterion" {
            return None;
        }
        let criterion_at = match w.next()? {
            "-" => None,
            "at" => Some(w.next()?.parse().ok()?),
            _ => return None,
        };
        let elapsed_s = match (w.next(), w.next()) {
            (Some("elapsed"), Some(t)) => t.parse().ok(),
            _ => None,
        };
        Some(Self {
            episode: ep.parse().ok()?,
            budget: budget.parse().ok(),
            window_success,
            criterion_at,
            elapsed_s,
        })
    }

    /// The bar form (no newline), `label` first when given.
    pub fn bar(&self, label: &str) -> String {
        const CELLS: usize = 24;
        let filled = match self.budget {
            Some(b) if b > 0 => ((self.episode.min(b) as f64 / b as f64) * CELLS as f64) as usize,
            _ => 0,
        };
        let timing = self.timing("  ");
        format!(
            "{label}[{}{}] episode {}/{}  success(last {WINDOW}) {:>3.0}%  criterion {}{}{timing}",
            "#".repeat(filled),
            ".".repeat(CELLS - filled),
            self.episode,
            self.budget.map_or("?".into(), |b| b.to_string()),
            self.window_success * 100.0,
            self.criterion_at
                .map_or("not yet".into(), |c| format!("at episode {c}")),
            if timing.is_empty() { "" } else { "  " },
        )
    }
}

/// Draws progress states on stderr: one redrawn bar on a TTY, plain lines otherwise.
pub struct Progress {
    tty: bool,
    drawn: bool,
}

impl Default for Progress {
    fn default() -> Self {
        Self::new()
    }
}

impl Progress {
    /// Draws as the stderr it finds (TTY or not).
    pub fn new() -> Self {
        Self {
            tty: std::io::stderr().is_terminal(),
            drawn: false,
        }
    }

    /// Whether the bar form is used.
    pub fn is_tty(&self) -> bool {
        self.tty
    }

    /// Draws one line of text: redraws the bar on a TTY, prints a line otherwise.
    pub fn draw_text(&mut self, bar: &str, plain: &str) {
        let mut e = std::io::stderr().lock();
        if self.tty {
            let _ = write!(e, "\r\x1b[2K{bar}");
            self.drawn = true;
        } else {
            let _ = writeln!(e, "{plain}");
        }
        let _ = e.flush();
    }

    /// Draws a progress state.
    pub fn draw(&mut self, p: &ProgressLine) {
        self.draw_text(&p.bar(""), &p.plain());
    }

    /// Ends the bar's line so later output starts on a fresh one.
    pub fn finish(&mut self) {
        if self.drawn {
            eprintln!();
            self.drawn = false;
        }
    }
}

impl ProgressLine {
    /// The state after an episode end of the task, `elapsed_s` into the run (s).
    pub fn of(m: &TaskEpisode, elapsed_s: Option<f64>) -> Self {
        Self {
            episode: m.episode + 1,
            budget: (m.budget > 0).then_some(m.budget),
            window_success: m.window_success_rate,
            criterion_at: (m.episodes_to_criterion > 0).then_some(m.episodes_to_criterion),
            elapsed_s,
        }
    }
}

/// `ambit run`'s progress hook: a thread subscribed to `task/episode` in `domain`.
pub struct EpisodeWatch {
    stop: Arc<AtomicBool>,
    handle: Option<std::thread::JoinHandle<()>>,
}

impl EpisodeWatch {
    /// Starts watching `task/episode` of `domain`; draws a state per episode end, timed
    /// from now (the run's start).
    pub fn start(domain: String) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let started = Instant::now();
        let handle = std::thread::Builder::new()
            .name("ambit-progress".into())
            .spawn(move || watch(&domain, &s, started))
            .ok();
        Self { stop, handle }
    }

    /// Reads what is left on the topic, draws it, and ends the bar.
    pub fn finish(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn watch(domain: &str, stop: &AtomicBool, started: Instant) {
    let Ok(bus) = Bus::new(domain, &format!("progress{}", std::process::id())) else {
        return;
    };
    let counters = Rc::new(TopicCounters {
        topic: EPISODE_TOPIC.into(),
        type_name: TaskEpisode::TYPE_NAME,
        ..Default::default()
    });
    // The topic exists once the run has built its actors: retry until then.
    let mut sub = loop {
        match bus.join::<TaskEpisode>(EPISODE_TOPIC, counters.clone()) {
            Ok(s) => break s,
            Err(_) if stop.load(Ordering::Relaxed) => return,
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
    };
    let mut progress = Progress::new();
    loop {
        let last_pass = stop.load(Ordering::Relaxed);
        let mut latest = None;
        let drained = sub.drain(|m| {
            if m.is_end() {
                latest = Some(ProgressLine::of(m, Some(started.elapsed().as_secs_f64())));
            }
        });
        if let Some(p) = latest {
            progress.draw(&p);
        }
        if drained.is_err() || last_pass {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    progress.finish();
}

/// The `episodes` budget in a TOML config: a top-level `episodes` or one in a table
/// one level down (e.g. `config.task.episodes`).
pub fn config_episodes(config: &toml::Value) -> Option<u64> {
    let direct = |v: &toml::Value| {
        v.get("episodes")
            .and_then(toml::Value::as_integer)
            .and_then(|e| u64::try_from(e).ok())
    };
    direct(config).or_else(|| {
        config
            .as_table()?
            .values()
            .filter(|v| v.is_table())
            .find_map(direct)
    })
}

/// For a run whose manifest publishes [`TaskEpisode`]s on [`EPISODE_TOPIC`]: the
/// publishing actor's index and its configured episode budget.
pub fn episode_topic(checked: &ambit_runtime::CheckedManifest) -> Option<(usize, Option<u64>)> {
    let b = checked.bindings.iter().find(|b| {
        b.topic == EPISODE_TOPIC
            && b.direction == ambit_runtime::Direction::Publish
            && b.type_name == TaskEpisode::TYPE_NAME
    })?;
    Some((
        b.actor,
        config_episodes(&checked.manifest.actors[b.actor].config),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_line_parses_back() {
        for p in [
            ProgressLine {
                episode: 37,
                budget: Some(400),
                window_success: 0.45,
                criterion_at: None,
                elapsed_s: None,
            },
            ProgressLine {
                episode: 120,
                budget: Some(400),
                window_success: 0.5,
                criterion_at: Some(100),
                elapsed_s: Some(31.0),
            },
            ProgressLine {
                episode: 120,
                budget: None,
                window_success: 0.95,
                criterion_at: Some(112),
                elapsed_s: None,
            },
        ] {
            let line = format!("[context seed 3] {}", p.plain());
            assert_eq!(ProgressLine::parse(&line), Some(p), "{line}");
        }
        assert_eq!(ProgressLine::parse("INFO starting run"), None);
    }

    #[test]
    fn an_episode_end_becomes_a_one_based_state() {
        let m = TaskEpisode {
            episode: 19,
            budget: 400,
            episodes_to_criterion: 0,
            phase: TaskEpisode::END,
            window_success_rate: 0.85,
            ..Default::default()
        };
        let p = ProgressLine::of(&m, None);
        assert_eq!((p.episode, p.budget, p.criterion_at), (20, Some(400), None));
        let m = TaskEpisode {
            episodes_to_criterion: 20,
            budget: 0,
            ..m
        };
        assert_eq!(
            (
                ProgressLine::of(&m, None).criterion_at,
                ProgressLine::of(&m, None).budget
            ),
            (Some(20), None)
        );
    }

    #[test]
    fn the_line_shows_elapsed_and_expected_wall_time() {
        let p = ProgressLine {
            episode: 120,
            budget: Some(400),
            window_success: 0.5,
            criterion_at: None,
            elapsed_s: Some(31.0),
        };
        // 31 s for 120 of 400 episodes: 31 * 400 / 120 = 103.3 s for the run
        assert_eq!(p.expected_s().map(f64::round), Some(103.0));
        assert!(
            p.plain()
                .ends_with("criterion - elapsed 31 s expected ~103 s"),
            "{}",
            p.plain()
        );
        assert!(
            p.bar("").ends_with("episode 120/400  success(last 20)  50%  criterion not yet  elapsed 31 s  expected ~103 s"),
            "{}",
            p.bar("")
        );
        let no_budget = ProgressLine { budget: None, ..p };
        assert_eq!(no_budget.expected_s(), None);
        assert!(no_budget.plain().ends_with("criterion - elapsed 31 s"));
        let untimed = ProgressLine {
            elapsed_s: None,
            ..p
        };
        assert!(
            untimed.plain().ends_with("criterion -"),
            "{}",
            untimed.plain()
        );
    }
}
