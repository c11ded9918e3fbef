//! `ambit top [--domain D]`: a live view of a running domain from the `_metrics/<process>`
//! topics every scheduler thread publishes once a second: each actor's tick time p50/p99,
//! start jitter and deadline misses, each topic's rate and lost count. A terminal gets a
//! redrawn table (plain ANSI); a pipe gets plain `key=value` lines, one block a second.

use std::collections::BTreeMap;
use std::io::{IsTerminal, Write};
use std::rc::Rc;
use std::time::{Duration, Instant};

use ambit_runtime::bus::live_topics;
use ambit_runtime::metrics::TopicCounters;
use ambit_runtime::{Bus, Sub, signals};
use ambit_schemas::run_metrics::name_of;
use ambit_schemas::{Message, RunMetrics};
use anyhow::{Result, anyhow, bail};
use clap::Args;

#[derive(Args)]
pub struct TopArgs {
    /// Domain (default: the only live domain that publishes metrics).
    #[arg(long)]
    pub domain: Option<String>,
    /// Stop after this many refreshes (default: until Ctrl-C).
    #[arg(long, short = 'n')]
    pub count: Option<u64>,
}

const PREFIX: &str = "_metrics/";

fn metrics_topics(domain: Option<&str>) -> Result<Vec<(String, String)>> {
    Ok(live_topics(domain)
        .map_err(|e| anyhow!(e))?
        .into_iter()
        .filter(|t| t.topic.starts_with(PREFIX) && t.type_name == RunMetrics::TYPE_NAME)
        .map(|t| (t.domain, t.topic))
        .collect())
}

/// One topic's line: summed over processes.
#[derive(Default)]
struct TopicLine {
    rate_hz: f64,
    published: u64,
    received: u64,
    lost: u64,
}

