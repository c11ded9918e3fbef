//! The watchdog: puts the run in safe mode when a watched actor (typically the
//! balancer) misses `misses` consecutive cycles (late, overrun, or down after a failure),
//! or when one of its inputs goes stale (the newest sample's header `stamp_ns` is older
//! than `max_input_age`).
//!
//! Staleness is judged from the stamps publishers write, never assumed: a publisher that
//! stops, dies, or forwards old samples all make the input stale. Before the first sample
//! arrives, an input's age counts from the time the actor was (re)built, so an input that
//! never arrives trips the watchdog too.
//!
//! The scheduler owns one [`Watchdog`] per actor whose manifest has a `watchdog` table
//! and calls it after every release; this module is the pure state machine.

use std::rc::Rc;

use crate::actor::{Direction, PortDecl};
use crate::metrics::TopicCounters;

/// An actor's `watchdog = { misses = 3, max_input_age = "100ms", inputs = ["state"] }`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct WatchdogSpec {
    /// Consecutive missed cycles that trip the watchdog: skipped or overrun ticks (real
    /// clock only: the sim clock has no deadlines) and releases while the actor is down.
    pub misses: Option<u32>,
    /// Largest age of an input's newest sample at a tick, ns.
    pub max_input_age_ns: Option<u64>,
    /// Subscriber ports watched for staleness (empty: every subscriber port).
    pub inputs: Vec<String>,
}

/// Why the watchdog tripped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Trip {
    /// `count` consecutive deadline misses.
    Misses {
        /// Consecutive misses when it tripped.
        count: u32,
    },
    /// The newest sample on `topic` was `age_ns` old (or none arrived for that long).
    StaleInput {
        /// The stale topic.
        topic: String,
        /// Its age, ns.
        age_ns: u64,
    },
}

impl std::fmt::Display for Trip {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Trip::Misses { count } => write!(f, "{count} consecutive deadline misses"),
            Trip::StaleInput { topic, age_ns } => write!(
                f,
                "input `{topic}` is stale: newest sample {:.1} ms old",
                *age_ns as f64 * 1e-6
            ),
        }
    }
}

/// The watchdog of one actor.
#[derive(Debug)]
pub struct Watchdog {
    spec: WatchdogSpec,
    consecutive: u32,
    /// Counters of the watched subscriber ports of the current incarnation.
    watched: Vec<Rc<TopicCounters>>,
    /// When the current incarnation was built, ns (age origin before a first sample).
    since_ns: u64,
    tripped: bool,
}

impl Watchdog {
    /// A watchdog with nothing watched yet (see [`Watchdog::watch`]).
    pub fn new(spec: WatchdogSpec) -> Self {
        Self {
            spec,
            consecutive: 0,
            watched: Vec::new(),
            since_ns: 0,
            tripped: false,
        }
    }

    /// Watches the subscriber ports of a freshly built incarnation of the actor:
    /// `declared` and `counters` are the ports' declarations and counters, in the same
    /// order; `now_ns` is the build time on the run's clock.
    pub fn watch(&mut self, declared: &[PortDecl], counters: &[Rc<TopicCounters>], now_ns: u64) {
        self.watched.clear();
        for (d, c) in declared.iter().zip(counters) {
            let wanted = self.spec.inputs.is_empty() || self.spec.inputs.contains(&d.port);
            if d.direction == Direction::Subscribe && wanted {
                self.watched.push(c.clone());
            }
        }
        self.since_ns = now_ns;
        self.consecutive = 0;
    }

    /// The run starts at `now_ns`: inputs without a sample yet are aged from here.
    pub fn started(&mut self, now_ns: u64) {
        self.since_ns = now_ns;
    }

    /// Whether the watchdog has tripped (it trips once; safe mode is latched).
    pub fn tripped(&self) -> bool {
        self.tripped
    }

    /// The release was missed (skipped, or its tick overran the deadline).
    pub fn missed(&mut self) -> Option<Trip> {
        self.consecutive = self.consecutive.saturating_add(1);
        let limit = self.spec.misses?;
        if self.consecutive >= limit {
            return self.trip(Trip::Misses {
                count: self.consecutive,
            });
        }
        None
    }

