//! `core.replay`: the actor kind that publishes recorded topics at their log times.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::Deserialize;

use super::{Track, read_topics, typed_track};
use crate::actor::{Actor, Context, Ports};
use crate::error::ActorError;

/// How log times map onto the run's clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TimeBase {
    /// A sample is due at its log time itself (sim clock: both runs start at 0 ns).
    #[default]
    Log,
    /// The recording's first log time is the replay actor's start time (real clock).
    Start,
}

/// Config of `core.replay`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplayConfig {
    /// The MCAP recording.
    pub file: PathBuf,
    /// Topics to republish with their type names (each becomes a publisher port named
    /// after the topic).
    pub topics: BTreeMap<String, String>,
    /// How log times map onto the run's clock.
    #[serde(default)]
    pub time: TimeBase,
}

/// `core.replay`: publishes recorded topics at their log times. Samples are decoded in
/// `start` (reading the file is a side effect `new` must not have); each tick publishes
/// every sample that is due, allocation-free.
pub struct ReplayActor {
    file: PathBuf,
    topics: BTreeMap<String, String>,
    time: TimeBase,
    tracks: Vec<Box<dyn Track>>,
    offset: i128,
    restamped: u64,
    late_max_ns: u64,
}

impl Actor for ReplayActor {
    const KIND: &'static str = "core.replay";
    type Config = ReplayConfig;

    fn new(c: ReplayConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        if c.topics.is_empty() {
            return Err(ActorError::Config(
                "`topics` is empty: name at least one topic to replay".into(),
            ));
        }
        // Declare the ports now (their types come from the config) so `ambit check` and
        // the scheduler's topological order see them; samples are attached at start.
        let mut tracks: Vec<Box<dyn Track>> = Vec::new();
        for (topic, type_name) in &c.topics {
            tracks.push(typed_track(topic, type_name, ports)?);
        }
        Ok(Self {
            file: c.file,
            topics: c.topics,
            time: c.time,
            tracks,
            offset: 0,
            restamped: 0,
            late_max_ns: 0,
        })
    }

    fn start(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let wanted: Vec<String> = self.topics.keys().cloned().collect();
        let raw = read_topics(&self.file, Some(&wanted)).map_err(ActorError::Config)?;
        for (topic, (type_name, _)) in &raw {
            if self.topics.get(topic) != Some(type_name) {
                return Err(ActorError::Config(format!(
                    "topic `{topic}` is recorded as `{type_name}` but the run publishes it as `{}`",
                    self.topics.get(topic).map(String::as_str).unwrap_or("?")
                )));
            }
        }
        for t in self.tracks.iter_mut() {
            t.load(&raw[t.topic()].1)?;
        }
        self.offset = match self.time {
            TimeBase::Log => 0,
            TimeBase::Start => {
                let first = raw
                    .values()
                    .filter_map(|(_, s)| s.first().map(|(t, _)| *t))
                    .min()
                    .unwrap_or(0);
                ctx.now_ns() as i128 - first as i128
            }
        };
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let now = ctx.now_ns() as i128;
        for t in self.tracks.iter_mut() {
            while let Some(log) = t.next_log_ns() {
                let due = log as i128 + self.offset;
                if due > now {
                    break;
                }
                self.late_max_ns = self.late_max_ns.max((now - due) as u64);
                if t.publish_next((due.max(0)) as u64)? {
                    self.restamped += 1;
                }
            }
        }
        Ok(())
    }

    fn results(&self) -> Option<serde_json::Value> {
        let topics: serde_json::Map<String, serde_json::Value> = self
            .tracks
            .iter()
            .map(|t| {
                (
                    t.topic().to_string(),
                    serde_json::json!({"published": t.published(), "recorded": t.len()}),
                )
            })
            .collect();
        Some(serde_json::json!({"replay": {
            "file": self.file.display().to_string(),
            "topics": topics,
            "restamped": self.restamped,
            "late_max_ns": self.late_max_ns,
        }}))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_replay_config_without_topics_is_refused() {
        let c: ReplayConfig = toml::from_str("file = \"x.mcap\"\ntopics = {}").unwrap();
        let map = BTreeMap::new();
        let limits = |_: &str| crate::bus::TopicLimits::default();
        let mut ports = Ports::standalone(None, &map, &map, &limits, Default::default());
        let err = ReplayActor::new(c, &mut ports).err().unwrap();
        assert!(err.to_string().contains("topics"), "{err}");
    }

    #[test]
    fn a_replay_declares_one_typed_port_per_topic_and_refuses_unknown_types() {
        let c: ReplayConfig = toml::from_str(
            "file = \"x.mcap\"\ntopics = { \"demo/a\" = \"ambit::Blob256\", \"w\" = \"ambit::WalkCommand\" }",
        )
        .unwrap();
        let map = BTreeMap::new();
        let limits = |_: &str| crate::bus::TopicLimits::default();
        let mut ports = Ports::standalone(None, &map, &map, &limits, Default::default());
        ReplayActor::new(c, &mut ports).unwrap();
        let d: Vec<_> = ports
            .declared()
            .iter()
            .map(|d| (d.topic.as_str(), d.type_name))
            .collect();
        assert_eq!(
            d,
            vec![("demo/a", "ambit::Blob256"), ("w", "ambit::WalkCommand")]
        );
        let bad: ReplayConfig =
            toml::from_str("file = \"x.mcap\"\ntopics = { t = \"ambit::Nope\" }").unwrap();
        let mut ports = Ports::standalone(None, &map, &map, &limits, Default::default());
        let err = ReplayActor::new(bad, &mut ports).err().unwrap();
        assert!(err.to_string().contains("ambit::Nope"), "{err}");
    }
}
