//! Ground-plane poses and angles (m, rad), the shared vocabulary of the world.

use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// Wraps an angle to (-pi, pi], rad. An angle already in range comes back bit-exact
/// (`%` is exact, and the shifts by 2pi are exact where they apply); NaN stays NaN.
pub fn wrap_angle(a: f64) -> f64 {
    let a = a % TAU; // (-2pi, 2pi), sign of `a`
    if a > PI {
        a - TAU
    } else if a <= -PI {
        a + TAU
    } else {
        a
    }
}

/// A pose on the ground plane: position `x`, `y` in m and heading `theta` in rad about
/// +z from the frame's +x (counter-clockwise positive): a robot or a human in the world,
/// a foot's ankle frame projected on the sole plane, a walk frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// Position along the frame's x, m.
    pub x: f64,
    /// Position along the frame's y, m.
    pub y: f64,
    /// Heading, rad in (-pi, pi].
    pub theta: f64,
}

impl Pose2 {
    /// A pose; `theta` is wrapped to (-pi, pi] (an in-range `theta` is kept bit-exact).
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self {
            x,
            y,
            theta: wrap_angle(theta),
        }
    }

    /// A pose taken as given, `theta` not wrapped (for constants; an in-range `theta`
    /// gives the same pose as [`Pose2::new`]).
    pub const fn from_parts(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// `self ⊕ delta`: applies a displacement expressed in this pose's own frame.
    pub fn compose(&self, delta: &Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            self.x + c * delta.x - s * delta.y,
            self.y + s * delta.x + c * delta.y,
            self.theta + delta.theta,
        )
    }

    /// `self⁻¹ ⊕ other`: `other` expressed in this pose's frame (the relative motion
    /// from `self` to `other`).
    pub fn between(&self, other: &Pose2) -> Pose2 {
        let [x, y] = self.to_local([other.x, other.y]);
        Pose2::new(x, y, other.theta - self.theta)
    }

    /// The inverse transform: `self ⊕ self.inverse()` is the identity.
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            -(c * self.x + s * self.y),
            s * self.x - c * self.y,
            -self.theta,
        )
    }

    /// Moves this pose a fraction `k` in [0, 1] of the way toward `target` (position
    /// linearly, heading along the shorter arc).
    pub fn blend_toward(&self, target: &Pose2, k: f64) -> Pose2 {
        Pose2::new(
            self.x + k * (target.x - self.x),
            self.y + k * (target.y - self.y),
            self.theta + k * wrap_angle(target.theta - self.theta),
        )
    }

    /// A point of the parent frame expressed in this pose's frame, m.
    pub fn to_local(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        let (dx, dy) = (p[0] - self.x, p[1] - self.y);
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// A point of this pose's frame expressed in the parent frame, m.
    pub fn to_parent(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1]]
    }

    /// Ground distance (m) and bearing (rad, 0 ahead, + left, in (-pi, pi]) of a
    /// parent-frame point as seen from this pose.
    pub fn range_bearing(&self, p: [f64; 2]) -> (f64, f64) {
        let [lx, ly] = self.to_local(p);
        (lx.hypot(ly), ly.atan2(lx))
    }

    /// The position as a point, m.
    pub fn position(&self) -> [f64; 2] {
        [self.x, self.y]
    }
}

/// Euclidean distance between two ground points, m.
pub fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Shortest distance (m) from point `p` to the segment `a`-`b`.
pub fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = ux * ux + uy * uy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * ux + (p[1] - a[1]) * uy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    distance(p, [a[0] + t * ux, a[1] + t * uy])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_maps_into_half_open_interval() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(TAU + 0.25) - 0.25).abs() < 1e-12);
        assert!((wrap_angle(-TAU - 0.25) + 0.25).abs() < 1e-12);
        // Large multiples: within the rounding of the multiple itself.
        assert!((wrap_angle(1000.0 * TAU + 1.0) - 1.0).abs() < 1e-9);
        assert!((wrap_angle(-1000.0 * TAU - 1.0) + 1.0).abs() < 1e-9);
        for k in -50..=50 {
            let w = wrap_angle(k as f64 * 0.77 * TAU);
            assert!(w > -PI && w <= PI, "{k}: {w}");
        }
    }

    #[test]
    fn wrap_angle_keeps_in_range_angles_bit_exact() {
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(wrap_angle(-0.0).to_bits(), (-0.0f64).to_bits());
        // Negative in-range angles too (a wrap through [0, 2pi) would round them).
        for a in [-0.5, -1e-300, -PI + 1e-15, -2.0, 1.0, PI - 1e-5] {
            assert_eq!(wrap_angle(a).to_bits(), a.to_bits(), "{a}");
        }
    }

    #[test]
    fn wrap_angle_keeps_nan() {
        assert!(wrap_angle(f64::NAN).is_nan());
        assert!(wrap_angle(f64::INFINITY).is_nan());
    }

    #[test]
    fn wrap_angle_is_identity_across_the_range() {
        let n = 100_000;
        for i in 0..=n {
            let a = -PI + TAU * i as f64 / n as f64;
            let want = if a <= -PI { PI } else { a.min(PI) };
            if a <= PI {
                assert_eq!(wrap_angle(a).to_bits(), want.to_bits(), "{a}");
            }
        }
        // The neighbours of the seam.
        let above = f64::from_bits((-PI).to_bits() - 1); // -pi + ulp
        assert_eq!(wrap_angle(above), above);
        let below = f64::from_bits(PI.to_bits() - 1);
        assert_eq!(wrap_angle(below), below);
        let past = f64::from_bits(PI.to_bits() + 1);
        assert!(wrap_angle(past) < 0.0 && wrap_angle(past) > -PI);
    }

    #[test]
    fn compose_then_between_round_trips() {
        let a = Pose2::new(1.0, -2.0, 0.7);
        let d = Pose2::new(0.3, 0.4, -1.2);
        let b = a.compose(&d);
        let back = a.between(&b);
        assert!((back.x - d.x).abs() < 1e-12);
        assert!((back.y - d.y).abs() < 1e-12);
        assert!((back.theta - d.theta).abs() < 1e-12);
    }

    #[test]
    fn inverse_and_blend() {
        let a = Pose2::new(1.0, -2.0, 0.7);
        let i = a.compose(&a.inverse());
        assert!(i.x.abs() < 1e-12 && i.y.abs() < 1e-12 && i.theta.abs() < 1e-12);
        // Blending across the +-pi seam goes the short way.
        let b = Pose2::new(0.0, 0.0, 3.0).blend_toward(&Pose2::new(2.0, 0.0, -3.0), 0.5);
        assert!((b.x - 1.0).abs() < 1e-12 && (b.theta.abs() - PI).abs() < 1e-12);
    }

    #[test]
    fn range_bearing_hand_computed() {
        // Robot at (1, 1) facing +y; point (0, 1) lies 1 m to its left.
        let p = Pose2::new(1.0, 1.0, PI / 2.0);
        let (r, b) = p.range_bearing([0.0, 1.0]);
        assert!((r - 1.0).abs() < 1e-12);
        assert!((b - PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn segment_distance_hand_computed() {
        assert!((point_segment_distance([0.0, 1.0], [-1.0, 0.0], [1.0, 0.0]) - 1.0).abs() < 1e-12);
        assert!((point_segment_distance([3.0, 4.0], [0.0, 0.0], [0.0, 0.0]) - 5.0).abs() < 1e-12);
        assert!(
            (point_segment_distance([2.0, 1.0], [-1.0, 0.0], [1.0, 0.0]) - 2f64.sqrt()).abs()
                < 1e-12
        );
    }
}
