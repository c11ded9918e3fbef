//! Runs the hand-written come-to-me expert in both conditions and prints a JSON report
//! (criterion summary per condition, and the top-down paths of the first episodes for
//! plotting).
//!
//! `cargo run --release --example task_expert -- [episodes=200] [seed=1] [paths=4]`

use ambit_come_to_me::{
    ComeToMeTask, ComeToMeWorld, Condition, CriterionTracker, ExpertConfig, ExpertPolicy,
    PathTrace, TaskConfig, WorldConfig, run_episode_traced,
};

fn arg(i: usize, default: u64) -> anyhow::Result<u64> {
    match std::env::args().nth(i) {
        None => Ok(default),
        Some(s) => s
            .parse()
            .map_err(|e| anyhow::anyhow!("argument {i} ({s:?}): {e}; expected a whole number")),
    }
}

fn main() -> anyhow::Result<()> {
    let (episodes, seed, paths) = (arg(1, 200)?, arg(2, 1)?, arg(3, 4)?);
    let wc = WorldConfig::default();
    let task = ComeToMeTask::new(
        TaskConfig {
            seed,
            ..TaskConfig::default()
        },
        &wc,
    )?;
    let mut world = ComeToMeWorld::new(wc, &task.episode(0)?)?;
    let mut expert = ExpertPolicy::new(
        ExpertConfig::default(),
        world.limits(),
        world.accel_limits(),
        wc.dt_s,
    );
    let started = std::time::Instant::now();
    let mut conditions = serde_json::Map::new();
    let mut traces = Vec::new();
    for condition in Condition::BOTH {
        let mut tracker = CriterionTracker::new(20, 0.9, 50);
        let mut trace = PathTrace::with_capacity(3001);
        for i in 0..episodes {
            let spec = task.episode(i)?;
            world.reset(&spec);
            expert.reset();
            let keep = i < paths;
            let o = run_episode_traced(
                &mut world,
                &task,
                condition,
                &mut |ob| expert.act(ob),
                keep.then_some(&mut trace),
            );
            if keep {
                traces.push(serde_json::json!({
                    "condition": condition.name(), "episode": spec, "outcome": o, "path": trace,
                }));
            }
            tracker.push(o);
        }
        conditions.insert(
            condition.name().into(),
            serde_json::to_value(tracker.report())?,
        );
    }
    let report = serde_json::json!({
        "episodes": episodes, "seed": seed, "conditions": conditions,
        "wall_seconds": started.elapsed().as_secs_f64(), "paths": traces,
    });
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}
