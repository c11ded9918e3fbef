//! `ambit bench qp --json`: the balancer over a recorded hula-hoop trajectory, and the
//! same measurement for a recorded walk in the same run.
//!
//! Records the closed-loop hula-hoop once as the bus graph runs it (hula targets ->
//! `Balancer` -> ideal servo body), then replays its 250 periods through fresh balancers,
//! timing every `Balancer::step` (what `balance.qp` runs each tick: goal, secant, base
//! estimate, the QP solve, the commanded joints, statistics) and counting heap
//! allocations with the binary's counting global allocator (`ambit_testkit::heap`,
//! installed in `main.rs`). Prints
//! `{"solves","solve_ns":{"p50","p99","max"},"allocations_per_solve", ...,
//! "walking":{...the same fields...},"clarabel_every_step":{"standing","walking"},
//! "speedup_p50":{"standing","walking"}}`. The walking case is 4 s of `walk.lipm` at
//! 0.08 m/s (walk engine -> Balancer with the CoM task and swinging feet -> body). The
//! baseline, measured in the same run on the same inputs, is the balancer with
//! `unconstrained_first = false`: clarabel on every step.

use std::time::Instant;

use ambit_balance::{BalanceRecording, HulaRunConfig, SolveNs, WalkRunConfig};
use ambit_testkit::heap;
use anyhow::{Context, bail};
use serde::Serialize;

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

/// The report printed by `ambit bench qp --json`: the hula-hoop (standing) at the top
/// level, the walk beside it.
#[derive(Debug, Serialize)]
pub struct BenchQpReport {
    /// The standing hula-hoop.
    #[serde(flatten)]
    pub standing: QpCase,
    /// A forward walk: CoM task, swing-foot equalities, support phases.
    pub walking: QpCase,
    /// The baseline: the same replays with clarabel called on every step.
    pub clarabel_every_step: CasePair,
    /// Baseline p50 over this balancer's p50 (best of repeats), per case.
    pub speedup_p50: SpeedupPair,
}

/// The two recordings' timings.
#[derive(Debug, Serialize)]
pub struct CasePair {
    /// The standing hula-hoop.
    pub standing: QpCase,
    /// The forward walk.
    pub walking: QpCase,
}

/// A ratio per recording.
#[derive(Debug, Serialize)]
pub struct SpeedupPair {
    /// The standing hula-hoop.
    pub standing: f64,
    /// The forward walk.
    pub walking: f64,
}

/// Timings of one recorded trajectory.
#[derive(Debug, Serialize)]
pub struct QpCase {
    /// Timed balancer steps (all replays).
    pub solves: u64,
    /// Wall time per `Balancer::step`, ns.
    pub solve_ns: SolveNs,
    /// Per recorded step, the fastest of the replays: the solve's own cost with
    /// preemption by other processes filtered out (the machine is shared), ns.
    pub solve_ns_best_of_repeats: SolveNs,
    /// Heap allocations per step, excluding each replay's first step.
    pub allocations_per_solve: f64,
    /// Heap allocations of the first step of a fresh balancer (its QP built beforehand by
    /// `Balancer::start`; setup that clarabel defers to its first call), averaged over
    /// replays.
    pub first_solve_allocations: f64,
    /// Reduced QP size: unknowns (after eliminating the 12 foot equalities).
    pub variables: usize,
    /// Reduced QP size: inequality rows (CoM edges + joint-limit slots).
    pub inequalities: usize,
    /// Mean clarabel iterations per step (steps on the unconstrained path count 0).
    pub mean_iterations: f64,
    /// Share of steps solved by the unconstrained minimiser (no row bound; clarabel not
    /// called).
    pub unconstrained_share: f64,
}

