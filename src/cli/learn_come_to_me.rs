//! `ambit learn come-to-me --algo fql [--seeds K] [--episodes N] [--condition both]
//! [--config FILE.json] [--jobs J] [--json]`: the headless come-to-me trainer
//! (`task::learn::train`) for seeds 1..=K in both conditions, with the medians and the
//! context / no-context ratios of episodes to criterion (a run that never reaches it
//! counts as the episode budget, as the experiment does).

use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use ambit_come_to_me::learn::{LearnConfig, LearnReport, train};
use ambit_come_to_me::{Condition, TaskConfig, WorldConfig};
use anyhow::{Context as _, bail};
use serde::Serialize;

/// Which conditions to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ConditionArg {
    /// Both (the experiment).
    Both,
    /// With the external camera's context.
    Context,
    /// The robot's own camera only.
    NoContext,
}

#[derive(Debug, Serialize)]
struct ConditionSummary {
    median_episodes_to_criterion: Option<f64>,
    median_episodes_to_criterion_success_only: Option<f64>,
    final_success_rate: f64,
    time_to_goal_over_optimal: Option<f64>,
    final_time_to_goal_over_optimal: Option<f64>,
    first_window_success_rate: f64,
    falls: u64,
    falls_after_criterion: u64,
    max_abs_q: f64,
    runs: Vec<RunRow>,
}

#[derive(Debug, Serialize)]
struct RunRow {
    seed: u64,
    episodes_to_criterion: Option<u64>,
    episodes_to_criterion_success_only: Option<u64>,
    final_success_rate: f64,
    time_to_goal_over_optimal: Option<f64>,
    falls_after_criterion: u64,
    max_abs_q: f64,
}

