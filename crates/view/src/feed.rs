//! The bus side of the view: one subscriber per topic, drained by the view thread.
//!
//! Each pass takes everything queued on a topic and shows only the newest sample (a
//! person looks at the present; on the sim clock topics run hundreds of times faster
//! than anyone can look). Samples not shown are counted as dropped: those the view
//! read and skipped, and those the bus replaced before it read them (header sequence
//! gaps, counted by the subscriber). The subscriber's own buffer is the bounded queue
//! between the run and the view: a publisher never waits for the view (topics with
//! `overflow = "block"` are not viewed).

use std::io::Write as _;
use std::rc::Rc;
use std::sync::Arc;

use ambit_runtime::Bus;
use ambit_runtime::metrics::TopicCounters;
use ambit_schemas::{HumanState, JointState, Message, Pose, RunMetrics, Skeleton};
use foxglove::RawChannel;
use foxglove::messages::FrameTransforms;
use serde_json::{Value, json};

use crate::outputs::Outputs;
use crate::scene;

/// One viewed topic.
pub trait Feed {
    /// The bus topic.
    fn topic(&self) -> &str;
    /// Joins the topic if it is not yet joined (it exists once its publisher is built);
    /// `Ok(false)` while it does not exist.
    fn join(&mut self, bus: &Bus) -> bool;
    /// Drains the subscriber and shows the newest sample. Errors name the topic.
    fn poll(&mut self, out: &mut Outputs) -> Result<(), String>;
    /// `(received, shown, dropped)` so far.
    fn counts(&self) -> (u64, u64, u64);
}

/// What the view draws from one sample besides its JSON channel.
type Show<T> = fn(&T, &str, &mut Outputs);

/// A typed feed: the subscriber, the topic's JSON channel and the type's hook.
struct TypedFeed<T: Message> {
    topic: String,
    counters: Rc<TopicCounters>,
    sub: Option<ambit_runtime::Sub<T>>,
    latest: Box<T>,
    shown: u64,
    json: Arc<RawChannel>,
    to_json: fn(&T) -> Value,
    buf: Vec<u8>,
    show: Show<T>,
}

impl<T: Message> Feed for TypedFeed<T> {
    fn topic(&self) -> &str {
        &self.topic
    }

    fn join(&mut self, bus: &Bus) -> bool {
        if self.sub.is_none() {
            match bus.join::<T>(&self.topic, self.counters.clone()) {
                Ok(s) => self.sub = Some(s),
                Err(e) => tracing::debug!("view: not yet joined: {e}"),
            }
        }
        self.sub.is_some()
    }

    fn poll(&mut self, out: &mut Outputs) -> Result<(), String> {
        let Some(sub) = self.sub.as_mut() else {
            return Ok(());
        };
        let latest = &mut self.latest;
        let n = sub
            .drain(|m| **latest = *m)
            .map_err(|e| format!("view: topic `{}`: {e}", self.topic))?;
        if n == 0 {
            return Ok(());
        }
        self.shown += 1;
        let m = &*self.latest;
        let stamp = m.header().stamp_ns;
        out.saw(stamp);
        if self.json.has_sinks() {
            self.buf.clear();
            // A Value's serialisation into a Vec cannot fail.
            let _ = serde_json::to_writer(&mut self.buf, &(self.to_json)(m));
            let _ = self.buf.flush();
            self.json.log_with_meta(
                &self.buf,
                foxglove::PartialMetadata {
                    log_time: Some(stamp),
                },
            );
        }
        (self.show)(m, &self.topic, out);
        Ok(())
    }

    fn counts(&self) -> (u64, u64, u64) {
        let received = self.counters.received.get();
        let lost = self.counters.lost.get();
        (
            received,
            self.shown,
            lost + received.saturating_sub(self.shown),
        )
    }
}

fn no_show<T>(_: &T, _: &str, _: &mut Outputs) {}

fn serde_value<T: Message>(m: &T) -> Value {
    serde_json::to_value(m).unwrap_or(Value::Null)
}

/// Builds a feed on the thread that polls it (bus ports stay on their thread); its
/// channel already exists (advertised before the run starts).
pub type FeedMaker = Box<dyn FnOnce() -> Box<dyn Feed> + Send>;