/// Runs the benchmark and prints the report.
pub fn run(args: BenchQpArgs) -> anyhow::Result<()> {
    let report = measure(args.repeats)?;
    // JSON is the only format; --json is accepted for the CLI convention.
    let _ = args.json;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

/// Records the hula-hoop and a walk, and replays each `repeats` times (interleaved, so
/// both see the same machine load).
pub fn measure(repeats: usize) -> anyhow::Result<BenchQpReport> {
    if repeats == 0 {
        bail!("--repeats must be >= 1");
    }
    ensure_counting_allocator()?;
    let hula = BalanceRecording::hula_hoop(&HulaRunConfig::default())
        .context("recording the hula-hoop")?;
    let walk = BalanceRecording::walk(&WalkRunConfig::default()).context("recording the walk")?;
    let (mut hula_base, mut walk_base) = (hula.clone(), walk.clone());
    hula_base.config.unconstrained_first = false;
    walk_base.config.unconstrained_first = false;
    let mut standing = Replays::new(hula.periods.len(), repeats);
    let mut walking = Replays::new(walk.periods.len(), repeats);
    let mut standing_base = Replays::new(hula.periods.len(), repeats);
    let mut walking_base = Replays::new(walk.periods.len(), repeats);
    for _ in 0..repeats {
        standing.replay(&hula)?;
        standing_base.replay(&hula_base)?;
        walking.replay(&walk)?;
        walking_base.replay(&walk_base)?;
    }
    let (standing, walking) = (standing.report(repeats), walking.report(repeats));
    let base = CasePair {
        standing: standing_base.report(repeats),
        walking: walking_base.report(repeats),
    };
    let ratio = |b: &QpCase, f: &QpCase| {
        b.solve_ns_best_of_repeats.p50 as f64 / f.solve_ns_best_of_repeats.p50.max(1) as f64
    };
    Ok(BenchQpReport {
        speedup_p50: SpeedupPair {
            standing: ratio(&base.standing, &standing),
            walking: ratio(&base.walking, &walking),
        },
        standing,
        walking,
        clarabel_every_step: base,
    })
}

/// Timings collected over the replays of one recording.
struct Replays {
    times: Vec<u64>,
    best: Vec<u64>,
    later_allocs: u64,
    later_solves: usize,
    first_allocs: u64,
    iterations: u64,
    unconstrained: u64,
    size: (usize, usize),
}

impl Replays {
    fn new(steps: usize, repeats: usize) -> Self {
        Self {
            times: Vec::with_capacity(repeats * steps),
            best: vec![u64::MAX; steps],
            later_allocs: 0,
            later_solves: 0,
            first_allocs: 0,
            iterations: 0,
            unconstrained: 0,
            size: (0, 0),
        }
    }

    /// One replay of `rec`'s periods through a fresh balancer, its QP built on the first
    /// posture outside the timed region.
    fn replay(&mut self, rec: &BalanceRecording) -> anyhow::Result<()> {
        let (first, dt) = (
            rec.periods.first().context("empty recording")?,
            rec.config.dt_s,
        );
        let mut balancer = rec.new_balancer().context("building the balancer")?;
        balancer.start(&first.q, dt).context("building the QP")?;
        for (i, p) in rec.periods.iter().enumerate() {
            let before = heap::totals();
            let start = Instant::now();
            let out = balancer.step(&p.q, p.command(), dt)?;
            let ns = start.elapsed().as_nanos() as u64;
            let allocs = (heap::totals() - before).allocations;
            let step = out.context("the balancer refused a recorded input")?.step;
            self.iterations += u64::from(step.iterations);
            self.unconstrained += u64::from(step.unconstrained);
            self.times.push(ns);
            self.best[i] = self.best[i].min(ns);
            if i == 0 {
                self.first_allocs += allocs;
            } else {
                self.later_allocs += allocs;
                self.later_solves += 1;
            }
        }
        self.size = balancer.qp().map_or((0, 0), |qp| qp.problem_size());
        Ok(())
    }

    fn report(mut self, repeats: usize) -> QpCase {
        let solves = self.times.len() as u64;
        QpCase {
            solves,
            solve_ns: SolveNs::from_samples(&mut self.times),
            solve_ns_best_of_repeats: SolveNs::from_samples(&mut self.best),
            allocations_per_solve: self.later_allocs as f64 / self.later_solves.max(1) as f64,
            first_solve_allocations: self.first_allocs as f64 / repeats as f64,
            variables: self.size.0,
            inequalities: self.size.1,
            mean_iterations: self.iterations as f64 / solves.max(1) as f64,
            unconstrained_share: self.unconstrained as f64 / solves.max(1) as f64,
        }
    }
}

/// Refuses to report allocation counts unless the counting allocator is really global.
fn ensure_counting_allocator() -> anyhow::Result<()> {
    let before = heap::totals();
    let probe = std::hint::black_box(Box::new(42u64));
    drop(probe);
    if (heap::totals() - before).allocations == 0 {
        bail!(
            "the counting allocator is not installed (hint: main.rs needs \
             `#[global_allocator] static GLOBAL: heap::Allocator = heap::Allocator::system();` \
             and `heap::install()` first thing)"
        );
    }
    Ok(())
}
