//! Live metrics: each scheduler thread publishes a [`RunMetrics`] snapshot of its actors'
//! statistics and its topics' counters once a second (wall time) on
//! `ambit/<domain>/_metrics/<process>`, for `ambit top`. Filling the fixed-size message
//! in shared memory allocates nothing.

use std::cell::Cell;
use std::rc::Rc;

use ambit_schemas::run_metrics::set_name;
use ambit_schemas::{METRICS_ACTORS, METRICS_TOPICS, RunMetrics};

use crate::bus::{Bus, Pub, TopicLimits};
use crate::metrics::{ActorStats, TopicCounters};

/// Publish period of the live metrics, ns (wall time).
pub const METRICS_PERIOD_NS: u64 = 1_000_000_000;

/// The metrics topic of a scheduler thread (`who` is the process, or `process-thread`).
pub fn metrics_topic(who: &str) -> String {
    format!("_metrics/{who}")
}

/// The metrics publisher of one scheduler thread.
pub struct LiveMetrics {
    port: Pub<RunMetrics>,
    who: String,
    start_ns: u64,
    next_ns: u64,
    failed: bool,
}

impl LiveMetrics {
    /// Opens `_metrics/<who>`; `None` (with a warning) if the bus refuses: live metrics
    /// are a convenience and never stop a run.
    pub fn open(bus: &Bus, who: &str, clock: Rc<Cell<u64>>, now_ns: u64) -> Option<Self> {
        let topic = metrics_topic(who);
        let limits = TopicLimits {
            buffer: 2,
            history: 1,
            ..TopicLimits::default()
        };
        let counters = Rc::new(TopicCounters {
            topic: topic.clone(),
            type_name: <RunMetrics as ambit_schemas::Message>::TYPE_NAME,
            ..Default::default()
        });
        match bus.publisher::<RunMetrics>(&topic, &limits, clock, counters) {
            Ok(port) => Some(Self {
                port,
                who: who.to_string(),
                start_ns: now_ns,
                next_ns: now_ns,
                failed: false,
            }),
            Err(e) => {
                tracing::warn!("live metrics off: {e}");
                None
            }
        }
    }

    /// Publishes a snapshot if a period has passed since the last one (`now_ns`:
    /// CLOCK_MONOTONIC). `actors` yields (name, statistics, restarts).
    pub fn maybe_publish<'a>(
        &mut self,
        now_ns: u64,
        actors: impl Iterator<Item = (&'a str, &'a ActorStats, u64)>,
        counters: &[Rc<TopicCounters>],
    ) {
        if now_ns < self.next_ns || self.failed {
            return;
        }
        self.next_ns = now_ns + METRICS_PERIOD_NS;
        let (who, start) = (&self.who, self.start_ns);
        let r = self.port.publish_with(|m| {
            set_name(&mut m.process, who);
            m.uptime_ns = now_ns.saturating_sub(start);
            let mut n = 0;
            for (name, s, restarts) in actors.take(METRICS_ACTORS) {
                let a = &mut m.actors[n];
                set_name(&mut a.name, name);
                a.ticks = s.ticks;
                a.deadline_misses = s.deadline_misses;
                a.restarts = restarts;
                let q = |h: &hdrhistogram::Histogram<u64>, p: f64| {
                    if h.is_empty() {
                        0
                    } else {
                        h.value_at_quantile(p)
                    }
                };
                a.tick_p50_ns = q(&s.tick_ns, 0.5);
                a.tick_p99_ns = q(&s.tick_ns, 0.99);
                a.jitter_p50_ns = q(&s.start_jitter_ns, 0.5);
                a.jitter_p99_ns = q(&s.start_jitter_ns, 0.99);
                n += 1;
            }
            m.actor_count = n as u32;
            // Sum the ports of one topic (a thread may publish and read the same topic).
            let mut t = 0;
            for c in counters {
                let mut name = [0u8; ambit_schemas::METRICS_NAME];
                set_name(&mut name, &c.topic);
                let slot = match m.topics[..t].iter().position(|x| x.name == name) {
                    Some(i) => i,
                    None if t < METRICS_TOPICS => {
                        m.topics[t].name = name;
                        t += 1;
                        t - 1
                    }
                    None => continue,
                };
                let x = &mut m.topics[slot];
                x.published += c.published.get();
                x.received += c.received.get();
                x.lost += c.lost.get();
            }
            m.topic_count = t as u32;
        });
        if let Err(e) = r {
            tracing::warn!("live metrics stopped: {e}");
            self.failed = true;
        }
    }
}
