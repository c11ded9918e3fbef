//! TOML -> [`Manifest`]: syntax, unknown fields, units, rates, limits.

use std::collections::{BTreeMap, BTreeSet};

use serde::Deserialize;
use toml::Spanned;

use super::diag::{Diagnostic, SourceMap};
use super::python::{PythonFields, python_spec};
use super::{ActorSpec, ClockKind, Manifest, RealtimeSpec, RuntimeSpec};
use crate::bus::{Overflow, TopicLimits};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawManifest {
    runtime: Option<Spanned<RawRuntime>>,
    #[serde(default)]
    topic: Vec<Spanned<RawTopic>>,
    #[serde(default)]
    actor: Vec<Spanned<RawActor>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRuntime {
    cycle: Spanned<String>,
    clock: Option<Spanned<String>>,
    duration: Option<Spanned<String>>,
    seed: Option<u64>,
    domain: Option<Spanned<String>>,
    spin: Option<Spanned<String>>,
    fifo_priority: Option<Spanned<i32>>,
    cpus: Option<Vec<usize>>,
    base_dir: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTopic {
    name: Spanned<String>,
    buffer: Option<usize>,
    history: Option<usize>,
    max_publishers: Option<usize>,
    max_subscribers: Option<usize>,
    max_nodes: Option<usize>,
    overflow: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawActor {
    name: Spanned<String>,
    kind: Spanned<String>,
    rate_hz: Spanned<f64>,
    process: Option<Spanned<String>>,
    thread: Option<Spanned<String>>,
    deadline: Option<Spanned<String>>,
    restart: Option<crate::supervisor::RestartPolicy>,
    restart_limit: Option<u32>,
    restart_backoff: Option<Spanned<String>>,
    on_give_up: Option<crate::supervisor::GiveUp>,
    on_miss: Option<crate::supervisor::MissPolicy>,
    #[serde(default)]
    publish: BTreeMap<String, Spanned<super::ports::RawPub>>,
    #[serde(default)]
    subscribe: BTreeMap<String, Spanned<super::ports::RawSub>>,
    watchdog: Option<Spanned<super::watchdog::RawWatchdog>>,
    config: Option<Spanned<toml::Value>>,
    path: Option<Spanned<String>>,
    class: Option<Spanned<String>>,
    python: Option<Spanned<String>>,
}

/// Parses `"20ms"`, `"1.5s"`, `"500us"`, `"100ns"`, `"2min"` into ns.
pub fn parse_duration(s: &str) -> Result<u64, String> {
    let s = s.trim();
    let split = s
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(s.len());
    let (num, unit) = s.split_at(split);
    let value: f64 = num
        .parse()
        .map_err(|_| format!("`{s}` is not a duration"))?;
    let scale = match unit.trim() {
        "ns" => 1.0,
        "us" | "µs" => 1e3,
        "ms" => 1e6,
        "s" => 1e9,
        "min" => 60e9,
        "" => return Err(format!("`{s}` has no unit")),
        u => return Err(format!("`{s}` has unknown unit `{u}`")),
    };
    let ns = value * scale;
    if !ns.is_finite() || !(0.0..=1e18).contains(&ns) {
        return Err(format!("`{s}` is out of range"));
    }
    Ok(ns.round() as u64)
}

const DURATION_HINT: &str = "write a number with a unit: \"20ms\", \"1s\", \"500us\", \"2min\"";

/// The manifest and the problems found in it: `Err` when the TOML cannot be read into
/// the manifest's shape (syntax, unknown or missing fields, no `[runtime]`), which stops
/// the pass; otherwise every other problem, with the manifest built around them
/// (placeholder values where a field was refused) so that later checks still run.
pub(super) fn parse(
    file: &str,
    text: &str,
) -> Result<(Manifest, Vec<Diagnostic>), Vec<Diagnostic>> {
    let expanded =
        super::expand::expand_env(&SourceMap { file, text }, &|name| std::env::var(name).ok())?;
    let text = expanded.as_str();
    let map = SourceMap { file, text };
    let raw: RawManifest = toml::from_str(text).map_err(|e| {
        let msg = e.message().trim().to_string();
        let hint = if msg.contains("unknown field") {
            "remove the field or fix its spelling (docs/manifest.md lists the fields)"
        } else if msg.contains("missing field") {
            "add the field (docs/manifest.md lists the fields)"
        } else if msg.contains("invalid type") {
            "give the value the type the field expects"
        } else {
            "fix the TOML syntax at this place"
        };
        vec![map.at(e.span(), msg, hint)]
    })?;
    let mut diags = Vec::new();

    let Some(rt) = raw.runtime else {
        return Err(vec![map.at(
            Some(0..0),
            "missing [runtime] table",
            "add `[runtime]` with at least `cycle = \"20ms\"`",
        )]);
    };
    let rt = rt.into_inner();
    let cycle_ns = match parse_duration(rt.cycle.get_ref()) {
        Ok(0) => {
            diags.push(map.at(Some(rt.cycle.span()), "cycle must be > 0", DURATION_HINT));
            1
        }
        Ok(v) => v,
        Err(e) => {
            diags.push(map.at(Some(rt.cycle.span()), format!("cycle: {e}"), DURATION_HINT));
            1
        }
    };
    let clock = match rt.clock.as_ref().map(|c| c.get_ref().as_str()) {
        None | Some("real") => ClockKind::Real,
        Some("sim") => ClockKind::Sim,
        Some(other) => {
            let sp = rt.clock.as_ref().map(|c| c.span());
            diags.push(map.at(
                sp,
                format!("unknown clock `{other}`"),
                "use clock = \"real\" or clock = \"sim\"",
            ));
            ClockKind::Real
        }
    };
    let mut dur = |v: &Option<Spanned<String>>, what: &str| -> Option<u64> {
        let v = v.as_ref()?;
        match parse_duration(v.get_ref()) {
            Ok(ns) => Some(ns),
            Err(e) => {
                diags.push(map.at(Some(v.span()), format!("{what}: {e}"), DURATION_HINT));
                None
            }
        }
    };
    let duration_ns = dur(&rt.duration, "duration");
    let spin_ns = dur(&rt.spin, "spin").unwrap_or(200_000);
    if let Some(d) = &rt.domain {
        let ok = !d.get_ref().is_empty()
            && d.get_ref()
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if !ok {
            diags.push(map.at(
                Some(d.span()),
                format!("invalid domain `{}`", d.get_ref()),
                "use letters, digits, '-' and '_' only",
            ));
        }
    }
    if let Some(p) = &rt.fifo_priority
        && !(1..=99).contains(p.get_ref())
    {
        diags.push(map.at(
            Some(p.span()),
            format!("fifo_priority {} is out of range", p.get_ref()),
            "SCHED_FIFO priorities are 1..=99",
        ));
    }
    if let Some(d) = &rt.base_dir
        && d.get_ref().trim().is_empty()
    {
        diags.push(map.at(
            Some(d.span()),
            "base_dir is empty".to_string(),
            "leave base_dir out (files resolve against the manifest's directory) or name a directory",
        ));
    }
    let runtime = RuntimeSpec {
        base_dir: rt.base_dir.map(|d| d.into_inner()),
        cycle_ns,
        clock,
        duration_ns,
        seed: rt.seed.unwrap_or(0),
        domain: rt.domain.map(|d| d.into_inner()),
        spin_ns,
        realtime: RealtimeSpec {
            fifo_priority: rt.fifo_priority.map(|p| p.into_inner()),
            cpus: rt.cpus.unwrap_or_default(),
        },
    };

    let mut topics = BTreeMap::new();
    for t in raw.topic {
        let t = t.into_inner();
        let mut l = TopicLimits::default();
        l.buffer = t.buffer.unwrap_or(l.buffer);
        l.history = t.history.unwrap_or(l.history);
        l.max_publishers = t.max_publishers.unwrap_or(l.max_publishers);
        l.max_subscribers = t.max_subscribers.unwrap_or(l.max_subscribers);
        l.max_nodes = t.max_nodes.unwrap_or(l.max_nodes);
        if let Some(o) = &t.overflow {
            l.overflow = match o.get_ref().as_str() {
                "drop-oldest" => Overflow::DropOldest,
                "block" => Overflow::Block,
                other => {
                    diags.push(map.at(
                        Some(o.span()),
                        format!("unknown overflow `{other}`"),
                        "use overflow = \"drop-oldest\" or \"block\"",
                    ));
                    l.overflow
                }
            };
        }
        if l.buffer == 0 || l.max_publishers == 0 || l.max_subscribers == 0 || l.max_nodes == 0 {
            diags.push(map.at(
                Some(t.name.span()),
                format!("topic `{}` has a zero limit", t.name.get_ref()),
                "buffer, max_publishers, max_subscribers and max_nodes must be >= 1",
            ));
        }
        if topics
            .insert(t.name.get_ref().clone(), (l, t.name.span()))
            .is_some()
        {
            diags.push(map.at(
                Some(t.name.span()),
                format!("topic `{}` is configured twice", t.name.get_ref()),
                "merge the two [[topic]] tables",
            ));
        }
    }

    let mut actors = Vec::new();
    let mut names = BTreeSet::new();
    for a in raw.actor {
        let span = a.span();
        let a = a.into_inner();
        if !names.insert(a.name.get_ref().clone()) {
            diags.push(map.at(
                Some(a.name.span()),
                format!("actor name `{}` is used twice", a.name.get_ref()),
                "give every [[actor]] a unique name",
            ));
        }
        let rate = *a.rate_hz.get_ref();
        let (ticks_per_cycle, every_cycles) = match fit_rate(rate, cycle_ns) {
            Ok(v) => v,
            Err(hint) => {
                diags.push(map.at(
                    Some(a.rate_hz.span()),
                    format!(
                        "rate_hz = {rate} does not divide into the {} cycle",
                        fmt_ns(cycle_ns)
                    ),
                    hint,
                ));
                (1, 1)
            }
        };
        let period_ns = (1e9 / rate.max(1e-9)).round() as u64;
        let mut supervision = crate::supervisor::Supervision::default();
        supervision.restart = a.restart.unwrap_or(supervision.restart);
        supervision.restart_limit = a.restart_limit.unwrap_or(supervision.restart_limit);
        supervision.on_give_up = a.on_give_up.unwrap_or(supervision.on_give_up);
        supervision.on_miss = a.on_miss.unwrap_or(supervision.on_miss);
        if let Some(b) = &a.restart_backoff {
            match parse_duration(b.get_ref()) {
                Ok(ns) => supervision.backoff_ns = ns,
                Err(e) => diags.push(map.at(
                    Some(b.span()),
                    format!("restart_backoff: {e}"),
                    DURATION_HINT,
                )),
            }
        }
        let deadline_ns = match &a.deadline {
            None => period_ns,
            Some(d) => match parse_duration(d.get_ref()) {
                Ok(0) | Err(_) => {
                    diags.push(map.at(
                        Some(d.span()),
                        format!("invalid deadline `{}`", d.get_ref()),
                        DURATION_HINT,
                    ));
                    period_ns
                }
                Ok(v) => v,
            },
        };
        let super::ports::PortMaps {
            publish,
            subscribe,
            feedback,
            port_spans,
            pub_types,
            sub_types,
        } = super::ports::port_maps(a.publish, a.subscribe);
        let python = python_spec(
            &map,
            a.kind.get_ref(),
            Some(a.kind.span()),
            PythonFields {
                path: a.path,
                class: a.class,
                python: a.python,
            },
            (&publish, pub_types),
            (&subscribe, sub_types),
            &mut diags,
        );
        for topic in publish.values().chain(subscribe.values()) {
            if topic.is_empty()
                || topic.starts_with('/')
                || topic.contains("//")
                || topic.contains(' ')
            {
                diags.push(map.at(
                    Some(span.clone()),
                    format!("invalid topic name `{topic}`"),
                    "topics look like `robot/odometry`: no spaces, no leading '/'",
                ));
            }
        }
        let watchdog = a
            .watchdog
            .and_then(|w| super::watchdog::watchdog(&map, w, &subscribe, &mut diags));
        let (config, config_span) = match a.config {
            Some(c) => (c.get_ref().clone(), Some(c.span())),
            None => (toml::Value::Table(Default::default()), None),
        };
        actors.push(ActorSpec {
            name: a.name.get_ref().clone(),
            kind: a.kind.get_ref().clone(),
            rate_hz: rate,
            period_ns,
            ticks_per_cycle,
            every_cycles,
            process: a
                .process
                .as_ref()
                .map(|p| p.get_ref().clone())
                .unwrap_or_else(|| "main".into()),
            thread: a
                .thread
                .as_ref()
                .map(|p| p.get_ref().clone())
                .unwrap_or_else(|| "main".into()),
            deadline_ns,
            supervision,
            watchdog,
            publish,
            subscribe,
            feedback,
            config,
            python,
            span,
            kind_span: a.kind.span(),
            config_span,
            port_spans,
        });
    }
    if actors.is_empty() {
        diags.push(map.at(
            Some(text.len()..text.len()),
            "the manifest has no [[actor]]",
            "add at least one [[actor]] table with name, kind and rate_hz",
        ));
    }
    let manifest = Manifest {
        file: file.to_string(),
        text: text.to_string(),
        runtime,
        topics,
        actors,
    };
    Ok((manifest, diags))
}

/// Fits a rate to the cycle: `(ticks per cycle, 1)` for rates at or above the cycle rate,
/// `(1, every n cycles)` below it. Errors carry a hint with rates that fit.
fn fit_rate(rate_hz: f64, cycle_ns: u64) -> Result<(u32, u32), String> {
    if !rate_hz.is_finite() || rate_hz <= 0.0 {
        return Err("rate_hz must be a positive number of ticks per second".into());
    }
    let per_cycle = rate_hz * cycle_ns as f64 * 1e-9;
    let near = |x: f64| (x - x.round()).abs() < 1e-6 * x.max(1.0);
    if per_cycle >= 1.0 - 1e-9 && near(per_cycle) && per_cycle.round() <= 100_000.0 {
        return Ok((per_cycle.round() as u32, 1));
    }
    if per_cycle < 1.0 && near(1.0 / per_cycle) {
        return Ok((1, (1.0 / per_cycle).round() as u32));
    }
    let cycle_hz = 1e9 / cycle_ns as f64;
    Err(format!(
        "an actor must tick a whole number of times per cycle, or once every whole number of cycles: \
         with this cycle use e.g. {} or {} Hz, or choose a cycle that both rates divide (for 30 Hz with 50 Hz, cycle = \"100ms\")",
        fmt_hz(cycle_hz),
        fmt_hz(cycle_hz / 2.0)
    ))
}

fn fmt_hz(hz: f64) -> String {
    if (hz - hz.round()).abs() < 1e-9 {
        format!("{}", hz.round() as u64)
    } else {
        format!("{hz:.3}")
    }
}

pub(crate) fn fmt_ns(ns: u64) -> String {
    if ns.is_multiple_of(1_000_000) {
        format!("{} ms", ns / 1_000_000)
    } else if ns.is_multiple_of(1_000) {
        format!("{} us", ns / 1_000)
    } else {
        format!("{ns} ns")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_with_units() {
        assert_eq!(parse_duration("20ms"), Ok(20_000_000));
        assert_eq!(parse_duration("1.5s"), Ok(1_500_000_000));
        assert_eq!(parse_duration("500us"), Ok(500_000));
        assert_eq!(parse_duration("2min"), Ok(120_000_000_000));
        assert_eq!(parse_duration("7ns"), Ok(7));
        assert!(parse_duration("20").unwrap_err().contains("no unit"));
        assert!(parse_duration("x ms").is_err());
        assert!(
            parse_duration("3 weeks")
                .unwrap_err()
                .contains("unknown unit")
        );
    }

    #[test]
    fn rates_fit_the_cycle_or_are_refused() {
        assert_eq!(fit_rate(50.0, 20_000_000), Ok((1, 1)));
        assert_eq!(fit_rate(1000.0, 20_000_000), Ok((20, 1)));
        assert_eq!(fit_rate(10.0, 20_000_000), Ok((1, 5)));
        assert_eq!(fit_rate(30.0, 100_000_000), Ok((3, 1)));
        assert!(fit_rate(30.0, 20_000_000).is_err());
        assert!(fit_rate(0.0, 20_000_000).is_err());
        assert!(fit_rate(f64::NAN, 20_000_000).is_err());
    }
}
