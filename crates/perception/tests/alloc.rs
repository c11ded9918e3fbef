//! Parsing a valid Kinect JSON frame allocates nothing (the ingress's per-frame hot
//! path): counted by stats_alloc's instrumented system allocator. `harness = false`
//! (root Cargo.toml): libtest's own threads allocate now and then. Unknown keys with
//! scalar values are skipped for free; a nested unknown value (an object or array)
//! costs serde_json one allocation for its skip stack.

use ambit_geom::glam::Vec3;
use ambit_perception::body_frame::BodyFrame;
use ambit_perception::joint_type::TrackingState;
use ambit_perception::kinect_json::{parse_kinect_frame, write_kinect_frame};
use stats_alloc::{INSTRUMENTED_SYSTEM, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn allocations() -> usize {
    let s = GLOBAL.stats();
    s.allocations + s.reallocations
}

fn main() {
    let mut s = BodyFrame {
        body_count: 2,
        stamp_ns: 123_456_789,
        ..Default::default()
    };
    for (b, body) in s.bodies[..2].iter_mut().enumerate() {
        body.tracked = true;
        body.tracking_id = 72_057_594_037_927_936 + b as u64;
        for (j, joint) in body.joints.iter_mut().enumerate() {
            joint.position = Vec3::new(0.01 * j as f32 - 0.1, 0.05 * j as f32 - 0.6, 2.5);
            joint.tracking = TrackingState::Inferred;
        }
    }
    let mut text = String::new();
    write_kinect_frame(&s, &mut text);
    // A decimal-string id (what JavaScript producers send) and keys to ignore.
    let text = text.replacen(
        "\"trackingId\":72057594037927936",
        "\"trackingId\":\"72057594037927936\",\"extra\":\"x\"",
        1,
    );
    let mut out = Box::<BodyFrame>::default();
    parse_kinect_frame(&text, &mut out).unwrap(); // warm-up
    let before = allocations();
    for _ in 0..100 {
        let info = parse_kinect_frame(&text, &mut out).unwrap();
        assert_eq!(info.stamp_ns, Some(123_456_789));
    }
    let n = allocations() - before;
    assert_eq!(n, 0, "{n} allocations in 100 parses");
    // Stamps are the caller's.
    out.stamp_ns = s.stamp_ns;
    assert!(*out == s, "the frame is not parsed back to the one written");
}
