//! The `watchdog` field of an `[[actor]]`: parsing and checks with positions.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

use super::diag::{Diagnostic, SourceMap, closest};
use super::parse::parse_duration;
use crate::watchdog::WatchdogSpec;

/// `watchdog = { misses = 3, max_input_age = "100ms", inputs = ["state"] }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWatchdog {
    misses: Option<Spanned<u32>>,
    max_input_age: Option<Spanned<String>>,
    inputs: Option<Vec<Spanned<String>>>,
}

const HINT: &str = "write watchdog = { misses = 3, max_input_age = \"100ms\" } \
                    (misses: consecutive deadline misses; max_input_age: a duration)";

/// Checks a raw watchdog table against the actor's subscriber ports (`subscribe`:
/// port -> topic). Problems go to `diags`; `None` when the table is unusable.
pub(super) fn watchdog(
    map: &SourceMap<'_>,
    raw: Spanned<RawWatchdog>,
    subscribe: &BTreeMap<String, String>,
    diags: &mut Vec<Diagnostic>,
) -> Option<WatchdogSpec> {
    let span = raw.span();
    let raw = raw.into_inner();
    let n = diags.len();
    let mut spec = WatchdogSpec::default();
    if let Some(m) = &raw.misses {
        if *m.get_ref() == 0 {
            diags.push(map.at(
                Some(m.span()),
                "watchdog misses must be >= 1",
                "misses = N trips after N consecutive deadline misses; use e.g. misses = 3",
            ));
        }
        spec.misses = Some(*m.get_ref());
    }
    if let Some(a) = &raw.max_input_age {
        match parse_duration(a.get_ref()) {
            Ok(0) => diags.push(map.at(
                Some(a.span()),
                "watchdog max_input_age must be > 0",
                "give the oldest acceptable input age, e.g. max_input_age = \"100ms\"",
            )),
            Ok(ns) => spec.max_input_age_ns = Some(ns),
            Err(e) => diags.push(map.at(
                Some(a.span()),
                format!("watchdog max_input_age: {e}"),
                "write a number with a unit: \"20ms\", \"1s\", \"500us\"",
            )),
        }
    }
    for port in raw.inputs.unwrap_or_default() {
        if !subscribe.contains_key(port.get_ref()) {
            let hint = match closest(port.get_ref(), subscribe.keys().map(String::as_str)) {
                Some(c) => format!("did you mean `{c}`? inputs name subscriber ports"),
                None => format!(
                    "inputs name subscriber ports of this actor (it has: {})",
                    list(subscribe)
                ),
            };
            diags.push(map.at(
                Some(port.span()),
                format!(
                    "watchdog input `{}` is not a subscriber port",
                    port.get_ref()
                ),
                hint,
            ));
        }
        spec.inputs.push(port.into_inner());
    }
    if !spec.inputs.is_empty() && raw.max_input_age.is_none() {
        diags.push(map.at(
            Some(span.clone()),
            "watchdog inputs are listed without max_input_age",
            "add max_input_age = \"100ms\" (the age at which an input counts as stale)",
        ));
    }
    if raw.max_input_age.is_some() && subscribe.is_empty() {
        diags.push(map.at(
            Some(span.clone()),
            "watchdog max_input_age on an actor without subscriber ports",
            "watch an actor that subscribes to its inputs, or remove max_input_age",
        ));
    }
    if raw.misses.is_none() && raw.max_input_age.is_none() {
        diags.push(map.at(Some(span), "the watchdog watches nothing", HINT));
    }
    (diags.len() == n).then_some(spec)
}

fn list(subscribe: &BTreeMap<String, String>) -> String {
    if subscribe.is_empty() {
        return "none".into();
    }
    subscribe
        .keys()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .join(", ")
}
