//! `ambit topics`, `ambit echo`, `ambit hz`: look at a live bus from outside a run.

use std::process::ExitCode;
use std::rc::Rc;
use std::time::{Duration, Instant};

use ambit_runtime::bus::{LiveTopic, live_topics};
use ambit_runtime::metrics::TopicCounters;
use ambit_runtime::{Bus, signals};
use ambit_schemas::Message;
use anyhow::{Result, anyhow, bail};
use clap::Args;

#[derive(Args)]
pub struct TopicsArgs {
    /// Only this domain (default: every Ambit domain on this machine).
    #[arg(long)]
    pub domain: Option<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct EchoArgs {
    /// Topic, e.g. `demo/a`.
    pub topic: String,
    /// Domain (default: the only live domain that has the topic).
    #[arg(long)]
    pub domain: Option<String>,
    /// Stop after this many samples.
    #[arg(long, short = 'n')]
    pub count: Option<u64>,
    /// Stop after this long without a sample, seconds.
    #[arg(long, default_value_t = 5.0)]
    pub timeout: f64,
}

#[derive(Args)]
pub struct HzArgs {
    /// Topic, e.g. `demo/a`.
    pub topic: String,
    /// Domain (default: the only live domain that has the topic).
    #[arg(long)]
    pub domain: Option<String>,
    /// Measurement windows of one second to print.
    #[arg(long, default_value_t = 5)]
    pub windows: u32,
}

pub fn topics(a: TopicsArgs) -> Result<ExitCode> {
    let list = live_topics(a.domain.as_deref()).map_err(|e| anyhow!(e))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&list)?);
    } else if list.is_empty() {
        println!(
            "no live Ambit topics{}",
            a.domain
                .map(|d| format!(" in domain `{d}`"))
                .unwrap_or_default()
        );
    } else {
        println!(
            "{:<28} {:<32} {:<26} {:>6} {:>5}",
            "DOMAIN", "TOPIC", "TYPE", "BYTES", "NODES"
        );
        for t in list {
            println!(
                "{:<28} {:<32} {:<26} {:>6} {:>5}",
                t.domain, t.topic, t.type_name, t.size, t.nodes
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn find(topic: &str, domain: Option<&str>) -> Result<LiveTopic> {
    let mut hits: Vec<_> = live_topics(domain)
        .map_err(|e| anyhow!(e))?
        .into_iter()
        .filter(|t| t.topic == topic)
        .collect();
    match hits.len() {
        0 => bail!(
            "no live topic `{topic}`{} (hint: `ambit topics` lists live topics)",
            domain
                .map(|d| format!(" in domain `{d}`"))
                .unwrap_or_default()
        ),
        1 => Ok(hits.remove(0)),
        _ => bail!(
            "topic `{topic}` is live in several domains: {} (hint: pass --domain)",
            hits.iter()
                .map(|t| t.domain.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Subscribes with the concrete type registered under `type_name` and hands every
/// sample to `f` as JSON.
fn with_typed(
    live: &LiveTopic,
    mut f: impl FnMut(serde_json::Value) -> bool,
    idle: Duration,
) -> Result<()> {
    fn go<T: Message>(
        live: &LiveTopic,
        f: &mut dyn FnMut(serde_json::Value) -> bool,
        idle: Duration,
    ) -> Result<()> {
        let bus = Bus::new(&live.domain, &format!("tool{}", std::process::id()))
            .map_err(|e| anyhow!(e))?;
        let counters = Rc::new(TopicCounters {
            topic: live.topic.clone(),
            type_name: T::TYPE_NAME,
            ..Default::default()
        });
        let mut sub = bus
            .join::<T>(&live.topic, counters)
            .map_err(|e| anyhow!(e))?;
        signals::install();
        let mut last = Instant::now();
        loop {
            let mut more = true;
            let n = sub.drain(|m| {
                if more {
                    more = f(serde_json::to_value(m).unwrap_or(serde_json::Value::Null));
                }
            })?;
            if !more || signals::stop_requested() {
                return Ok(());
            }
            if n > 0 {
                last = Instant::now();
            } else if last.elapsed() > idle {
                bail!(
                    "no sample on `{}` for {:.1} s",
                    live.topic,
                    idle.as_secs_f64()
                );
            }
            std::thread::sleep(Duration::from_micros(500));
        }
    }
    macro_rules! dispatch {
        ($t:ty) => {
            if live.type_name == <$t as Message>::TYPE_NAME {
                return go::<$t>(live, &mut f, idle);
            }
        };
    }
    ambit_schemas::for_each_message_type!(dispatch);
    bail!(
        "topic `{}` carries `{}`, a type this build of ambit does not know",
        live.topic,
        live.type_name
    )
}

pub fn echo(a: EchoArgs) -> Result<ExitCode> {
    let live = find(&a.topic, a.domain.as_deref())?;
    let mut seen = 0u64;
    let limit = a.count.unwrap_or(u64::MAX);
    with_typed(
        &live,
        |v| {
            println!("{v}");
            seen += 1;
            seen < limit
        },
        Duration::from_secs_f64(a.timeout.max(0.1)),
    )?;
    Ok(ExitCode::SUCCESS)
}

pub fn hz(a: HzArgs) -> Result<ExitCode> {
    let live = find(&a.topic, a.domain.as_deref())?;
    let mut window_start = Instant::now();
    let mut count = 0u64;
    let mut windows = 0u32;
    with_typed(
        &live,
        |_| {
            count += 1;
            let dt = window_start.elapsed().as_secs_f64();
            if dt >= 1.0 {
                println!("{}: {:.1} Hz", live.topic, count as f64 / dt);
                count = 0;
                window_start = Instant::now();
                windows += 1;
            }
            windows < a.windows
        },
        Duration::from_secs(5),
    )?;
    Ok(ExitCode::SUCCESS)
}
