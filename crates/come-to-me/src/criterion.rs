//! Learning-criterion tracking over a run of episodes.

use super::outcome::EpisodeOutcome;
use serde::{Deserialize, Serialize};

/// Watches a run of episodes for the criterion "success rate over the last `window`
/// consecutive episodes >= `threshold`", under both the full criterion (in time) and
/// the success-only one, and sums up the run.
#[derive(Debug, Clone)]
pub struct CriterionTracker {
    window: usize,
    threshold: f64,
    final_window: usize,
    outcomes: Vec<EpisodeOutcome>,
    to_criterion: Option<u64>,
    to_criterion_success_only: Option<u64>,
}

/// The run's summary (the fields of the report's `results.come_to_me`, and more).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CriterionReport {
    /// Episodes run.
    pub episodes: u64,
    /// Successful episodes (full criterion).
    pub successes: u64,
    /// Episodes reached regardless of time (success-only criterion).
    pub successes_only: u64,
    /// The 1-based count of episodes after which the success rate over the last
    /// `window` episodes first reached the threshold (full criterion); `None` if never.
    pub episodes_to_criterion: Option<u64>,
    /// The same for the success-only criterion.
    pub episodes_to_criterion_success_only: Option<u64>,
    /// Success rate (full criterion) over the last `final_window` episodes (fewer if the
    /// run is shorter).
    pub final_success_rate: f64,
    /// Success-only rate over the last `final_window` episodes.
    pub final_success_only_rate: f64,
    /// `final_success_rate` over the final window's static-human episodes only (`None`:
    /// none in the window).
    pub final_success_rate_static: Option<f64>,
    /// The same over its walking-human episodes.
    pub final_success_rate_moving: Option<f64>,
    /// Mean episode time of the successful episodes (full criterion), s; `None` if none.
    pub mean_time_to_goal_s: Option<f64>,
    /// Mean of time / optimal time over the successful episodes; `None` if none.
    pub time_to_goal_over_optimal: Option<f64>,
    /// The same two over the successful episodes of the final window.
    pub final_time_to_goal_over_optimal: Option<f64>,
    /// Falls in the run.
    pub falls: u64,
    /// Falls in episodes after the full criterion was met (0 if never met).
    pub falls_after_criterion: u64,
    /// Simulated seconds over all episodes.
    pub sim_seconds: f64,
}

impl CriterionTracker {
    /// A tracker; the experiment's criterion is `new(20, 0.9, 50)`.
    pub fn new(window: usize, threshold: f64, final_window: usize) -> Self {
        Self {
            window: window.max(1),
            threshold,
            final_window: final_window.max(1),
            outcomes: Vec::new(),
            to_criterion: None,
            to_criterion_success_only: None,
        }
    }

    /// Room for `episodes` outcomes, so a run within its budget never grows the list
    /// in a tick.
    pub fn with_episodes(mut self, episodes: usize) -> Self {
        self.outcomes.reserve_exact(episodes);
        self
    }

    /// Adds the next episode's outcome (episodes in order).
    pub fn push(&mut self, outcome: EpisodeOutcome) {
        self.outcomes.push(outcome);
        let n = self.outcomes.len();
        if n < self.window {
            return;
        }
        let last = &self.outcomes[n - self.window..];
        let need = self.threshold * self.window as f64 - 1e-9;
        if self.to_criterion.is_none() && last.iter().filter(|o| o.success()).count() as f64 >= need
        {
            self.to_criterion = Some(n as u64);
        }
        if self.to_criterion_success_only.is_none()
            && last.iter().filter(|o| o.success_only()).count() as f64 >= need
        {
            self.to_criterion_success_only = Some(n as u64);
        }
    }

    /// The episodes so far.
    pub fn outcomes(&self) -> &[EpisodeOutcome] {
        &self.outcomes
    }

    /// Episodes to the full criterion so far.
    pub fn episodes_to_criterion(&self) -> Option<u64> {
        self.to_criterion
    }

    /// The success rate (full criterion) over the last `window` episodes so far.
    pub fn window_success_rate(&self) -> f64 {
        let n = self.outcomes.len();
        let last = &self.outcomes[n.saturating_sub(self.window)..];
        rate(last, EpisodeOutcome::success)
    }

    /// The summary.
    pub fn report(&self) -> CriterionReport {
        let o = &self.outcomes;
        let fin = &o[o.len().saturating_sub(self.final_window)..];
        let succ: Vec<&EpisodeOutcome> = o.iter().filter(|e| e.success()).collect();
        let mean = |v: &[&EpisodeOutcome], f: fn(&EpisodeOutcome) -> f64| {
            (!v.is_empty()).then(|| v.iter().map(|e| f(e)).sum::<f64>() / v.len() as f64)
        };
        let fin_succ: Vec<&EpisodeOutcome> = fin.iter().filter(|e| e.success()).collect();
        let split = |moving: bool| {
            let (n, k) = fin
                .iter()
                .filter(|e| e.moving_human == moving)
                .fold((0usize, 0usize), |(n, k), e| {
                    (n + 1, k + usize::from(e.success()))
                });
            (n > 0).then(|| k as f64 / n as f64)
        };
        CriterionReport {
            episodes: o.len() as u64,
            successes: succ.len() as u64,
            successes_only: o.iter().filter(|e| e.success_only()).count() as u64,
            episodes_to_criterion: self.to_criterion,
            episodes_to_criterion_success_only: self.to_criterion_success_only,
            final_success_rate: rate(fin, EpisodeOutcome::success),
            final_success_only_rate: rate(fin, EpisodeOutcome::success_only),
            final_success_rate_static: split(false),
            final_success_rate_moving: split(true),
            mean_time_to_goal_s: mean(&succ, |e| e.time_s),
            time_to_goal_over_optimal: mean(&succ, |e| e.time_over_optimal()),
            final_time_to_goal_over_optimal: mean(&fin_succ, |e| e.time_over_optimal()),
            falls: o.iter().filter(|e| e.fell()).count() as u64,
            falls_after_criterion: self.to_criterion.map_or(0, |k| {
                o[k as usize..].iter().filter(|e| e.fell()).count() as u64
            }),
            sim_seconds: o.iter().map(|e| e.time_s).sum(),
        }
    }
}

fn rate(v: &[EpisodeOutcome], f: fn(&EpisodeOutcome) -> bool) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().filter(|e| f(e)).count() as f64 / v.len() as f64
    }
}
