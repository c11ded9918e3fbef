//! The learning progress a person sees on stderr: episode, success rate over the
//! criterion's window, and the episode at which the criterion was reached.
//!
//! - [`WindowTracker`]: the numbers, from a stream of episode successes.
//! - [`ProgressLine`]: one state, as a bar (stderr is a TTY) or a plain line (it is
//!   not: logs, and the experiment's parent process, which parses the plain form).
//! - [`EpisodeWatch`]: `ambit run`'s hook: a thread that subscribes to the run's
//!   `task/episode` topic on the bus and draws the progress of each new episode.

use std::collections::VecDeque;
use std::io::{IsTerminal as _, Write as _};
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use ambit_runtime::Bus;
use ambit_runtime::metrics::TopicCounters;
use ambit_schemas::Message;
use serde_json::Value;

use super::plot::{CRITERION, WINDOW};

/// The topic the task actor publishes one outcome per episode on.
pub const EPISODE_TOPIC: &str = "task/episode";

/// Success rate over the last [`WINDOW`] episodes and the first episode count at which
/// it reached [`CRITERION`] (the same rule as `task::CriterionTracker`).
#[derive(Debug, Clone, Default)]
pub struct WindowTracker {
    last: VecDeque<bool>,
    episodes: u64,
    criterion_at: Option<u64>,
}

impl WindowTracker {
    /// Adds the next episode's success.
    pub fn push(&mut self, success: bool) {
        self.episodes += 1;
        if self.last.len() == WINDOW {
            self.last.pop_front();
        }
        self.last.push_back(success);
        let hits = self.last.iter().filter(|s| **s).count() as f64;
        if self.criterion_at.is_none()
            && self.last.len() == WINDOW
            && hits >= CRITERION * WINDOW as f64 - 1e-9
        {
            self.criterion_at = Some(self.episodes);
        }
    }

    /// The state to draw.
    pub fn line(&self, budget: Option<u64>) -> ProgressLine {
        let n = self.last.len().max(1) as f64;
        ProgressLine {
            episode: self.episodes,
            budget,
            window_success: self.last.iter().filter(|s| **s).count() as f64 / n,
            criterion_at: self.criterion_at,
        }
    }
}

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
}

const PLAIN_PREFIX: &str = "progress: episode ";

