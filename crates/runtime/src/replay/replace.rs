//! `--replay F --replace A,B`: a checked manifest rewritten so a replay takes the actors' place.

use std::path::Path;

use super::{ReplayActor, TimeBase};
use crate::actor::Actor;
use crate::manifest::{CheckedManifest, Manifest};
use crate::registry::Registry;

/// Rewrites `checked` so that one `core.replay` actor takes the place of the actors named
/// in `replace`: it publishes the topics they published, read from `file`, at their log
/// times. It takes the first replaced actor's place in the manifest (so ties in the
/// schedule keep their order), its process and thread, and the fastest replaced rate.
/// The result is checked again against `registry` (which must know `core.replay`).
pub fn replace_with_replay(
    checked: &CheckedManifest,
    registry: &Registry,
    file: &Path,
    replace: &[String],
    time: TimeBase,
) -> Result<CheckedManifest, String> {
    let m = &checked.manifest;
    let mut idx = Vec::new();
    for name in replace {
        match m.actors.iter().position(|a| &a.name == name) {
            Some(i) => idx.push(i),
            None => {
                return Err(format!(
                    "--replace {name}: {} has no actor `{name}` (its actors: {})",
                    m.file,
                    m.actors
                        .iter()
                        .map(|a| a.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
        }
    }
    if idx.is_empty() {
        return Err("--replace needs at least one actor name".into());
    }
    idx.sort_unstable();
    idx.dedup();
    let mut topics = toml::map::Map::new();
    for b in &checked.bindings {
        if idx.contains(&b.actor) && b.direction == crate::actor::Direction::Publish {
            topics.insert(b.topic.clone(), toml::Value::String(b.type_name.into()));
        }
    }
    if topics.is_empty() {
        return Err(format!(
            "--replace: actor(s) {} publish nothing, so there is nothing to replay",
            replace.join(", ")
        ));
    }
    let info = crate::recorder::read_recording(file, |_, _, _| {})?;
    for (topic, ty) in &topics {
        let ty = ty.as_str().unwrap_or_default();
        match info.channels.iter().find(|c| &c.topic == topic) {
            None => {
                return Err(format!(
                    "{} has no topic `{topic}`, which the replaced actors publish \
                     (hint: record it, e.g. --record-topics {topic})",
                    file.display()
                ));
            }
            Some(c) if c.schema != ty => {
                return Err(format!(
                    "{}: topic `{topic}` is recorded as `{}` but {} publishes `{ty}`",
                    file.display(),
                    c.schema,
                    m.file
                ));
            }
            Some(_) => {}
        }
    }
    let fastest = *idx
        .iter()
        .min_by_key(|&&i| m.actors[i].period_ns)
        .unwrap_or(&idx[0]);
    let mut spec = m.actors[fastest].clone();
    let first = &m.actors[idx[0]];
    spec.process = first.process.clone();
    spec.thread = first.thread.clone();
    spec.name = (0..)
        .map(|k| {
            if k == 0 {
                "replay".to_string()
            } else {
                format!("replay_{k}")
            }
        })
        .find(|n| !m.actors.iter().any(|a| &a.name == n))
        .unwrap_or_default();
    spec.kind = ReplayActor::KIND.into();
    spec.publish.clear();
    spec.subscribe.clear();
    spec.feedback.clear();
    spec.port_spans.clear();
    let abs = std::fs::canonicalize(file).unwrap_or_else(|_| file.to_path_buf());
    let mut config = toml::map::Map::new();
    config.insert("file".into(), abs.display().to_string().into());
    config.insert("topics".into(), toml::Value::Table(topics));
    config.insert(
        "time".into(),
        match time {
            TimeBase::Log => "log",
            TimeBase::Start => "start",
        }
        .into(),
    );
    spec.config = toml::Value::Table(config);
    let mut manifest: Manifest = m.clone();
    let mut actors = Vec::with_capacity(m.actors.len());
    for (i, a) in m.actors.iter().enumerate() {
        if i == idx[0] {
            actors.push(spec.clone());
        } else if !idx.contains(&i) {
            actors.push(a.clone());
        }
    }
    manifest.actors = actors;
    manifest.check(registry).map_err(|d| d.to_string())
}
