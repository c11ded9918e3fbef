//! What `task.come_to_me` remembers of a run and how it reports it:
//! [`RunLog`] (the episode log, the localisation errors), [`PathRecorder`] (top-down
//! paths of a few episodes) and [`results`] (`results.come_to_me`: the fields the experiment
//! names, the static/moving and final-window splits, the episode log, the paths).

use serde_json::{Value, json};

use super::world_actor::ComeToMeActorConfig;
use crate::body::Body;
use crate::criterion::CriterionTracker;
use crate::outcome::{EpisodeOutcome, Termination};
use crate::world::ComeToMeWorld;

/// Localisation errors are measured from this long after an episode's start, s (the
/// external camera's first fixes after the robot was placed).
pub const SETTLE_S: f64 = 0.5;

#[derive(Debug, Clone, Copy)]
struct Entry {
    outcome: EpisodeOutcome,
    fusion_error_m: Option<f64>,
    in_radius_s: Option<f64>,
}

/// The episode log and the fused pose's error against the truth.
#[derive(Debug, Clone)]
pub struct RunLog {
    entries: Vec<Entry>,
    sum: f64,
    n: u64,
    run_sum: f64,
    run_n: u64,
    run_max: f64,
    in_radius_s: Option<f64>,
}

impl RunLog {
    /// Room for `episodes` entries (reserved once).
    pub fn with_capacity(episodes: usize) -> Self {
        Self {
            entries: Vec::with_capacity(episodes.min(100_000)),
            sum: 0.0,
            n: 0,
            run_sum: 0.0,
            run_n: 0,
            run_max: 0.0,
            in_radius_s: None,
        }
    }

    /// One step: the fused robot position `estimate` (map, m) if any, against the truth;
    /// and the first time of the episode the robot is within `success_radius_m` (m).
    pub fn sample<B: Body>(
        &mut self,
        w: &ComeToMeWorld<B>,
        success_radius_m: f64,
        estimate: Option<(f64, f64)>,
    ) {
        if self.in_radius_s.is_none() {
            let (d, _) = w.robot_pose().range_bearing(w.human_position());
            if d <= success_radius_m {
                self.in_radius_s = Some(w.time_s());
            }
        }
        if let Some((x, y)) = estimate
            && w.time_s() >= SETTLE_S
        {
            let p = w.robot_pose();
            let e = (p.x - x).hypot(p.y - y);
            self.sum += e;
            self.n += 1;
            self.run_sum += e;
            self.run_n += 1;
            self.run_max = self.run_max.max(e);
        }
    }

    /// Closes the episode.
    pub fn end_episode(&mut self, outcome: &EpisodeOutcome) {
        let fusion_error_m = (self.n > 0).then(|| self.sum / self.n as f64);
        self.entries.push(Entry {
            outcome: *outcome,
            fusion_error_m,
            in_radius_s: self.in_radius_s.take(),
        });
        (self.sum, self.n) = (0.0, 0);
    }

    /// Episodes logged.
    pub fn len(&self) -> usize {
        self.entries.len()
    }
    /// Whether no episode ended yet.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

/// One path sample: `[t_s, robot_x, robot_y, robot_yaw, human_x, human_y, visible]`
/// (m, rad, map frame; `visible` the belief's visibility index, -1 without a belief).
pub type PathPoint = [f64; 7];

/// Records the current episode's path, subsampled, and keeps the first episode's, the
/// one at which the criterion was met, and the last completed one.
#[derive(Debug, Clone)]
pub struct PathRecorder {
    every: u32,
    tick: u32,
    current: Vec<PathPoint>,
    current_episode: u64,
    last: Vec<PathPoint>,
    last_episode: Option<u64>,
    kept: Vec<(u64, &'static str, Vec<PathPoint>)>,
    /// Buffers for the two kept paths (the first and the criterion's), allocated up
    /// front so that keeping one at an episode's end does not allocate.
    spare: Vec<Vec<PathPoint>>,
}

impl PathRecorder {
    /// Up to `capacity` samples per episode, one every `every` ticks.
    pub fn new(capacity: usize, every: u32) -> Self {
        Self {
            every: every.max(1),
            tick: 0,
            current: Vec::with_capacity(capacity),
            current_episode: 0,
            last: Vec::with_capacity(capacity),
            last_episode: None,
            kept: Vec::with_capacity(2),
            spare: vec![Vec::with_capacity(capacity), Vec::with_capacity(capacity)],
        }
    }

    fn push<B: Body>(&mut self, w: &ComeToMeWorld<B>, visible: Option<u32>) {
        if self.current.len() == self.current.capacity() {
            return; // never grows in the tick
        }
        let p = w.robot_pose();
        let h = w.human_position();
        let v = visible.map_or(-1.0, f64::from);
        self.current
            .push([w.time_s(), p.x, p.y, p.theta, h[0], h[1], v]);
    }

    /// Starts the episode the world was reset to.
    pub fn begin<B: Body>(&mut self, w: &ComeToMeWorld<B>, visible: Option<u32>) {
        self.current.clear();
        self.tick = 0;
        self.current_episode = w.episode().index;
        self.push(w, visible);
    }

