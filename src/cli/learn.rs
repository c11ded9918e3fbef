//! `ambit learn ENV --algo q|fql [--episodes N] [--seeds K] [--json] [--curve DIR]
//! [--save FILE] [--resume FILE]`: train per seed, print episodes-to-solve and the median.

use std::path::PathBuf;

use ambit_learn::curve::write_curve;
use ambit_learn::persist::{load_matching, save_checkpoint};
use ambit_learn::prior::DemoAction;
use ambit_learn::recipes::{
    CARTPOLE_SOLVED_RETURN, CartPoleGrid, PENDULUM_SOLVED_RETURN, PendulumGrid, SOLVE_WINDOW,
    cartpole_config, cartpole_demonstrations, cartpole_fql, pendulum_config, pendulum_fql,
};
use ambit_learn::six_rooms::SIX_ROOMS_R;
use ambit_learn::trainer::seeded_rng;
use ambit_learn::{
    CartPole, Environment, EpisodeStats, Pendulum, QConfig, QLearner, SixRooms, episodes_to_solve,
    q_value_iteration, run_fql_episode, stays_solved,
};
use anyhow::{Context as _, bail};
use serde::Serialize;

/// Environments `ambit learn` knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EnvName {
    /// The paper's six-room toy problem (Q-learning).
    SixRooms,
    /// Gymnasium CartPole-v1 (FQL, discrete vote).
    Cartpole,
    /// Gymnasium Pendulum-v1 swing-up (FQL, continuous action).
    Pendulum,
    /// The paper's "come to me" task, headless, both conditions (FQL, `[vx, vtheta]`).
    ComeToMe,
}

/// Learning algorithms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Algo {
    /// Tabular Q-learning (paper eq. 5).
    Q,
    /// Fuzzy Q-Learning FQL(lambda).
    Fql,
}

/// Arguments of `ambit learn`.
#[derive(Debug, clap::Args)]
pub struct LearnArgs {
    /// Environment.
    #[arg(value_enum)]
    pub env: EnvName,
    /// Algorithm (q for six-rooms, fql for cartpole and pendulum).
    #[arg(long, value_enum)]
    pub algo: Algo,
    /// Most episodes per seed (a solved seed stops 200 episodes after it is solved).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Number of seeds, run as seeds 0..K.
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    /// Print a JSON report on stdout instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write a per-seed learning curve (CSV + SVG) into this directory.
    #[arg(long)]
    pub curve: Option<PathBuf>,
    /// Save each seed's FQL learner to FILE (seed k: FILE.k when K > 1).
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// CartPole: episodes of the PD demonstrator whose state-action pairs seed q (bonus 1
    /// per pair, phi-weighted) before learning.
    #[arg(long, default_value_t = 0)]
    pub demos: u64,
    /// Override the initial q (CartPole's default is the optimistic 1 / (1 - gamma)).
    #[arg(long)]
    pub initial_q: Option<f64>,
    /// Resume FQL from a checkpoint written by --save (with --seeds 1; the run seed is the
    /// file's, and episodes-to-solve count from the resume point).
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// come-to-me: which conditions to run (seeds 1..=K each).
    #[arg(long, value_enum, default_value = "both")]
    pub condition: super::learn_come_to_me::ConditionArg,
    /// come-to-me: a JSON file of `task::learn::LearnConfig` fields (FQL settings,
    /// demonstrations, criterion); missing fields keep the tuned defaults.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// come-to-me: runs in parallel.
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
}

#[derive(Debug, Serialize)]
struct SeedReport {
    seed: u64,
    episodes_to_solve: Option<usize>,
    final_mean_return: f64,
    stays_solved: bool,
    episodes_run: usize,
}

#[derive(Debug, Serialize)]
struct Report {
    env: &'static str,
    algo: &'static str,
    seeds: Vec<SeedReport>,
    median_episodes_to_solve: Option<f64>,
}

/// Episodes after solving during which it must stay solved.
const STAY: usize = 200;