/// A feed for `topic` carrying `type_name`, with its JSON channel on `ctx` (created
/// now); `None` for a type this build does not know. `robot_base` is the topic of the
/// robot's map pose.
pub fn feed_for(
    ctx: &Arc<foxglove::Context>,
    topic: &str,
    type_name: &str,
    robot_base: Option<&str>,
) -> Result<Option<FeedMaker>, String> {
    fn go<T: Message>(
        ctx: &Arc<foxglove::Context>,
        topic: &str,
        show: Show<T>,
        to_json: fn(&T) -> Value,
    ) -> Result<Option<FeedMaker>, String> {
        let schema = ambit_runtime::recorder::json_schema(&to_json(&T::default()));
        let mut schema = schema;
        if let Some(o) = schema.as_object_mut() {
            o.insert("title".into(), json!(T::TYPE_NAME));
        }
        let json = ctx
            .channel_builder(topic)
            .message_encoding("json")
            .schema(foxglove::Schema::new(
                T::TYPE_NAME,
                "jsonschema",
                serde_json::to_vec(&schema).unwrap_or_default(),
            ))
            .build_raw()
            .map_err(|e| format!("view: cannot create the channel of `{topic}`: {e}"))?;
        let topic = topic.to_string();
        Ok(Some(Box::new(move || {
            Box::new(TypedFeed::<T> {
                counters: Rc::new(TopicCounters {
                    topic: topic.clone(),
                    type_name: T::TYPE_NAME,
                    ..Default::default()
                }),
                topic,
                sub: None,
                latest: Box::default(),
                shown: 0,
                json,
                to_json,
                buf: Vec::with_capacity(4096),
                show,
            }) as Box<dyn Feed>
        })))
    }
    let is_base = robot_base == Some(topic);
    match type_name {
        n if n == Pose::TYPE_NAME && is_base => go::<Pose>(ctx, topic, show_base, serde_value),
        n if n == Pose::TYPE_NAME => go::<Pose>(ctx, topic, show_pose, serde_value),
        n if n == HumanState::TYPE_NAME => go::<HumanState>(ctx, topic, show_human, serde_value),
        n if n == Skeleton::TYPE_NAME => go::<Skeleton>(ctx, topic, show_skeleton, serde_value),
        n if n == JointState::TYPE_NAME => go::<JointState>(ctx, topic, show_joints, serde_value),
        n if n == RunMetrics::TYPE_NAME => go::<RunMetrics>(ctx, topic, no_show, metrics_json),
        _ => {
            macro_rules! dispatch {
                ($t:ty) => {
                    if type_name == <$t as Message>::TYPE_NAME {
                        return go::<$t>(ctx, topic, no_show, serde_value);
                    }
                };
            }
            ambit_schemas::for_each_message_type!(dispatch);
            Ok(None)
        }
    }
}

/// Shows one recorded sample (JSON of the type `type_name`) as the live view would;
/// samples of other types, or that do not decode, draw nothing.
pub fn show_json(
    type_name: &str,
    topic: &str,
    json: &[u8],
    robot_base: Option<&str>,
    out: &mut Outputs,
) {
    fn go<T: Message>(json: &[u8], topic: &str, out: &mut Outputs, show: Show<T>) {
        match serde_json::from_slice::<T>(json) {
            Ok(m) => show(&m, topic, out),
            Err(e) => tracing::warn!(
                "view: `{topic}`: a sample that is not a {}: {e}",
                T::TYPE_NAME
            ),
        }
    }
    match type_name {
        n if n == Pose::TYPE_NAME && robot_base == Some(topic) => go(json, topic, out, show_base),
        n if n == Pose::TYPE_NAME => go(json, topic, out, show_pose),
        n if n == HumanState::TYPE_NAME => go(json, topic, out, show_human),
        n if n == Skeleton::TYPE_NAME => go(json, topic, out, show_skeleton),
        n if n == JointState::TYPE_NAME => go(json, topic, out, show_joints),
        _ => {}
    }
}

/// A pose in the map: a pose channel and a frame named after the topic.
fn show_pose(p: &Pose, topic: &str, out: &mut Outputs) {
    out.pose(topic, &scene::pose_in_map(p));
    out.transforms(&FrameTransforms {
        transforms: vec![scene::pose_transform(p, topic)],
    });
}

/// The robot's map pose: as [`show_pose`], plus its footprint (the links' root).
fn show_base(p: &Pose, topic: &str, out: &mut Outputs) {
    show_pose(p, topic, out);
    out.transforms(&FrameTransforms {
        transforms: vec![crate::robot::footprint_transform(p)],
    });
}

fn show_human(h: &HumanState, topic: &str, out: &mut Outputs) {
    out.pose(topic, &scene::human_in_map(h));
}

fn show_skeleton(s: &Skeleton, _: &str, out: &mut Outputs) {
    out.skeleton(&scene::skeleton_scene(s));
}

fn show_joints(js: &JointState, topic: &str, out: &mut Outputs) {
    out.robot(js, topic);
}

/// Live metrics for plots: per actor `{ticks, deadline_misses, tick_p50_ns, ...}` keyed
/// by actor name (Foxglove paths such as `_metrics/main.actors.balancer.tick_p50_ns`).
fn metrics_json(m: &RunMetrics) -> Value {
    let name = |b: &[u8; ambit_schemas::run_metrics::METRICS_NAME]| {
        ambit_schemas::run_metrics::name_of(b).to_string()
    };
    let actors: serde_json::Map<String, Value> = m.actors
        [..(m.actor_count as usize).min(m.actors.len())]
        .iter()
        .map(|a| {
            (
                name(&a.name),
                json!({
                    "ticks": a.ticks,
                    "deadline_misses": a.deadline_misses,
                    "tick_p50_ns": a.tick_p50_ns,
                    "tick_p99_ns": a.tick_p99_ns,
                    "jitter_p50_ns": a.jitter_p50_ns,
                    "jitter_p99_ns": a.jitter_p99_ns,
                    "restarts": a.restarts,
                }),
            )
        })
        .collect();
    let topics: serde_json::Map<String, Value> = m.topics
        [..(m.topic_count as usize).min(m.topics.len())]
        .iter()
        .map(|t| {
            (
                name(&t.name),
                json!({"published": t.published, "received": t.received, "lost": t.lost}),
            )
        })
        .collect();
    json!({
        "process": name(&m.process),
        "uptime_s": m.uptime_ns as f64 * 1e-9,
        "actors": actors,
        "topics": topics,
    })
}
