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
use ambit_schemas::{
    BalanceTarget, HumanState, JointState, Message, Odometry, Pose, RunMetrics, Skeleton,
    TaskEpisode,
};
use foxglove::RawChannel;
use serde_json::{Value, json};

use crate::outputs::Outputs;
use crate::{ViewPlan, scene};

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

/// What the view draws from the newest sample of a pass besides its JSON channel.
type Show<T> = fn(&T, &str, &mut Outputs);
/// What the view takes from every sample it reads (cheap: no drawing).
type Each<T> = fn(&T, &mut Outputs);
/// A sample's JSON, written into the buffer.
type ToJson<T> = fn(&T, &mut Vec<u8>);

/// The hooks of one topic.
struct Hooks<T> {
    show: Show<T>,
    each: Option<Each<T>>,
}

impl<T> Clone for Hooks<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Hooks<T> {}

fn show<T>(show: Show<T>) -> Hooks<T> {
    Hooks { show, each: None }
}

/// A typed feed: the subscriber, the topic's JSON channel and the type's hook.
struct TypedFeed<T: Message> {
    topic: String,
    counters: Rc<TopicCounters>,
    sub: Option<ambit_runtime::Sub<T>>,
    latest: Box<T>,
    shown: u64,
    json: Arc<RawChannel>,
    to_json: ToJson<T>,
    buf: Vec<u8>,
    hooks: Hooks<T>,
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
        let each = self.hooks.each;
        let n = sub
            .drain(|m| {
                if let Some(f) = each {
                    f(m, out);
                }
                **latest = *m;
            })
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
            (self.to_json)(m, &mut self.buf);
            let _ = self.buf.flush();
            self.json.log_with_meta(
                &self.buf,
                foxglove::PartialMetadata {
                    log_time: Some(stamp),
                },
            );
        }
        (self.hooks.show)(m, &self.topic, out);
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

/// Serialises straight into the buffer (no `Value` tree); an Ambit message's
/// serialisation into a Vec cannot fail.
fn serde_json_into<T: Message>(m: &T, buf: &mut Vec<u8>) {
    let _ = serde_json::to_writer(buf, m);
}

fn metrics_json_into(m: &RunMetrics, buf: &mut Vec<u8>) {
    let _ = serde_json::to_writer(buf, &metrics_json(m));
}

/// Builds a feed on the thread that polls it (bus ports stay on their thread); its
/// channel already exists (advertised before the run starts).
pub type FeedMaker = Box<dyn FnOnce() -> Box<dyn Feed> + Send>;

/// A feed for `topic` carrying `type_name`, with its JSON channel on `ctx` (created
/// now); `None` for a type this build does not know. `plan` says which topics play
/// which part (the robot's true pose, the human's, the odometry).
pub fn feed_for(
    ctx: &Arc<foxglove::Context>,
    topic: &str,
    type_name: &str,
    plan: &ViewPlan,
) -> Result<Option<FeedMaker>, String> {
    fn go<T: Message>(
        ctx: &Arc<foxglove::Context>,
        topic: &str,
        hooks: Hooks<T>,
        to_json: ToJson<T>,
        schema_of: fn(&T) -> Value,
    ) -> Result<Option<FeedMaker>, String> {
        let mut schema = ambit_runtime::recorder::json_schema(&schema_of(&T::default()));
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
                hooks,
            }) as Box<dyn Feed>
        })))
    }
    if type_name == RunMetrics::TYPE_NAME {
        return go::<RunMetrics>(ctx, topic, show(no_show), metrics_json_into, metrics_json);
    }
    macro_rules! dispatch {
        ($t:ty) => {
            if type_name == <$t as Message>::TYPE_NAME {
                let hooks = hooks_of::<$t>(topic, plan);
                return go::<$t>(ctx, topic, hooks, serde_json_into, serde_value);
            }
        };
    }
    ambit_schemas::for_each_message_type!(dispatch);
    Ok(None)
}

