//! `ambit run --view [ADDR]`: the live view of a run (`ambit_view`), started before the
//! run and finished after it, with its counts in the run report.

use ambit_runtime::CheckedManifest;
use ambit_view::{View, ViewPlan, ViewReport};
use anyhow::{Result, anyhow};

/// Starts the view of `checked` on `addr` for the run on `domain`; with `wait`, returns
/// once that many clients have subscribed (so the run starts with them watching).
pub fn start(
    checked: &CheckedManifest,
    domain: &str,
    addr: &str,
    wait: Option<usize>,
) -> Result<View> {
    let plan = ViewPlan::of(checked);
    for (topic, why) in &plan.skipped {
        eprintln!("view: `{topic}` not shown: {why}");
    }
    let view = View::start(plan, domain, addr).map_err(|e| anyhow!(e))?;
    eprintln!(
        "view: Foxglove WebSocket on ws://{}:{} (open it in Foxglove or Lichtblick: docs/live-view.md)",
        addr.rsplit_once(':').map_or(addr, |(h, _)| h),
        view.port()
    );
    if let Some(n) = wait {
        eprintln!("view: waiting for {n} client(s) to subscribe before the run starts");
        view.wait_for_subscribers(n);
    }
    Ok(view)
}

/// The run report line of the view.
pub fn summary(r: &ViewReport) -> String {
    format!(
        "view: {} topics, {} samples received, {} shown, {} dropped from the view; {} well-known messages to {} client(s); view thread {:.3} s CPU{}",
        r.topics,
        r.received,
        r.shown,
        r.dropped,
        r.well_known_messages,
        r.clients,
        r.cpu_ns as f64 * 1e-9,
        if r.errors.is_empty() {
            String::new()
        } else {
            format!("; errors: {}", r.errors.join("; "))
        }
    )
}

/// `--record FILE`: adds the well-known channels to the recording (after the run).
pub fn add_well_known(
    checked: &CheckedManifest,
    file: &std::path::Path,
) -> Result<ambit_view::record::WellKnownReport> {
    let started = std::time::Instant::now();
    let r =
        ambit_view::record::add_well_known(file, &ViewPlan::of(checked)).map_err(|e| anyhow!(e))?;
    eprintln!(
        "recording: {} well-known messages (/tf, /scene/*, /pose/*) added to {} in {:.1} s, for Foxglove and Lichtblick",
        r.well_known,
        file.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(r)
}
