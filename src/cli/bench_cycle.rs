//! `ambit bench cycle`: start jitter of the scheduler (a real manifest run) beside a
//! bare absolute-deadline loop (sleep then spin, no runtime), in one run.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use ambit_runtime::clock;
use ambit_runtime::launcher::RunOptions;
use ambit_runtime::manifest::parse_duration;
use ambit_runtime::metrics::{Quantiles, ns_histogram};
use anyhow::{Result, anyhow};
use clap::Args;
use serde_json::json;

#[derive(Args)]
pub struct CycleArgs {
    /// Only this period ("20ms", "1ms"); default both.
    #[arg(long)]
    pub period: Option<String>,
    /// Length of each measurement.
    #[arg(long, default_value = "10s")]
    pub duration: String,
    /// Also measure with the other core kept busy.
    #[arg(long)]
    pub load: bool,
    /// Print only the JSON report.
    #[arg(long)]
    pub json: bool,
}

/// Keeps one other core busy while alive.
struct Load(Arc<AtomicBool>, Option<std::thread::JoinHandle<()>>);

impl Load {
    fn start() -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let h = std::thread::spawn(move || {
            let mut x = 0u64;
            while !s.load(Ordering::Relaxed) {
                x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
            }
        });
        Self(stop, Some(h))
    }
}

impl Drop for Load {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
        if let Some(h) = self.1.take() {
            let _ = h.join();
        }
    }
}

fn bare(period_ns: u64, duration_ns: u64, spin_ns: u64) -> Quantiles {
    let _ = clock::minimise_timer_slack();
    let mut h = ns_histogram();
    let start = clock::mono_ns() + 1_000_000;
    let n = duration_ns / period_ns;
    for k in 0..n {
        let release = start + k * period_ns;
        clock::sleep_until(release, spin_ns);
        let _ = h.record((clock::mono_ns() - release).max(1));
    }
    Quantiles::of(&h)
}

fn ambit(period_ns: u64, duration_ns: u64) -> Result<(Quantiles, u64)> {
    let rate = 1e9 / period_ns as f64;
    let text = format!(
        "[runtime]\ncycle = \"{period_ns}ns\"\nclock = \"real\"\n\n[[actor]]\nname = \"tick\"\nkind = \"core.counter\"\nrate_hz = {rate}\npublish = {{ out = \"bench/tick\" }}\n"
    );
    let opts = RunOptions {
        duration_ns: Some(duration_ns),
        ..Default::default()
    };
    let r = super::bench::run_generated("<bench cycle>", &text, &opts)?;
    let a = &r.actors[0];
    Ok((a.start_jitter_ns, a.deadline_misses))
}

pub fn run(a: CycleArgs) -> Result<ExitCode> {
    let duration_ns = parse_duration(&a.duration).map_err(|e| anyhow!("--duration: {e}"))?;
    let periods = match &a.period {
        Some(p) => vec![parse_duration(p).map_err(|e| anyhow!("--period: {e}"))?],
        None => vec![20_000_000, 1_000_000],
    };
    let loads: &[bool] = if a.load { &[false, true] } else { &[false] };
    let mut results = Vec::new();
    for &period_ns in &periods {
        for &load in loads {
            let _busy = load.then(Load::start);
            let (am, misses) = ambit(period_ns, duration_ns)?;
            let b = bare(period_ns, duration_ns, 200_000);
            if !a.json {
                eprintln!(
                    "period {period_ns} ns load {load}: ambit p99 {} ns max {} ns misses {misses} | bare p99 {} ns max {} ns",
                    am.p99, am.max, b.p99, b.max
                );
            }
            results.push(json!({
                "period_ns": period_ns,
                "load": load,
                "ambit": {"p50_ns": am.p50, "p99_ns": am.p99, "max_ns": am.max, "misses": misses},
                "bare": {"p50_ns": b.p50, "p99_ns": b.p99, "max_ns": b.max},
                "ratio_p99": am.p99 as f64 / b.p99.max(1) as f64,
            }));
        }
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&json!({ "results": results }))?
    );
    Ok(ExitCode::SUCCESS)
}
