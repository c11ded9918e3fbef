//! The live metrics snapshot each scheduler thread publishes once a second: its content
//! (names, quantiles, per-topic sums) and that filling it allocates nothing beyond what
//! a bare publish of the same type on the bus costs.

use std::cell::Cell;
use std::rc::Rc;

use ambit_runtime::Bus;
use ambit_runtime::live_metrics::{LiveMetrics, METRICS_PERIOD_NS};
use ambit_runtime::metrics::{ActorStats, TopicCounters};
use ambit_schemas::RunMetrics;
use ambit_schemas::run_metrics::name_of;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn counters(topic: &str, published: u64, received: u64, lost: u64) -> Rc<TopicCounters> {
    Rc::new(TopicCounters {
        topic: topic.into(),
        type_name: "ambit::Blob64",
        published: Cell::new(published),
        received: Cell::new(received),
        lost: Cell::new(lost),
        ..Default::default()
    })
}

#[test]
fn a_snapshot_carries_the_stats_and_its_fill_allocates_nothing() {
    let domain = format!("metricstest{}", std::process::id());
    let bus = Bus::new(&domain, "sched").unwrap();
    let clock = Rc::new(Cell::new(0u64));
    let t0 = 1_000_000_000;
    let mut live = LiveMetrics::open(&bus, "main", clock.clone(), t0).unwrap();
    let reader = Bus::new(&domain, "reader").unwrap();
    let mut sub = reader
        .join::<RunMetrics>("_metrics/main", counters("_metrics/main", 0, 0, 0))
        .unwrap();

    let mut src = ActorStats {
        ticks: 100,
        deadline_misses: 2,
        ..Default::default()
    };
    for v in 1..=100u64 {
        src.tick_ns.record(v * 1000).unwrap(); // 1..100 us
        src.start_jitter_ns.record(v * 10).unwrap();
    }
    let idle = ActorStats::default();
    // demo/a: one publisher port and one subscriber port in this thread (summed).
    let ports = vec![
        counters("demo/a", 100, 0, 0),
        counters("demo/a", 0, 97, 3),
        counters("demo/b", 5, 0, 0),
    ];
    let actors = || [("src", &src, 0), ("idle", &idle, 1)].into_iter();

    // Baseline: what a bare publish of the same type costs on this bus (nothing with the
    // vendored iceoryx2; tests/bus_alloc.rs pins that); the snapshot must add nothing.
    let mut plain = bus
        .publisher::<RunMetrics>(
            "plain",
            &Default::default(),
            clock.clone(),
            counters("plain", 0, 0, 0),
        )
        .unwrap();
    let _plain_sub = reader
        .join::<RunMetrics>("plain", counters("plain", 0, 0, 0))
        .unwrap();
    plain.publish_with(|_| {}).unwrap();
    let region = Region::new(&INSTRUMENTED_SYSTEM);
    for _ in 0..5 {
        plain.publish_with(|_| {}).unwrap();
    }
    let baseline = region.change().allocations;
    assert_eq!(baseline, 0, "{baseline} allocations for 5 bare publishes");
    live.maybe_publish(t0, actors(), &ports); // first snapshot: warms up the port
    let mut allocations = 0;
    for k in 1..=5u64 {
        clock.set(k * 20_000_000);
        let region = Region::new(&INSTRUMENTED_SYSTEM);
        live.maybe_publish(t0 + k * METRICS_PERIOD_NS - 1, actors(), &ports); // not yet due
        live.maybe_publish(t0 + k * METRICS_PERIOD_NS, actors(), &ports);
        allocations += region.change().allocations;
    }
    assert_eq!(
        allocations, baseline,
        "the snapshot itself must allocate nothing"
    );

    let mut got = Vec::new();
    sub.drain(|m| got.push(*m)).unwrap();
    let m = *got.last().expect("the newest snapshot arrived");
    assert_eq!(m.header.stamp_ns, 5 * 20_000_000); // the run's clock
    assert_eq!(m.uptime_ns, 5 * METRICS_PERIOD_NS);
    assert_eq!(name_of(&m.process), "main");
    assert_eq!((m.actor_count, m.topic_count), (2, 2));
    let a = &m.actors[0];
    assert_eq!(
        (name_of(&a.name), a.ticks, a.deadline_misses),
        ("src", 100, 2)
    );
    // hdrhistogram at 3 significant digits: p50 of 1..100 us is 50 us, p99 is 99 us.
    assert_eq!((a.tick_p50_ns / 1000, a.tick_p99_ns / 1000), (50, 99));
    assert_eq!((a.jitter_p50_ns, a.jitter_p99_ns), (500, 990));
    assert_eq!(
        (name_of(&m.actors[1].name), m.actors[1].tick_p99_ns),
        ("idle", 0)
    );
    assert_eq!((a.restarts, m.actors[1].restarts), (0, 1));
    let t = &m.topics[0];
    assert_eq!(
        (name_of(&t.name), t.published, t.received, t.lost),
        ("demo/a", 100, 97, 3)
    );
    assert_eq!(
        (name_of(&m.topics[1].name), m.topics[1].published),
        ("demo/b", 5)
    );
}
