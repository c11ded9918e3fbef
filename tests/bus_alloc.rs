//! The bus allocates nothing per message once its ports are connected: 10,000 publishes
//! and drains through Ambit's ports (both overflow policies) and through raw iceoryx2,
//! counted by an instrumented global allocator. Stock iceoryx2 0.10.0 allocates once
//! per loan (an `Rc` per sample); the vendored patch keeps a typed loan's state inline,
//! and this test is what notices a dependency bump that brings the allocation back.

use std::cell::Cell;
use std::rc::Rc;

use ambit_runtime::metrics::TopicCounters;
use ambit_runtime::{Bus, Overflow, TopicLimits};
use ambit_schemas::{Blob, Blob64};
use iceoryx2::prelude::*;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// The allocator's counts are process-wide: tests run one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Messages counted after the warm-up.
const MESSAGES: u64 = 10_000;
/// Messages before counting: connections between ports are set up lazily, and that
/// allocates.
const WARM_UP: u64 = 100;

fn counters(topic: &str) -> Rc<TopicCounters> {
    Rc::new(TopicCounters {
        topic: topic.into(),
        type_name: "ambit::Blob64",
        ..Default::default()
    })
}

/// (allocations + reallocations, deallocations) over `MESSAGES` publish-and-drain
/// rounds on `topic` with `limits`, after the warm-up; and the messages received.
fn ports_round_trips(domain: &str, topic: &str, limits: &TopicLimits) -> ((usize, usize), u64) {
    let a = Bus::new(domain, "publisher").unwrap();
    let b = Bus::new(domain, "subscriber").unwrap();
    let clock = Rc::new(Cell::new(0u64));
    let mut tx = a
        .publisher::<Blob64>(topic, limits, clock.clone(), counters(topic))
        .unwrap();
    let mut rx = b.join::<Blob64>(topic, counters(topic)).unwrap();
    let mut received = 0u64;
    let mut round = |k: u64, received: &mut u64| {
        clock.set(k);
        tx.publish_with(|m| m.fill(8)[..8].copy_from_slice(&k.to_le_bytes()))
            .unwrap();
        rx.drain(|m| {
            assert_eq!(m.bytes()[..8], k.to_le_bytes());
            *received += 1;
        })
        .unwrap();
    };
    for k in 0..WARM_UP {
        round(k, &mut received);
    }
    let region = Region::new(&INSTRUMENTED_SYSTEM);
    for k in WARM_UP..WARM_UP + MESSAGES {
        round(k, &mut received);
    }
    let c = region.change();
    ((c.allocations + c.reallocations, c.deallocations), received)
}

/// Runs [`ports_round_trips`] alone and asserts no heap operation per message.
fn assert_no_heap_per_message(domain_tag: char, topic: &str, limits: &TopicLimits) {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let domain = format!("busalloc{}{domain_tag}", std::process::id());
    let (allocs, received) = ports_round_trips(&domain, topic, limits);
    assert_eq!(received, WARM_UP + MESSAGES);
    assert_eq!(
        allocs,
        (0, 0),
        "(allocations, frees) over {MESSAGES} messages"
    );
}

#[test]
fn ambit_ports_allocate_nothing_per_message_dropping_oldest() {
    assert_no_heap_per_message('d', "drop", &TopicLimits::default());
}

#[test]
fn ambit_ports_allocate_nothing_per_message_blocking() {
    let limits = TopicLimits {
        buffer: 16,
        overflow: Overflow::Block,
        ..TopicLimits::default()
    };
    assert_no_heap_per_message('b', "block", &limits);
}

#[test]
fn raw_iceoryx2_loan_send_receive_allocates_nothing() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let domain = format!("busalloc{}r", std::process::id());
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let service =
        ambit_runtime::bus::open_service::<Blob64>(&node, &domain, "raw", &TopicLimits::default())
            .unwrap();
    let publisher = service
        .publisher_builder()
        .max_loaned_samples(2)
        .create()
        .unwrap();
    let subscriber = service.subscriber_builder().create().unwrap();
    let mut received = 0u64;
    let mut round = |k: u64| {
        let sample = publisher.loan_uninit().unwrap();
        let mut sample = sample.write_payload(Blob64::default());
        sample.payload_mut().fill(8)[..8].copy_from_slice(&k.to_le_bytes());
        sample.send().unwrap();
        while let Some(s) = subscriber.receive().unwrap() {
            assert_eq!(s.payload().bytes()[..8], k.to_le_bytes());
            received += 1;
        }
    };
    for k in 0..WARM_UP {
        round(k);
    }
    let region = Region::new(&INSTRUMENTED_SYSTEM);
    for k in WARM_UP..WARM_UP + MESSAGES {
        round(k);
    }
    let c = region.change();
    assert_eq!(received, WARM_UP + MESSAGES);
    assert_eq!(
        (c.allocations + c.reallocations, c.deallocations),
        (0, 0),
        "(allocations, frees) over {MESSAGES} raw loans"
    );
}
