//! The come-to-me experiment's numbers: one run's `results.come_to_me` read from its
//! report, and the medians over seeds per condition with the ratio between them.
//!
//! Pure (no processes, no files but the report being read), so the tests can feed it
//! hand-made reports with known answers.

use std::path::Path;

use anyhow::{Context as _, Result, anyhow, bail};
use serde_json::{Value, json};

/// The two conditions, in the order the experiment prints them.
pub const CONDITIONS: [&str; 2] = ["context", "no_context"];

/// One episode of a run, as the learning curve needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeRow {
    /// Episode index, from 0.
    pub index: u64,
    /// Success under the full criterion (in time, no fall).
    pub success: bool,
}

/// One sample of a top-down path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Episode time, s.
    pub t_s: f64,
    /// Robot's true map position, m.
    pub robot: [f64; 2],
    /// Human's true map position, m.
    pub human: [f64; 2],
    /// Whether the robot's belief had not the human in view (never seen, lost left or
    /// right: visibility index 1..=3; 0 is visible, -1 no belief).
    pub lost: bool,
}

/// The path of one episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodePath {
    /// Episode index.
    pub episode: u64,
    /// Samples in time order.
    pub samples: Vec<PathPoint>,
}

/// One seed's `results.come_to_me`, the fields the experiment uses.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// The run's seed.
    pub seed: u64,
    /// Episodes run.
    pub episodes: u64,
    /// Episodes to the full criterion (`None`: never reached).
    pub episodes_to_criterion: Option<u64>,
    /// Episodes to the success-only criterion (`None`: never reached or not reported).
    pub episodes_to_criterion_success_only: Option<u64>,
    /// Success rate over the run's final window, 0..1.
    pub final_success_rate: f64,
    /// Mean time to goal over optimal time (`None`: no success).
    pub time_to_goal_over_optimal: Option<f64>,
    /// The same over the successes of the final window (the learned policy's).
    pub final_time_to_goal_over_optimal: Option<f64>,
    /// Final window: mean time from first within the success radius to the end, s.
    pub final_settle_s: Option<f64>,
    /// Final-window success rate over static-human / walking-human episodes (`None`:
    /// not reported, or none of that kind in the window).
    pub final_success_rate_static: Option<f64>,
    /// See `final_success_rate_static`.
    pub final_success_rate_moving: Option<f64>,
    /// Falls after the criterion was met.
    pub falls_after_criterion: u64,
    /// Largest |q| of the learner, when reported.
    pub max_abs_q: Option<f64>,
    /// The per-episode log (may be empty).
    pub episode_log: Vec<EpisodeRow>,
    /// A few episodes' paths (may be empty).
    pub paths: Vec<EpisodePath>,
}

fn opt_u64(v: &Value, key: &str, what: &str) -> Result<Option<u64>> {
    match v.get(key) {
        None | Some(Value::Null) => Ok(None),
        Some(x) => x
            .as_u64()
            .map(Some)
            .ok_or_else(|| anyhow!("{what}: `{key}` is {x}, expected a whole number or null")),
    }
}

fn opt_f64(v: &Value, key: &str, what: &str) -> Result<Option<f64>> {
    match v.get(key) {
        None | Some(Value::Null) => Ok(None),
        Some(x) => x
            .as_f64()
            .map(Some)
            .ok_or_else(|| anyhow!("{what}: `{key}` is {x}, expected a number or null")),
    }
}

fn truthy(v: &Value) -> bool {
    v.as_bool()
        .unwrap_or_else(|| v.as_f64().is_some_and(|x| x > 0.5))
}

fn parse_sample(s: &Value) -> Option<PathPoint> {
    if let Some(a) = s.as_array() {
        // Contract: [t_s, robot_x, robot_y, robot_yaw, human_x, human_y, visible].
        let n = |i: usize| a.get(i).and_then(Value::as_f64);
        return Some(PathPoint {
            t_s: n(0)?,
            robot: [n(1)?, n(2)?],
            human: [n(4)?, n(5)?],
            lost: n(6).is_some_and(|v| v >= 1.0),
        });
    }
    // The headless PathSample's object form.
    let robot = s.get("robot")?;
    let human = s.get("human")?.as_array()?;
    Some(PathPoint {
        t_s: s.get("t_s")?.as_f64()?,
        robot: [robot.get("x")?.as_f64()?, robot.get("y")?.as_f64()?],
        human: [human.first()?.as_f64()?, human.get(1)?.as_f64()?],
        lost: s
            .get("own_visibility")
            .and_then(Value::as_str)
            .is_some_and(|v| !v.eq_ignore_ascii_case("visible")),
    })
}