/// The hooks of a topic of type `T`: what it draws (by its type and its part in `plan`).
fn hooks_of<T: Message + 'static>(topic: &str, plan: &ViewPlan) -> Hooks<T> {
    use std::any::Any;
    // Each arm names its type; `cast` turns the typed hooks into `Hooks<T>` (the same type).
    fn cast<U: 'static, T: 'static>(h: Hooks<U>) -> Hooks<T> {
        let b: Box<dyn Any> = Box::new(h);
        b.downcast::<Hooks<T>>().map_or(show(no_show), |h| *h)
    }
    let is = |part: &Option<String>| part.as_deref() == Some(topic);
    let t = T::TYPE_NAME;
    if t == Pose::TYPE_NAME {
        cast::<Pose, T>(show(if is(&plan.robot_base) {
            show_base
        } else {
            show_pose
        }))
    } else if t == HumanState::TYPE_NAME {
        cast::<HumanState, T>(show(if is(&plan.human_truth) {
            show_human_truth
        } else {
            show_human
        }))
    } else if t == Skeleton::TYPE_NAME {
        cast::<Skeleton, T>(show(show_skeleton))
    } else if t == JointState::TYPE_NAME {
        cast::<JointState, T>(show(show_joints))
    } else if t == BalanceTarget::TYPE_NAME {
        cast::<BalanceTarget, T>(Hooks {
            show: no_show,
            each: Some(each_balance_target),
        })
    } else if t == Odometry::TYPE_NAME && is(&plan.odometry) {
        cast::<Odometry, T>(show(show_odometry))
    } else if t == TaskEpisode::TYPE_NAME {
        cast::<TaskEpisode, T>(Hooks {
            show: no_show,
            each: Some(each_episode),
        })
    } else {
        show(no_show)
    }
}

/// Shows one recorded sample (JSON of the type `type_name`) as the live view would
/// (every hook: a recording's conversion draws every sample); samples of other types,
/// or that do not decode, draw nothing.
pub fn show_json(type_name: &str, topic: &str, json: &[u8], plan: &ViewPlan, out: &mut Outputs) {
    fn go<T: Message + 'static>(json: &[u8], topic: &str, plan: &ViewPlan, out: &mut Outputs) {
        match serde_json::from_slice::<T>(json) {
            Ok(m) => {
                let h = hooks_of::<T>(topic, plan);
                out.saw(m.header().stamp_ns);
                if let Some(each) = h.each {
                    each(&m, out);
                }
                (h.show)(&m, topic, out);
            }
            Err(e) => tracing::warn!(
                "view: `{topic}`: a sample that is not a {}: {e}",
                T::TYPE_NAME
            ),
        }
    }
    macro_rules! dispatch {
        ($t:ty) => {
            if type_name == <$t as Message>::TYPE_NAME {
                return go::<$t>(json, topic, plan, out);
            }
        };
    }
    ambit_schemas::for_each_message_type!(dispatch);
}

/// A pose in the map: a pose channel and a frame named after the topic.
fn show_pose(p: &Pose, topic: &str, out: &mut Outputs) {
    out.pose(topic, &scene::pose_in_map(p));
    out.frame(scene::pose_transform(p, topic));
}

/// The robot's map pose: as [`show_pose`], plus its footprint (the links' root), its
/// path and `map -> odom`.
fn show_base(p: &Pose, topic: &str, out: &mut Outputs) {
    show_pose(p, topic, out);
    out.frame(crate::robot::footprint_transform(p));
    out.robot_truth(p);
}

fn show_human(h: &HumanState, topic: &str, out: &mut Outputs) {
    out.pose(topic, &scene::human_in_map(h));
}

/// The human's true position: a pose and their path.
fn show_human_truth(h: &HumanState, topic: &str, out: &mut Outputs) {
    show_human(h, topic, out);
    out.human_truth(h.position.x, h.position.y);
}

fn show_skeleton(s: &Skeleton, _: &str, out: &mut Outputs) {
    out.skeleton(s);
}

fn show_joints(js: &JointState, _: &str, out: &mut Outputs) {
    out.joints(js);
}

fn show_odometry(o: &Odometry, _: &str, out: &mut Outputs) {
    out.odometry(o);
}

fn each_balance_target(t: &BalanceTarget, out: &mut Outputs) {
    out.balance_target(t);
}

fn each_episode(e: &TaskEpisode, out: &mut Outputs) {
    if e.is_start() {
        out.episode_start();
    }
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
