//! `WalkOdometry`: the walk's leg odometry, the walk frame midway between the feet, in
//! an odometry frame that carries on without a jump when the engine is reset (the robot
//! put down at a new start stands in a fresh engine frame).

use ambit_geom::{Pose2, wrap_angle};

/// One odometry sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometrySample {
    /// Walk frame in the odometry frame (m, rad).
    pub pose: Pose2,
    /// CoM velocity in the walk frame `[forward, left]`, m/s.
    pub velocity: [f64; 2],
    /// Heading rate since the previous sample, rad/s (0 on the first).
    pub yaw_rate: f64,
}

/// Leg odometry across engine resets: odometry pose = `correction ⊕ engine walk frame`,
/// the correction changed on a reset so that the pose never jumps.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WalkOdometry {
    correction: Pose2,
    last: Option<Pose2>,
}

impl WalkOdometry {
    /// Odometry frame = engine frame, no sample yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The engine was reset and its walk frame is now `walk_frame` (engine frame, m,
    /// rad): the odometry carries on from its last pose (the origin before any sample).
    pub fn rebase(&mut self, walk_frame: &Pose2) {
        let before = self.last.unwrap_or_default();
        self.correction = before.compose(&walk_frame.between(&Pose2::default()));
    }

    /// This tick's sample from the engine's walk frame `walk_frame` (engine frame, m,
    /// rad), its CoM velocity `com_velocity` (engine frame, m/s) and the period `dt_s`
    /// (s, > 0).
    pub fn update(
        &mut self,
        walk_frame: &Pose2,
        com_velocity: [f64; 3],
        dt_s: f64,
    ) -> OdometrySample {
        let pose = self.correction.compose(walk_frame);
        let yaw_rate = self
            .last
            .map_or(0.0, |p| wrap_angle(pose.theta - p.theta) / dt_s);
        self.last = Some(pose);
        // The CoM velocity in the engine frame, into the walk (torso) frame.
        let (s, c) = walk_frame.theta.sin_cos();
        let velocity = [
            c * com_velocity[0] + s * com_velocity[1],
            -s * com_velocity[0] + c * com_velocity[1],
        ];
        OdometrySample {
            pose,
            velocity,
            yaw_rate,
        }
    }

    /// The last sample's pose, if any.
    pub fn last_pose(&self) -> Option<Pose2> {
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn close(a: &Pose2, b: &Pose2) -> bool {
        (a.x - b.x).abs() < 1e-12
            && (a.y - b.y).abs() < 1e-12
            && wrap_angle(a.theta - b.theta).abs() < 1e-12
    }

    #[test]
    fn without_reset_the_odometry_is_the_engine_frame() {
        let mut o = WalkOdometry::new();
        let f = Pose2::new(0.3, -0.1, 0.4);
        let s = o.update(&f, [0.0; 3], 0.02);
        assert_eq!(s.pose, f);
        assert_eq!(s.yaw_rate, 0.0);
        let g = Pose2::new(0.31, -0.1, 0.42);
        let s = o.update(&g, [0.0; 3], 0.02);
        assert_eq!(s.pose, g);
        assert!((s.yaw_rate - 1.0).abs() < 1e-9);
    }

    #[test]
    fn a_reset_does_not_move_the_odometry() {
        let mut o = WalkOdometry::new();
        let before = o.update(&Pose2::new(1.0, 2.0, 0.5), [0.0; 3], 0.02).pose;
        // The engine restarts at its origin turned by 90 degrees.
        let fresh = Pose2::new(0.0, 0.0, FRAC_PI_2);
        o.rebase(&fresh);
        let s = o.update(&fresh, [0.0; 3], 0.02);
        assert!(close(&s.pose, &before), "{:?} vs {before:?}", s.pose);
        assert!(s.yaw_rate.abs() < 1e-9);
        // A step forward in the new engine frame is a step along the old heading.
        let s = o.update(&fresh.compose(&Pose2::new(0.1, 0.0, 0.0)), [0.0; 3], 0.02);
        let want = before.compose(&Pose2::new(0.1, 0.0, 0.0));
        assert!(close(&s.pose, &want), "{:?} vs {want:?}", s.pose);
    }

    #[test]
    fn a_reset_before_any_sample_starts_at_the_origin() {
        let mut o = WalkOdometry::new();
        let fresh = Pose2::new(0.5, 0.0, 1.0);
        o.rebase(&fresh);
        assert!(close(
            &o.update(&fresh, [0.0; 3], 0.02).pose,
            &Pose2::default()
        ));
    }

    #[test]
    fn yaw_rate_wraps_across_the_seam_and_velocity_turns_into_the_walk_frame() {
        let mut o = WalkOdometry::new();
        o.update(&Pose2::new(0.0, 0.0, PI - 0.01), [0.0; 3], 0.02);
        let s = o.update(&Pose2::new(0.0, 0.0, -PI + 0.01), [0.0, 0.2, 0.0], 0.02);
        assert!((s.yaw_rate - 1.0).abs() < 1e-9, "{}", s.yaw_rate);
        // Heading about -pi: +y of the engine frame is to the walk frame's right.
        assert!((s.velocity[0] + 0.2 * 0.01f64.sin()).abs() < 1e-12);
        assert!((s.velocity[1] + 0.2 * 0.01f64.cos()).abs() < 1e-12);
    }
}