/// The largest |q| any learner of the run reported (`results.<learner>.max_abs_q`, as
/// `learning.fql` writes it); `None` for a run without a learner (the expert).
fn learner_max_abs_q(report: &Value, what: &str) -> Result<Option<f64>> {
    let mut max: Option<f64> = None;
    if let Some(results) = report.get("results").and_then(Value::as_object) {
        for (name, r) in results {
            if let Some(q) = opt_f64(r, "max_abs_q", &format!("{what}: results.{name}"))? {
                max = Some(max.map_or(q, |m| m.max(q)));
            }
        }
    }
    Ok(max)
}

impl RunResult {
    /// Reads `results.come_to_me` from a run report (`what` names the run in errors).
    pub fn from_report(report: &Value, seed: u64, what: &str) -> Result<Self> {
        let Some(c) = report.get("results").and_then(|r| r.get("come_to_me")) else {
            bail!(
                "{what}: the report has no results.come_to_me (is the task.come_to_me actor in the manifest?)"
            );
        };
        let episodes = opt_u64(c, "episodes", what)?
            .ok_or_else(|| anyhow!("{what}: results.come_to_me has no `episodes`"))?;
        let final_success_rate = opt_f64(c, "final_success_rate", what)?
            .ok_or_else(|| anyhow!("{what}: results.come_to_me has no `final_success_rate`"))?;
        if !c
            .as_object()
            .is_some_and(|o| o.contains_key("episodes_to_criterion"))
        {
            bail!(
                "{what}: results.come_to_me has no `episodes_to_criterion` (null if never reached)"
            );
        }
        let episode_log = c
            .get("episode_log")
            .and_then(Value::as_array)
            .map(|rows| {
                rows.iter()
                    .enumerate()
                    .map(|(k, r)| EpisodeRow {
                        index: r.get("index").and_then(Value::as_u64).unwrap_or(k as u64),
                        success: r.get("success").is_some_and(truthy),
                    })
                    .collect()
            })
            .unwrap_or_default();
        let paths = c
            .get("paths")
            .and_then(Value::as_array)
            .map(|ps| {
                ps.iter()
                    .map(|p| EpisodePath {
                        episode: p.get("episode").and_then(Value::as_u64).unwrap_or(0),
                        samples: p
                            .get("samples")
                            .and_then(Value::as_array)
                            .map(|s| s.iter().filter_map(parse_sample).collect())
                            .unwrap_or_default(),
                    })
                    .collect()
            })
            .unwrap_or_default();
        Ok(Self {
            seed,
            episodes,
            episodes_to_criterion: opt_u64(c, "episodes_to_criterion", what)?,
            episodes_to_criterion_success_only: opt_u64(
                c,
                "episodes_to_criterion_success_only",
                what,
            )?,
            final_success_rate,
            time_to_goal_over_optimal: opt_f64(c, "time_to_goal_over_optimal", what)?,
            final_time_to_goal_over_optimal: opt_f64(c, "final_time_to_goal_over_optimal", what)?,
            final_settle_s: opt_f64(c, "final_settle_s", what)?,
            final_success_rate_static: opt_f64(c, "final_success_rate_static", what)?,
            final_success_rate_moving: opt_f64(c, "final_success_rate_moving", what)?,
            falls_after_criterion: opt_u64(c, "falls_after_criterion", what)?.unwrap_or(0),
            max_abs_q: learner_max_abs_q(report, what)?,
            episode_log,
            paths,
        })
    }

    /// Reads a report file.
    pub fn from_file(path: &Path, seed: u64, what: &str) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{what}: cannot read the report {}", path.display()))?;
        let v: Value = serde_json::from_str(&text)
            .with_context(|| format!("{what}: the report {} is not JSON", path.display()))?;
        Self::from_report(&v, seed, what)
    }
}

/// Median of `values` (mean of the two middle ones for an even count); `None` if empty.
pub fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// Median episodes to a criterion over seeds, where a seed that never reached it counts
/// as `budget` episodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CensoredMedian {
    /// The median when every middle value is a reached one; `None` when the median
    /// depends on a seed that never reached the criterion.
    pub median: Option<f64>,
    /// The median with never-reached seeds counted as the budget (what the ratio uses).
    pub counting_budget: f64,
    /// Seeds that reached the criterion.
    pub reached: usize,
}