pub fn run(a: TopArgs) -> Result<ExitCode> {
    let domain = match a.domain {
        Some(d) => d,
        None => {
            let mut d: Vec<String> = metrics_topics(None)?.into_iter().map(|t| t.0).collect();
            d.dedup();
            match d.len() {
                1 => d.remove(0),
                0 => bail!(
                    "no running Ambit domain publishes metrics (hint: start `ambit run`, or pass --domain)"
                ),
                _ => bail!(
                    "several running domains: {} (hint: pass --domain)",
                    d.join(", ")
                ),
            }
        }
    };
    let bus = Bus::new(&domain, &format!("top{}", std::process::id())).map_err(|e| anyhow!(e))?;
    let tty = std::io::stdout().is_terminal();
    signals::install();
    let mut subs: BTreeMap<String, Sub<RunMetrics>> = BTreeMap::new();
    let mut latest: BTreeMap<String, RunMetrics> = BTreeMap::new();
    let mut previous: BTreeMap<String, RunMetrics> = BTreeMap::new();
    let mut refreshes = 0u64;
    let start = Instant::now();
    let mut next = start + Duration::from_secs(1);
    while a.count.is_none_or(|n| refreshes < n) && !signals::stop_requested() {
        // Processes and threads can join late: look for new metrics topics each time.
        for (_, topic) in metrics_topics(Some(&domain))? {
            if let std::collections::btree_map::Entry::Vacant(slot) = subs.entry(topic) {
                let counters = Rc::new(TopicCounters {
                    topic: slot.key().clone(),
                    type_name: RunMetrics::TYPE_NAME,
                    ..Default::default()
                });
                match bus.join::<RunMetrics>(slot.key(), counters) {
                    Ok(s) => {
                        slot.insert(s);
                    }
                    Err(e) => tracing::debug!("{e}"),
                }
            }
        }
        for (topic, s) in subs.iter_mut() {
            if let Some(m) = s.latest()? {
                latest.insert(topic.clone(), *m);
            }
        }
        if Instant::now() >= next {
            next += Duration::from_secs(1);
            refreshes += 1;
            let text = render(&domain, &latest, &previous, start.elapsed(), tty);
            let mut out = std::io::stdout().lock();
            if tty {
                write!(out, "\x1b[H\x1b[2J")?; // home + clear: redraw in place
            }
            out.write_all(text.as_bytes())?;
            out.flush()?;
            previous = latest.clone();
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(ExitCode::SUCCESS)
}

use std::process::ExitCode;

fn render(
    domain: &str,
    latest: &BTreeMap<String, RunMetrics>,
    previous: &BTreeMap<String, RunMetrics>,
    elapsed: Duration,
    tty: bool,
) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let mut topics: BTreeMap<String, TopicLine> = BTreeMap::new();
    let us = |ns: u64| ns as f64 * 1e-3;
    if tty {
        let _ = writeln!(
            s,
            "ambit top — domain {domain} — {:.0} s — {} processes/threads\n",
            elapsed.as_secs_f64(),
            latest.len()
        );
        let _ = writeln!(
            s,
            "{:<20} {:<14} {:>9} {:>11} {:>11} {:>12} {:>12} {:>7} {:>8}",
            "ACTOR",
            "PROCESS",
            "TICKS",
            "TICK p50 us",
            "TICK p99 us",
            "JIT p50 us",
            "JIT p99 us",
            "MISSES",
            "RESTARTS"
        );
    } else {
        let _ = writeln!(
            s,
            "refresh domain={domain} t_s={:.1} processes={}",
            elapsed.as_secs_f64(),
            latest.len()
        );
    }
    for (topic, m) in latest {
        let process = name_of(&m.process);
        for a in &m.actors[..(m.actor_count as usize).min(m.actors.len())] {
            let name = name_of(&a.name);
            if tty {
                let _ = writeln!(
                    s,
                    "{name:<20} {process:<14} {:>9} {:>11.1} {:>11.1} {:>12.1} {:>12.1} {:>7} {:>8}",
                    a.ticks,
                    us(a.tick_p50_ns),
                    us(a.tick_p99_ns),
                    us(a.jitter_p50_ns),
                    us(a.jitter_p99_ns),
                    a.deadline_misses,
                    a.restarts
                );
            } else {
                let _ = writeln!(
                    s,
                    "actor {name} process={process} ticks={} tick_p50_ns={} tick_p99_ns={} jitter_p50_ns={} jitter_p99_ns={} misses={} restarts={}",
                    a.ticks,
                    a.tick_p50_ns,
                    a.tick_p99_ns,
                    a.jitter_p50_ns,
                    a.jitter_p99_ns,
                    a.deadline_misses,
                    a.restarts
                );
            }
        }
        // Rate from the change since the previous snapshot of this process (or since start).
        let prev = previous.get(topic);
        let dt_ns = match prev {
            Some(p) if m.uptime_ns > p.uptime_ns => m.uptime_ns - p.uptime_ns,
            _ => m.uptime_ns.max(1),
        };
        for t in &m.topics[..(m.topic_count as usize).min(m.topics.len())] {
            let name = name_of(&t.name).to_string();
            let before = prev
                .and_then(|p| {
                    p.topics[..p.topic_count as usize]
                        .iter()
                        .find(|x| x.name == t.name)
                })
                .filter(|_| prev.is_some_and(|p| m.uptime_ns > p.uptime_ns))
                .map(|x| x.published)
                .unwrap_or(0);
            let line = topics.entry(name).or_default();
            line.rate_hz += t.published.saturating_sub(before) as f64 / (dt_ns as f64 * 1e-9);
            line.published += t.published;
            line.received += t.received;
            line.lost += t.lost;
        }
    }
    if tty {
        let _ = writeln!(
            s,
            "\n{:<36} {:>10} {:>12} {:>12} {:>8}",
            "TOPIC", "RATE Hz", "PUBLISHED", "RECEIVED", "LOST"
        );
    }
    for (name, t) in &topics {
        if tty {
            let _ = writeln!(
                s,
                "{name:<36} {:>10.1} {:>12} {:>12} {:>8}",
                t.rate_hz, t.published, t.received, t.lost
            );
        } else {
            let _ = writeln!(
                s,
                "topic {name} rate_hz={:.1} published={} received={} lost={}",
                t.rate_hz, t.published, t.received, t.lost
            );
        }
    }
    s
}