/// Run `ambit learn`.
pub fn run(args: LearnArgs) -> anyhow::Result<()> {
    if args.env == EnvName::ComeToMe {
        if args.algo != Algo::Fql {
            bail!("come-to-me learns with --algo fql");
        }
        return super::learn_come_to_me::run(
            args.seeds,
            args.episodes,
            args.condition,
            args.config.as_deref(),
            args.jobs,
            args.json,
        );
    }
    let (env_name, algo) = match (args.env, args.algo) {
        (EnvName::SixRooms, Algo::Q) => ("SixRooms", "q"),
        (EnvName::Cartpole, Algo::Fql) => ("CartPole-v1", "fql"),
        (EnvName::Pendulum, Algo::Fql) => ("Pendulum-v1", "fql"),
        (e, a) => {
            let a = if a == Algo::Q { "q" } else { "fql" };
            bail!(
                "--algo {a} is not available for {}: use six-rooms with --algo q, cartpole or pendulum with --algo fql",
                stem(e).replace('_', "-")
            )
        }
    };
    if args.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    if args.resume.is_some() && args.seeds != 1 {
        bail!("--resume continues one run: use it with --seeds 1");
    }
    let mut seeds = Vec::new();
    for seed in 0..args.seeds {
        let (stats, solved) = match args.env {
            EnvName::SixRooms => six_rooms(seed, args.episodes.unwrap_or(5000))?,
            EnvName::Cartpole | EnvName::Pendulum => fql_seed(&args, seed)?,
            EnvName::ComeToMe => unreachable!("come-to-me returned above"),
        };
        let rets: Vec<f64> = stats.iter().map(|s| s.ret).collect();
        let tail = &rets[rets.len().saturating_sub(SOLVE_WINDOW)..];
        let threshold = threshold(args.env);
        let report = SeedReport {
            seed,
            episodes_to_solve: solved,
            final_mean_return: tail.iter().sum::<f64>() / tail.len().max(1) as f64,
            stays_solved: solved.is_some_and(|k| {
                args.env == EnvName::SixRooms
                    || stays_solved(&rets, k, STAY, SOLVE_WINDOW, threshold)
            }),
            episodes_run: stats.len(),
        };
        if let Some(dir) = &args.curve {
            let title = format!("{env_name} {algo} seed {seed}");
            let (csv, svg) = write_curve(
                dir,
                &format!("{}_{algo}_seed{seed}", stem(args.env)),
                &stats,
                &title,
                SOLVE_WINDOW,
                Some(threshold).filter(|_| args.env != EnvName::SixRooms),
            )?;
            tracing::info!(csv = %csv.display(), svg = %svg.display(), "learning curve written");
        }
        if !args.json {
            println!(
                "seed {seed}: episodes_to_solve {} (stays solved: {}), final mean return {:.1}, {} episodes",
                solved.map_or("-".to_string(), |k| k.to_string()),
                report.stays_solved,
                report.final_mean_return,
                report.episodes_run
            );
        }
        seeds.push(report);
    }
    let median = median(seeds.iter().map(|s| s.episodes_to_solve));
    let report = Report {
        env: env_name,
        algo,
        seeds,
        median_episodes_to_solve: median,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "median episodes_to_solve: {}",
            median.map_or("- (most seeds unsolved)".to_string(), |m| m.to_string())
        );
    }
    Ok(())
}

fn stem(env: EnvName) -> &'static str {
    match env {
        EnvName::SixRooms => "six_rooms",
        EnvName::Cartpole => "cartpole",
        EnvName::Pendulum => "pendulum",
        EnvName::ComeToMe => "come_to_me",
    }
}

fn threshold(env: EnvName) -> f64 {
    match env {
        EnvName::Cartpole => CARTPOLE_SOLVED_RETURN,
        EnvName::Pendulum => PENDULUM_SOLVED_RETURN,
        EnvName::SixRooms | EnvName::ComeToMe => f64::NAN,
    }
}

/// Median with unsolved seeds counted as infinitely slow; `None` if that lands on one.
fn median(values: impl Iterator<Item = Option<usize>>) -> Option<f64> {
    let mut v: Vec<f64> = values
        .map(|x| x.map_or(f64::INFINITY, |k| k as f64))
        .collect();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let m = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    m.is_finite().then_some(m)
}