    /// The release ran within its deadline: the consecutive count restarts.
    pub fn on_time(&mut self) {
        self.consecutive = 0;
    }

    /// After a tick at `now_ns`: the first watched input whose newest sample is older
    /// than `max_input_age`, if any. Allocates only when it trips.
    pub fn check_inputs(&mut self, now_ns: u64) -> Option<Trip> {
        let max = self.spec.max_input_age_ns?;
        let stale = self.watched.iter().find_map(|c| {
            let newest = c.last_stamp_ns.get().unwrap_or(self.since_ns);
            let age = now_ns.saturating_sub(newest);
            (age > max).then_some((c, age))
        });
        let (c, age_ns) = stale?;
        let trip = Trip::StaleInput {
            topic: c.topic.clone(),
            age_ns,
        };
        self.trip(trip)
    }

    fn trip(&mut self, t: Trip) -> Option<Trip> {
        if self.tripped {
            return None;
        }
        self.tripped = true;
        Some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn port(name: &str, direction: Direction) -> PortDecl {
        PortDecl {
            port: name.into(),
            topic: format!("t/{name}"),
            type_name: "x",
            size: 0,
            direction,
        }
    }

    fn counters(name: &str) -> Rc<TopicCounters> {
        Rc::new(TopicCounters {
            topic: format!("t/{name}"),
            ..Default::default()
        })
    }

    #[test]
    fn trips_on_the_nth_consecutive_miss_only() {
        let mut w = Watchdog::new(WatchdogSpec {
            misses: Some(3),
            ..Default::default()
        });
        assert_eq!(w.missed(), None);
        assert_eq!(w.missed(), None);
        w.on_time(); // two misses, then an on-time tick: the count restarts
        assert_eq!(w.missed(), None);
        assert_eq!(w.missed(), None);
        assert_eq!(w.missed(), Some(Trip::Misses { count: 3 }));
        assert!(w.tripped());
        assert_eq!(w.missed(), None, "trips once");
    }

    #[test]
    fn stale_from_header_stamps_and_from_the_build_time_before_any_sample() {
        let mut w = Watchdog::new(WatchdogSpec {
            max_input_age_ns: Some(100),
            inputs: vec!["state".into()],
            ..Default::default()
        });
        let decl = [
            port("cmd", Direction::Publish),
            port("other", Direction::Subscribe),
            port("state", Direction::Subscribe),
        ];
        let c = [counters("cmd"), counters("other"), counters("state")];
        w.watch(&decl, &c, 1_000);
        // No sample yet: age counts from the build time.
        assert_eq!(w.check_inputs(1_100), None);
        c[2].last_stamp_ns.set(Some(1_050));
        assert_eq!(w.check_inputs(1_150), None); // 100 old: not more than the limit
        // `other` is not watched, so its silence does not matter; `state` is 101 old.
        assert_eq!(
            w.check_inputs(1_151),
            Some(Trip::StaleInput {
                topic: "t/state".into(),
                age_ns: 101
            })
        );
    }

    #[test]
    fn an_input_that_never_arrives_trips_and_a_future_stamp_is_fresh() {
        let mut w = Watchdog::new(WatchdogSpec {
            max_input_age_ns: Some(10),
            ..Default::default()
        });
        let c = [counters("a")];
        w.watch(&[port("a", Direction::Subscribe)], &c, 500);
        assert!(matches!(
            w.check_inputs(511),
            Some(Trip::StaleInput { age_ns: 11, .. })
        ));
        let mut w = Watchdog::new(WatchdogSpec {
            max_input_age_ns: Some(10),
            ..Default::default()
        });
        w.watch(&[port("a", Direction::Subscribe)], &c, 0);
        c[0].last_stamp_ns.set(Some(900)); // another process's clock slightly ahead
        assert_eq!(w.check_inputs(800), None);
    }
}