/// See [`CensoredMedian`]. `values` are per-seed episodes to criterion.
pub fn censored_median(values: &[Option<u64>], budget: u64) -> Option<CensoredMedian> {
    if values.is_empty() {
        return None;
    }
    // Never-reached seeds sort after every reached one (and after the budget itself).
    let mut v: Vec<(f64, bool)> = values
        .iter()
        .map(|x| match x {
            Some(e) => (*e as f64, true),
            None => (budget as f64, false),
        })
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
    let n = v.len();
    let middle = if n % 2 == 1 {
        &v[n / 2..=n / 2]
    } else {
        &v[n / 2 - 1..=n / 2]
    };
    let counting_budget = middle.iter().map(|m| m.0).sum::<f64>() / middle.len() as f64;
    Some(CensoredMedian {
        median: middle.iter().all(|m| m.1).then_some(counting_budget),
        counting_budget,
        reached: values.iter().filter(|x| x.is_some()).count(),
    })
}

/// One condition's line of the experiment's JSON.
pub fn condition_json(runs: &[RunResult], budget: u64) -> Value {
    let full: Vec<Option<u64>> = runs.iter().map(|r| r.episodes_to_criterion).collect();
    let only: Vec<Option<u64>> = runs
        .iter()
        .map(|r| r.episodes_to_criterion_success_only)
        .collect();
    let m = censored_median(&full, budget);
    let s = censored_median(&only, budget);
    let rates: Vec<f64> = runs.iter().map(|r| r.final_success_rate).collect();
    let ttg: Vec<f64> = runs
        .iter()
        .filter_map(|r| r.time_to_goal_over_optimal)
        .collect();
    let final_ttg: Vec<f64> = runs
        .iter()
        .filter_map(|r| r.final_time_to_goal_over_optimal)
        .collect();
    let split =
        |f: fn(&RunResult) -> Option<f64>| median(&runs.iter().filter_map(f).collect::<Vec<_>>());
    let max_q = runs
        .iter()
        .filter_map(|r| r.max_abs_q)
        .fold(None, |a: Option<f64>, q| Some(a.map_or(q, |a| a.max(q))));
    json!({
        "median_episodes_to_criterion": m.and_then(|m| m.median),
        "median_episodes_to_criterion_counting_budget": m.map(|m| m.counting_budget),
        "seeds_reaching_criterion": m.map_or(0, |m| m.reached),
        "median_episodes_to_criterion_success_only": s.and_then(|s| s.median),
        "median_episodes_to_criterion_success_only_counting_budget": s.map(|s| s.counting_budget),
        "final_success_rate": median(&rates),
        "time_to_goal_over_optimal": median(&ttg),
        "final_time_to_goal_over_optimal": median(&final_ttg),
        "final_settle_s": split(|r| r.final_settle_s),
        "final_success_rate_static": split(|r| r.final_success_rate_static),
        "final_success_rate_moving": split(|r| r.final_success_rate_moving),
        "falls_after_criterion": runs.iter().map(|r| r.falls_after_criterion).sum::<u64>(),
        "max_abs_q": max_q,
        "seeds": runs.iter().map(|r| r.seed).collect::<Vec<_>>(),
        "episodes_to_criterion": full,
    })
}

/// The experiment's JSON: both conditions, the ratios (context median / no-context
/// median, never-reached seeds counted as `budget`) and the wall time.
pub fn summary_json(context: &[RunResult], no_context: &[RunResult], budget: u64) -> Value {
    let ratio = |key: &str, c: &Value, n: &Value| -> Value {
        match (c[key].as_f64(), n[key].as_f64()) {
            (Some(a), Some(b)) if b > 0.0 => json!(a / b),
            _ => Value::Null,
        }
    };
    let c = condition_json(context, budget);
    let n = condition_json(no_context, budget);
    json!({
        "ratio": ratio("median_episodes_to_criterion_counting_budget", &c, &n),
        "ratio_success_only": ratio("median_episodes_to_criterion_success_only_counting_budget", &c, &n),
        "episode_budget": budget,
        "conditions": { "context": c, "no_context": n },
    })
}