/// Run the come-to-me trainer.
pub fn run(
    seeds: u64,
    episodes: Option<usize>,
    condition: ConditionArg,
    config: Option<&Path>,
    jobs: usize,
    json: bool,
) -> anyhow::Result<()> {
    if seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    let mut cfg = match config {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("--config {}", p.display()))?;
            serde_json::from_str::<LearnConfig>(&text)
                .with_context(|| format!("--config {}: a LearnConfig table", p.display()))?
        }
        None => LearnConfig::default(),
    };
    if let Some(n) = episodes {
        cfg.episodes = n as u64;
    }
    let conditions: Vec<Condition> = match condition {
        ConditionArg::Both => Condition::BOTH.to_vec(),
        ConditionArg::Context => vec![Condition::Context],
        ConditionArg::NoContext => vec![Condition::NoContext],
    };
    let (task, world) = (TaskConfig::default(), WorldConfig::default());
    let jobs_list: Vec<(Condition, u64)> = conditions
        .iter()
        .flat_map(|c| (1..=seeds).map(move |s| (*c, s)))
        .collect();
    let start = Instant::now();
    let next = Mutex::new(0usize);
    let results: Mutex<Vec<LearnReport>> = Mutex::new(Vec::new());
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| {
                loop {
                    let k = {
                        let mut n = next.lock().expect("job counter");
                        let k = *n;
                        *n += 1;
                        k
                    };
                    let Some(&(c, seed)) = jobs_list.get(k) else {
                        return;
                    };
                    match train(&task, &world, c, seed, &cfg) {
                        Ok(r) => {
                            if !json {
                                eprintln!(
                                    "{} seed {seed}: to criterion {:?} (success-only {:?}), final success {:.2}, time/optimal {:.3}, max|q| {:.2}",
                                    c.name(),
                                    r.summary.episodes_to_criterion,
                                    r.summary.episodes_to_criterion_success_only,
                                    r.summary.final_success_rate,
                                    r.summary.time_to_goal_over_optimal.unwrap_or(f64::NAN),
                                    r.max_abs_q
                                );
                            }
                            results.lock().expect("results").push(r);
                        }
                        Err(e) => {
                            *failure.lock().expect("failure") =
                                Some(anyhow::anyhow!("{} seed {seed}: {e}", c.name()));
                            return;
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("failure") {
        return Err(e);
    }
    let mut results = results.into_inner().expect("results");
    results.sort_by_key(|r| (r.condition.clone(), r.seed));
    let budget = cfg.episodes;
    let mut summaries = serde_json::Map::new();
    let mut medians = Vec::new();
    for c in &conditions {
        let rs: Vec<&LearnReport> = results.iter().filter(|r| r.condition == c.name()).collect();
        let s = summarise(&rs, budget);
        medians.push((
            s.median_episodes_to_criterion,
            s.median_episodes_to_criterion_success_only,
        ));
        summaries.insert(c.name().to_string(), serde_json::to_value(&s)?);
    }
    // A null median (not reached) counts as the budget, as the experiment's ratio does.
    let b = budget as f64;
    let ratio = |a: Option<f64>, c: Option<f64>| Some(a.unwrap_or(b) / c.unwrap_or(b));
    let (ratio, ratio_so) = if medians.len() == 2 {
        (
            ratio(medians[0].0, medians[1].0),
            ratio(medians[0].1, medians[1].1),
        )
    } else {
        (None, None)
    };
    let report = serde_json::json!({
        "conditions": summaries,
        "ratio": ratio,
        "ratio_success_only": ratio_so,
        "seeds": seeds,
        "episodes": budget,
        "config": cfg,
        "wall_seconds": start.elapsed().as_secs_f64(),
    });
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        for c in &conditions {
            let s = &report["conditions"][c.name()];
            println!(
                "{:<10} median to criterion {} (success-only {}), final success {:.3}, time/optimal {:.3}, falls after criterion {}, max|q| {:.2}",
                c.name(),
                s["median_episodes_to_criterion"],
                s["median_episodes_to_criterion_success_only"],
                s["final_success_rate"].as_f64().unwrap_or(f64::NAN),
                s["time_to_goal_over_optimal"].as_f64().unwrap_or(f64::NAN),
                s["falls_after_criterion"],
                s["max_abs_q"].as_f64().unwrap_or(f64::NAN),
            );
        }
        println!(
            "ratio context/no-context: {} (success-only {}), {:.1} s",
            report["ratio"], report["ratio_success_only"], report["wall_seconds"]
        );
    }
    Ok(())
}

fn summarise(rs: &[&LearnReport], budget: u64) -> ConditionSummary {
    let mean = |f: &dyn Fn(&LearnReport) -> Option<f64>| {
        let v: Vec<f64> = rs.iter().filter_map(|r| f(r)).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    ConditionSummary {
        median_episodes_to_criterion: median(
            rs.iter().map(|r| r.summary.episodes_to_criterion),
            budget,
        ),
        median_episodes_to_criterion_success_only: median(
            rs.iter()
                .map(|r| r.summary.episodes_to_criterion_success_only),
            budget,
        ),
        final_success_rate: mean(&|r| Some(r.summary.final_success_rate)).unwrap_or(0.0),
        time_to_goal_over_optimal: mean(&|r| r.summary.time_to_goal_over_optimal),
        final_time_to_goal_over_optimal: mean(&|r| r.summary.final_time_to_goal_over_optimal),
        first_window_success_rate: mean(&|r| Some(r.first_window_success_rate)).unwrap_or(0.0),
        falls: rs.iter().map(|r| r.summary.falls).sum(),
        falls_after_criterion: rs.iter().map(|r| r.summary.falls_after_criterion).sum(),
        max_abs_q: rs.iter().map(|r| r.max_abs_q).fold(0.0, f64::max),
        runs: rs
            .iter()
            .map(|r| RunRow {
                seed: r.seed,
                episodes_to_criterion: r.summary.episodes_to_criterion,
                episodes_to_criterion_success_only: r.summary.episodes_to_criterion_success_only,
                final_success_rate: r.summary.final_success_rate,
                time_to_goal_over_optimal: r.summary.time_to_goal_over_optimal,
                falls_after_criterion: r.summary.falls_after_criterion,
                max_abs_q: r.max_abs_q,
            })
            .collect(),
    }
}

/// Median of episodes to criterion, a run that never reached it counting as the budget;
/// `None` (null) when the median itself is the budget of an unreached run.
fn median(values: impl Iterator<Item = Option<u64>>, budget: u64) -> Option<f64> {
    let mut v: Vec<(f64, bool)> = values
        .map(|x| x.map_or((budget as f64, false), |k| (k as f64, true)))
        .collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let n = v.len();
    let (lo, hi) = (v[(n - 1) / 2], v[n / 2]);
    (lo.1 && hi.1).then_some(0.5 * (lo.0 + hi.0))
}
