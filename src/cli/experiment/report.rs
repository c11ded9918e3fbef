//! What the experiment leaves behind: the SVG plots in `--out` and the table on stdout.

use std::path::Path;

use anyhow::{Context as _, Result};
use serde_json::Value;

use crate::cli::experiment_summary::{CONDITIONS, RunResult};
use crate::cli::plot::{learning_curves_svg, paths_svg};

/// Writes learning_curves.svg and paths_<condition>.svg (the lowest seed's recorded
/// episodes); returns their paths.
pub(super) fn write_plots(out: &Path, runs: &[Vec<RunResult>]) -> Result<Vec<String>> {
    let mut files = Vec::new();
    let mut write = |name: String, svg: String| -> Result<()> {
        let p = out.join(name);
        std::fs::write(&p, svg).with_context(|| format!("cannot write {}", p.display()))?;
        files.push(p.display().to_string());
        Ok(())
    };
    let both: Vec<(&str, &[RunResult])> = CONDITIONS
        .iter()
        .zip(runs)
        .map(|(c, r)| (*c, r.as_slice()))
        .collect();
    write(
        "learning_curves.svg".into(),
        learning_curves_svg(
            &both,
            "come to me: learning curves (thin: seeds, thick: median)",
        ),
    )?;
    for (c, rs) in &both {
        if let Some(r) = rs.iter().min_by_key(|r| r.seed) {
            write(
                format!("paths_{c}.svg"),
                paths_svg(
                    &r.paths,
                    &format!(
                        "come to me, {c}, seed {}: robot (solid) and human (dashed)",
                        r.seed
                    ),
                ),
            )?;
        }
    }
    Ok(files)
}

pub(super) fn print_table(s: &Value) {
    let f = |v: &Value| match v {
        Value::Null => "null".to_string(),
        Value::Number(n) => n.as_f64().map_or(n.to_string(), |x| {
            if x.fract() == 0.0 {
                format!("{x:.0}")
            } else {
                format!("{x:.3}")
            }
        }),
        other => other.to_string(),
    };
    println!(
        "{:<12} {:>10} {:>12} {:>10} {:>12} {:>12} {:>8} {:>8}",
        "condition",
        "median",
        "success-only",
        "final rate",
        "time/optimal",
        "(final)",
        "falls*",
        "max |q|"
    );
    for c in CONDITIONS {
        let x = &s["conditions"][c];
        println!(
            "{:<12} {:>10} {:>12} {:>10} {:>12} {:>12} {:>8} {:>8}",
            c,
            f(&x["median_episodes_to_criterion"]),
            f(&x["median_episodes_to_criterion_success_only"]),
            f(&x["final_success_rate"]),
            f(&x["time_to_goal_over_optimal"]),
            f(&x["final_time_to_goal_over_optimal"]),
            f(&x["falls_after_criterion"]),
            f(&x["max_abs_q"])
        );
    }
    println!(
        "ratio {} (success-only {}), budget {} episodes, wall {} s; * falls after the criterion, summed over seeds",
        f(&s["ratio"]),
        f(&s["ratio_success_only"]),
        f(&s["episode_budget"]),
        f(&s["wall_seconds"])
    );
    println!("plots and reports in {}", s["out"].as_str().unwrap_or(""));
}
