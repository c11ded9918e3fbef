//! Properties of the come-to-me building blocks over random inputs.

use ambit_come_to_me::{GaitLimits, Pose2, WalkVelocity};
use ambit_geom::delay_line::DelayLine;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ambit_testkit::proptest_config(256))]

    #[test]
    fn compose_between_round_trip(
        x in -10.0..10.0f64, y in -10.0..10.0f64, t in -4.0..4.0f64,
        dx in -5.0..5.0f64, dy in -5.0..5.0f64, dt in -4.0..4.0f64,
    ) {
        let a = Pose2::new(x, y, t);
        let d = Pose2::new(dx, dy, dt);
        let back = a.between(&a.compose(&d));
        prop_assert!((back.x - d.x).abs() < 1e-9 && (back.y - d.y).abs() < 1e-9);
        prop_assert!(ambit_geom::wrap_angle(back.theta - d.theta).abs() < 1e-9);
        let i = a.compose(&a.inverse());
        prop_assert!(i.x.abs() < 1e-9 && i.y.abs() < 1e-9 && i.theta.abs() < 1e-9);
    }

    #[test]
    fn delay_line_releases_in_order_at_the_first_step_after_the_latency(
        gaps in prop::collection::vec(1u32..4, 1..40),
        latency_steps in 0u32..5,
    ) {
        // Pushes on a 20 ms grid every `gap` steps; queried every step.
        let dt = 0.02;
        let latency = latency_steps as f64 * dt + 0.01; // between grid points
        let mut line: DelayLine<u32, 16> = DelayLine::new(latency);
        let mut pushed = Vec::new();
        let mut k = 0u32;
        for &g in &gaps {
            k += g;
            pushed.push(k);
        }
        let mut released = Vec::new();
        let mut next = 0;
        for step in 0..=(k + latency_steps + 2) {
            let now = step as f64 * dt;
            while next < pushed.len() && pushed[next] == step {
                line.push(now, step);
                next += 1;
            }
            line.drain_ready(now, |s| released.push((s, step)));
        }
        prop_assert_eq!(released.len(), pushed.len());
        for (i, &(s, at)) in released.iter().enumerate() {
            prop_assert_eq!(s, pushed[i]);
            // First grid step >= push + latency: push + latency_steps + 1.
            prop_assert_eq!(at, s + latency_steps + 1);
        }
    }

    #[test]
    fn clamped_commands_respect_the_gait(vx in -5.0..5.0f64, vy in -5.0..5.0f64, w in -5.0..5.0f64) {
        let l = GaitLimits::default().velocity_limits();
        let c = l.clamp(WalkVelocity::new(vx, vy, w));
        prop_assert!(c.vx <= l.vx_max && c.vx >= l.vx_min);
        prop_assert!(c.vy.abs() <= l.vy_max && c.vtheta.abs() <= l.vtheta_max);
    }
}
