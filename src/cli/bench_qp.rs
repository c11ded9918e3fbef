//! `ambit bench qp --json`: the balancer QP over a recorded hula-hoop trajectory.
//!
//! Records the closed-loop hula-hoop once (SE3 spline -> BalanceQp -> simulated body),
//! then replays its 250 balancer inputs through fresh balancers, timing every
//! `BalanceQp::solve` and counting heap allocations with the binary's counting global
//! allocator (`stats_alloc`, installed in `main.rs`). Prints
//! `{"solves","solve_ns":{"p50","p99","max"},"allocations_per_solve", ...}`.

use std::time::Instant;

use ambit_actors::balance::{HulaRecording, HulaRunConfig, SolveNs};
use anyhow::{Context, bail};
use serde::Serialize;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region};

/// Arguments of `ambit bench qp`.
#[derive(Debug, clap::Args)]
pub struct BenchQpArgs {
    /// Print the JSON report (the only output format).
    #[arg(long)]
    pub json: bool,
    /// Replays of the recorded trajectory (each with a fresh balancer).
    #[arg(long, default_value_t = 20)]
    pub repeats: usize,
}

/// The report printed by `ambit bench qp --json`.
#[derive(Debug, Serialize)]
pub struct BenchQpReport {
    /// Timed solves (all replays).
    pub solves: u64,
    /// Wall time per solve, ns.
    pub solve_ns: SolveNs,
    /// Heap allocations per solve, excluding each replay's first solve.
    pub allocations_per_solve: f64,
    /// Heap allocations of the first solve of a fresh balancer (setup that clarabel
    /// defers to its first call), averaged over replays.
    pub first_solve_allocations: f64,
    /// Reduced QP size: unknowns (after eliminating the 12 foot equalities).
    pub variables: usize,
    /// Reduced QP size: inequality rows (CoM edges + joint-limit slots).
    pub inequalities: usize,
    /// Mean clarabel iterations per solve.
    pub mean_iterations: f64,
}

/// Runs the benchmark and prints the report.
pub fn run(args: BenchQpArgs) -> anyhow::Result<()> {
    let report = measure(args.repeats)?;
    // JSON is the only format; --json is accepted for the CLI convention.
    let _ = args.json;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

/// Records the hula-hoop and replays it `repeats` times.
pub fn measure(repeats: usize) -> anyhow::Result<BenchQpReport> {
    if repeats == 0 {
        bail!("--repeats must be >= 1");
    }
    ensure_counting_allocator()?;
    let rec =
        HulaRecording::record(&HulaRunConfig::default()).context("recording the hula-hoop")?;
    let mut times = Vec::with_capacity(repeats * rec.steps.len());
    let (mut later_allocs, mut later_solves, mut first_allocs) = (0usize, 0usize, 0usize);
    let mut iterations = 0u64;
    let mut size = (0, 0);
    for _ in 0..repeats {
        let mut qp = rec.new_balancer().context("building the balancer")?;
        size = qp.problem_size();
        for (i, s) in rec.steps.iter().enumerate() {
            let region = Region::new(&INSTRUMENTED_SYSTEM);
            let start = Instant::now();
            let step = qp.solve(&s.base, &s.q, &s.target)?;
            let ns = start.elapsed().as_nanos() as u64;
            let allocs = region.change().allocations;
            iterations += u64::from(step.iterations);
            times.push(ns);
            if i == 0 {
                first_allocs += allocs;
            } else {
                later_allocs += allocs;
                later_solves += 1;
            }
        }
    }
    let solves = times.len() as u64;
    Ok(BenchQpReport {
        solves,
        solve_ns: SolveNs::from_samples(&mut times),
        allocations_per_solve: later_allocs as f64 / later_solves.max(1) as f64,
        first_solve_allocations: first_allocs as f64 / repeats as f64,
        variables: size.0,
        inequalities: size.1,
        mean_iterations: iterations as f64 / solves.max(1) as f64,
    })
}

/// Refuses to report allocation counts unless the counting allocator is really global.
fn ensure_counting_allocator() -> anyhow::Result<()> {
    let region = Region::new(&INSTRUMENTED_SYSTEM);
    let probe = std::hint::black_box(Box::new(42u64));
    drop(probe);
    if region.change().allocations == 0 {
        bail!(
            "the counting allocator is not installed (hint: main.rs needs \
             `#[global_allocator] static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;`)"
        );
    }
    Ok(())
}