/// Q-learning on the six rooms; solved = the first episode after which every Q is within
/// 1e-3 of Q* (value iteration) relative to max Q*.
fn six_rooms(seed: u64, episodes: usize) -> anyhow::Result<(Vec<EpisodeStats>, Option<usize>)> {
    let model = |s: usize, a: usize| SixRooms::allowed(s, a).then(|| (a, SIX_ROOMS_R[s][a]));
    let (q_star, _) = q_value_iteration(6, 6, model, 0.8, 1e-12, 10_000);
    let scale = q_star.iter().copied().fold(0.0, f64::max);
    let mut q = QLearner::new(6, 6, QConfig::default())?.with_mask(SixRooms::allowed)?;
    let mut env = SixRooms::default();
    env.reset(Some(seed));
    let mut rng = seeded_rng(seed);
    let mut stats = Vec::new();
    for k in 0..episodes {
        stats.push(q.run_episode(&mut env, None, &mut rng)?);
        let gap = q
            .q()
            .iter()
            .zip(&q_star)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if gap < 1e-3 * scale {
            return Ok((stats, Some(k + 1)));
        }
    }
    Ok((stats, None))
}

fn fql_seed(args: &LearnArgs, seed: u64) -> anyhow::Result<(Vec<EpisodeStats>, Option<usize>)> {
    let (mut fql, name, default_eps) = match args.env {
        EnvName::Cartpole => {
            let grid = CartPoleGrid::default();
            let fql = match &args.resume {
                Some(p) => load_matching(p, "CartPole-v1", &grid.partition()?, 2)?,
                None => {
                    let mut config = cartpole_config();
                    config.initial_q = args.initial_q.unwrap_or(config.initial_q);
                    let mut fql = cartpole_fql(&grid, config)?;
                    let pairs = cartpole_demonstrations(args.demos, 1_000_000 + seed * 1000)?;
                    fql.apply_demonstrations(
                        pairs.iter().map(|(x, a)| (&x[..], DemoAction::Index(*a))),
                        1.0,
                    )?;
                    fql
                }
            };
            (fql, "CartPole-v1", 1000)
        }
        _ => {
            let grid = PendulumGrid::default();
            let fql = match &args.resume {
                Some(p) => load_matching(p, "Pendulum-v1", &grid.partition()?, grid.torques.len())?,
                None => {
                    if args.demos > 0 {
                        bail!("--demos is available for cartpole only");
                    }
                    let mut config = pendulum_config();
                    config.initial_q = args.initial_q.unwrap_or(config.initial_q);
                    pendulum_fql(&grid, config)?
                }
            };
            (fql, "Pendulum-v1", 1000)
        }
    };
    let run_seed = match &args.resume {
        Some(p) => ambit_learn::persist::load_checkpoint(p)?.seed,
        None => seed,
    };
    let max = args.episodes.unwrap_or(default_eps);
    let threshold = threshold(args.env);
    let mut stats = Vec::new();
    let mut rets = Vec::new();
    let mut solved = None;
    let (mut cartpole, mut pendulum) = (CartPole::new(), Pendulum::new());
    while stats.len() < max {
        let s = match args.env {
            EnvName::Cartpole => run_fql_episode(&mut fql, &mut cartpole, run_seed),
            _ => run_fql_episode(&mut fql, &mut pendulum, run_seed),
        }
        .with_context(|| format!("{name} seed {run_seed}"))?;
        rets.push(s.ret);
        stats.push(s);
        if solved.is_none() {
            solved = episodes_to_solve(&rets, SOLVE_WINDOW, threshold);
        }
        if solved.is_some_and(|k| rets.len() >= k + STAY) {
            break;
        }
    }
    if let Some(p) = &args.save {
        let path = if args.seeds > 1 {
            p.with_extension(format!("{}", seed))
        } else {
            p.clone()
        };
        save_checkpoint(&path, &fql.checkpoint(name, run_seed))?;
        tracing::info!(path = %path.display(), episodes = fql.episodes(), "checkpoint saved");
    }
    Ok((stats, solved))
}