    /// Records a step (every `every`-th, and always the last of an episode: `ended`).
    pub fn record<B: Body>(&mut self, w: &ComeToMeWorld<B>, ended: bool, visible: Option<u32>) {
        self.tick += 1;
        if self.tick.is_multiple_of(self.every) || ended {
            self.push(w, visible);
        }
    }

    /// Closes episode `index`: kept if it is the first or the criterion's; always the
    /// last completed one.
    pub fn end_episode(&mut self, index: u64, criterion_met: bool, _last: bool) {
        if index == 0 {
            self.keep(index, "first");
        }
        if criterion_met {
            self.keep(index, "criterion");
        }
        std::mem::swap(&mut self.current, &mut self.last);
        self.last_episode = Some(index);
    }

    fn keep(&mut self, index: u64, why: &'static str) {
        // The first episode and the criterion's (met once) are all that is kept.
        let mut path = self.spare.pop().unwrap_or_default();
        path.extend_from_slice(&self.current);
        self.kept.push((index, why, path));
    }

    /// The kept paths as JSON, in episode order.
    pub fn to_json(&self) -> Vec<Value> {
        let mut out: Vec<Value> = self
            .kept
            .iter()
            .map(|(e, why, s)| json!({"episode": e, "why": why, "samples": s}))
            .collect();
        if let Some(e) = self.last_episode
            && !self.kept.iter().any(|(k, _, _)| *k == e)
        {
            out.push(json!({"episode": e, "why": "last", "samples": self.last}));
        }
        out
    }
}

fn termination(t: Termination) -> &'static str {
    match t {
        Termination::Reached => "reached",
        Termination::Fell => "fell",
        Termination::Timeout => "timeout",
    }
}

/// Mean time from first entering the success radius to the end, s, over the episodes
/// of the final window that were reached (in time or not): what stopping and facing
/// cost once the robot got there. `None` without such episodes.
fn final_settle_s(log: &RunLog, window: usize) -> Option<f64> {
    let start = log.entries.len().saturating_sub(window);
    let settle: Vec<f64> = log.entries[start..]
        .iter()
        .filter(|e| e.outcome.termination == Termination::Reached)
        .filter_map(|e| e.in_radius_s.map(|t| e.outcome.time_s - t))
        .collect();
    (!settle.is_empty()).then(|| settle.iter().sum::<f64>() / settle.len() as f64)
}

/// `results.come_to_me`: the criterion report's fields, the run's sim and wall time,
/// the episode log and the kept paths.
pub fn results(
    config: &ComeToMeActorConfig,
    tracker: &CriterionTracker,
    log: &RunLog,
    paths: &PathRecorder,
    sim_seconds: f64,
    wall_seconds: f64,
) -> Value {
    let r = tracker.report();
    let episode_log: Vec<Value> = log
        .entries
        .iter()
        .map(|e| {
            let o = &e.outcome;
            json!({
                "index": o.index, "moving_human": o.moving_human,
                "termination": termination(o.termination), "success": o.success(),
                "time_s": o.time_s, "optimal_s": o.optimal_s, "time_limit_s": o.time_limit_s,
                "return": o.return_sum, "walked_m": o.walked_m,
                "final_distance_m": o.final_distance_m,
                "odometry_error_m": o.odometry_error_m, "fusion_error_m": e.fusion_error_m,
                "in_radius_s": e.in_radius_s,
            })
        })
        .collect();
    let n = log.entries.len().max(1) as f64;
    let drift = log
        .entries
        .iter()
        .map(|e| e.outcome.odometry_error_m)
        .sum::<f64>()
        / n;
    json!({
        "condition": config.condition.name(),
        "final_settle_s": final_settle_s(log, config.criterion.final_window),
        "episodes": r.episodes,
        "successes": r.successes,
        "successes_only": r.successes_only,
        "episodes_to_criterion": r.episodes_to_criterion,
        "episodes_to_criterion_success_only": r.episodes_to_criterion_success_only,
        "final_success_rate": r.final_success_rate,
        "final_success_only_rate": r.final_success_only_rate,
        "final_success_rate_static": r.final_success_rate_static,
        "final_success_rate_moving": r.final_success_rate_moving,
        "mean_time_to_goal_s": r.mean_time_to_goal_s,
        "time_to_goal_over_optimal": r.time_to_goal_over_optimal,
        "final_time_to_goal_over_optimal": r.final_time_to_goal_over_optimal,
        "falls": r.falls,
        "falls_after_criterion": r.falls_after_criterion,
        "sim_seconds": sim_seconds,
        "episode_seconds": r.sim_seconds,
        "wall_seconds": wall_seconds,
        "sim_speedup": if wall_seconds > 0.0 { sim_seconds / wall_seconds } else { 0.0 },
        "budget": config.episodes,
        "localisation": {
            "odometry_drift_m_mean": drift,
            "fusion_error_m_mean": (log.run_n > 0).then(|| log.run_sum / log.run_n as f64),
            "fusion_error_m_max": (log.run_n > 0).then_some(log.run_max),
        },
        "episode_log": episode_log,
        "paths": paths.to_json(),
    })
}