impl ProgressLine {
    /// The plain form, e.g.
    /// `progress: episode 37/400 success(last 20) 0.450 criterion at 30` (or `criterion -`).
    pub fn plain(&self) -> String {
        format!(
            "{PLAIN_PREFIX}{}/{} success(last {WINDOW}) {:.3} criterion {}",
            self.episode,
            self.budget.map_or("?".into(), |b| b.to_string()),
            self.window_success,
            self.criterion_at.map_or("-".into(), |c| format!("at {c}"))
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
        Some(Self {
            episode: ep.parse().ok()?,
            budget: budget.parse().ok(),
            window_success,
            criterion_at,
        })
    }

    /// The bar form (no newline), `label` first when given.
    pub fn bar(&self, label: &str) -> String {
        const CELLS: usize = 24;
        let filled = match self.budget {
            Some(b) if b > 0 => ((self.episode.min(b) as f64 / b as f64) * CELLS as f64) as usize,
            _ => 0,
        };
        format!(
            "{label}[{}{}] episode {}/{}  success(last {WINDOW}) {:>3.0}%  criterion {}",
            "#".repeat(filled),
            ".".repeat(CELLS - filled),
            self.episode,
            self.budget.map_or("?".into(), |b| b.to_string()),
            self.window_success * 100.0,
            self.criterion_at
                .map_or("not yet".into(), |c| format!("at episode {c}"))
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

/// The fields of one `task/episode` sample the progress needs: (index, success).
/// Accepts `index` or `episode` for the index, and a bool or 0/1 for `success`.
pub fn episode_fields(v: &Value) -> Option<(u64, bool)> {
    let index = v
        .get("index")
        .or_else(|| v.get("episode"))
        .and_then(Value::as_u64)?;
    let s = v.get("success")?;
    let success = s.as_bool().or_else(|| s.as_f64().map(|x| x > 0.5))?;
    Some((index, success))
}

/// `ambit run`'s progress hook: a thread subscribed to `task/episode` in `domain`.
pub struct EpisodeWatch {
    stop: Arc<AtomicBool>,
    handle: Option<std::thread::JoinHandle<()>>,
}

impl EpisodeWatch {
    /// Starts watching `task/episode` (payload type `type_name`) of `domain`; draws a
    /// state per new episode index.
    pub fn start(domain: String, type_name: &str, budget: Option<u64>) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let type_name = type_name.to_string();
        let handle = std::thread::Builder::new()
            .name("ambit-progress".into())
            .spawn(move || watch(&domain, &type_name, budget, &s))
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

fn watch(domain: &str, type_name: &str, budget: Option<u64>, stop: &AtomicBool) {
    fn go<T: Message>(domain: &str, budget: Option<u64>, stop: &AtomicBool) {
        let Ok(bus) = Bus::new(domain, &format!("progress{}", std::process::id())) else {
            return;
        };
        let counters = Rc::new(TopicCounters {
            topic: EPISODE_TOPIC.into(),
            type_name: T::TYPE_NAME,
            ..Default::default()
        });
        // The topic exists once the run has built its actors: retry until then.
        let mut sub = loop {
            match bus.join::<T>(EPISODE_TOPIC, counters.clone()) {
                Ok(s) => break s,
                Err(_) if stop.load(Ordering::Relaxed) => return,
                Err(_) => std::thread::sleep(Duration::from_millis(20)),
            }
        };
        let mut tracker = WindowTracker::default();
        let mut progress = Progress::new();
        let mut next_index = 0u64;
        loop {
            let last_pass = stop.load(Ordering::Relaxed);
            let mut fresh = false;
            let drained = sub.drain(|m| {
                let v = serde_json::to_value(m).unwrap_or(Value::Null);
                // A task may republish its latest outcome: count each index once.
                if let Some((index, success)) = episode_fields(&v)
                    && index >= next_index
                {
                    next_index = index + 1;
                    tracker.push(success);
                    fresh = true;
                }
            });
            if fresh {
                progress.draw(&tracker.line(budget));
            }
            if drained.is_err() || last_pass {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        progress.finish();
    }
    macro_rules! dispatch {
        ($t:ty) => {
            if type_name == <$t as Message>::TYPE_NAME {
                return go::<$t>(domain, budget, stop);
            }
        };
    }
    ambit_schemas::for_each_message_type!(dispatch);
    tracing::warn!("no progress: `{EPISODE_TOPIC}` carries `{type_name}`, unknown to this build");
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

/// For a run whose manifest publishes [`EPISODE_TOPIC`]: its payload type and the
/// publishing actor's episode budget.
pub fn episode_topic(
    checked: &ambit_runtime::CheckedManifest,
) -> Option<(&'static str, Option<u64>)> {
    let b = checked
        .bindings
        .iter()
        .find(|b| b.topic == EPISODE_TOPIC && b.direction == ambit_runtime::Direction::Publish)?;
    let budget = config_episodes(&checked.manifest.actors[b.actor].config);
    Some((b.type_name, budget))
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
            },
            ProgressLine {
                episode: 120,
                budget: None,
                window_success: 0.95,
                criterion_at: Some(112),
            },
        ] {
            let line = format!("[context seed 3] {}", p.plain());
            assert_eq!(ProgressLine::parse(&line), Some(p), "{line}");
        }
        assert_eq!(ProgressLine::parse("INFO starting run"), None);
    }

    #[test]
    fn criterion_needs_a_full_window_at_ninety_percent() {
        let mut t = WindowTracker::default();
        // 18 successes then 2 failures: the 20th episode completes a 90% window.
        for k in 0..20 {
            t.push(k < 18);
            assert_eq!(
                t.line(None).criterion_at,
                (k == 19).then_some(20),
                "episode {}",
                k + 1
            );
        }
        // Later failures keep the first episode count and lower the window's rate.
        t.push(false);
        let l = t.line(Some(400));
        assert_eq!((l.episode, l.criterion_at), (21, Some(20)));
        assert!((l.window_success - 17.0 / 20.0).abs() < 1e-12);
    }

    #[test]
    fn episode_fields_accept_bool_or_number() {
        let v = serde_json::json!({"index": 4, "success": 1u8});
        assert_eq!(episode_fields(&v), Some((4, true)));
        let v = serde_json::json!({"episode": 5, "success": false});
        assert_eq!(episode_fields(&v), Some((5, false)));
        assert_eq!(episode_fields(&serde_json::json!({"index": 1})), None);
    }
}
