//! `SupportPolygon`: convex hull of the soles in contact, as half-planes on the ground.
//!
//! Fixed capacity (no allocation): at most `MAX_CONTACTS` soles of 4 corners each.

use nalgebra::{Isometry3, Point3, Vector2};

/// Most soles in contact at once.
pub const MAX_CONTACTS: usize = 2;
/// Most hull vertices (4 corners per sole).
pub const MAX_VERTICES: usize = 4 * MAX_CONTACTS;

/// A rectangular sole in its sole frame (x forward, y left), m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoleRect {
    /// Rear edge x, m.
    pub x_min: f64,
    /// Toe edge x, m.
    pub x_max: f64,
    /// Right edge y, m.
    pub y_min: f64,
    /// Left edge y, m.
    pub y_max: f64,
}

impl SoleRect {
    /// NAO's left sole (x in [-0.047, 0.11], y in [-0.038, 0.050]).
    pub const NAO_LEFT: SoleRect = SoleRect {
        x_min: -0.047,
        x_max: 0.11,
        y_min: -0.038,
        y_max: 0.050,
    };
    /// NAO's right sole: the left one mirrored in y.
    pub const NAO_RIGHT: SoleRect = SoleRect {
        x_min: -0.047,
        x_max: 0.11,
        y_min: -0.050,
        y_max: 0.038,
    };

    fn corners(&self) -> [Point3<f64>; 4] {
        [
            Point3::new(self.x_min, self.y_min, 0.0),
            Point3::new(self.x_max, self.y_min, 0.0),
            Point3::new(self.x_max, self.y_max, 0.0),
            Point3::new(self.x_min, self.y_max, 0.0),
        ]
    }
}

/// Convex polygon on the ground plane (world x, y), counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupportPolygon {
    vertices: [Vector2<f64>; MAX_VERTICES],
    len: usize,
}

impl SupportPolygon {
    /// Hull of the given soles at their world poses (projected on the ground plane).
    pub fn from_soles(soles: &[(Isometry3<f64>, SoleRect)]) -> Self {
        let mut pts = [Vector2::zeros(); MAX_VERTICES];
        let mut n = 0;
        for (pose, rect) in soles.iter().take(MAX_CONTACTS) {
            for c in rect.corners() {
                let w = pose * c;
                pts[n] = Vector2::new(w.x, w.y);
                n += 1;
            }
        }
        Self::hull(&mut pts[..n])
    }

    /// Andrew's monotone chain; drops collinear points.
    fn hull(pts: &mut [Vector2<f64>]) -> Self {
        pts.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        let cross = |o: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>| (a - o).perp(&(b - o));
        let mut h = [Vector2::zeros(); 2 * MAX_VERTICES + 1];
        let mut k = 0;
        for &p in pts.iter() {
            while k >= 2 && cross(h[k - 2], h[k - 1], p) <= 1e-12 {
                k -= 1;
            }
            h[k] = p;
            k += 1;
        }
        let lower = k + 1;
        for &p in pts.iter().rev().skip(1) {
            while k >= lower && cross(h[k - 2], h[k - 1], p) <= 1e-12 {
                k -= 1;
            }
            h[k] = p;
            k += 1;
        }
        let len = k.saturating_sub(1).min(MAX_VERTICES);
        let mut vertices = [Vector2::zeros(); MAX_VERTICES];
        vertices[..len].copy_from_slice(&h[..len]);
        Self { vertices, len }
    }

    /// Counter-clockwise vertices, m.
    pub fn vertices(&self) -> &[Vector2<f64>] {
        &self.vertices[..self.len]
    }

    /// Number of edges (= vertices).
    pub fn edge_count(&self) -> usize {
        self.len
    }

    /// Edge `i` as a half-plane `n . p <= d`, with `n` the unit outward normal.
    pub fn edge(&self, i: usize) -> (Vector2<f64>, f64) {
        let a = self.vertices[i];
        let b = self.vertices[(i + 1) % self.len];
        let t = (b - a).normalize();
        let n = Vector2::new(t.y, -t.x);
        (n, n.dot(&a))
    }

    /// Signed distance of `p` to the boundary: positive inside, m.
    pub fn margin(&self, p: Vector2<f64>) -> f64 {
        (0..self.len)
            .map(|i| {
                let (n, d) = self.edge(i);
                d - n.dot(&p)
            })
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Translation3;

    #[test]
    fn two_parallel_feet_make_a_rectangle() {
        let l = Isometry3::from_parts(Translation3::new(0.0, 0.05, 0.0), Default::default());
        let r = Isometry3::from_parts(Translation3::new(0.0, -0.05, 0.0), Default::default());
        let p = SupportPolygon::from_soles(&[(l, SoleRect::NAO_LEFT), (r, SoleRect::NAO_RIGHT)]);
        assert_eq!(p.edge_count(), 4);
        // x in [-0.047, 0.11], y in [-0.1, 0.1]: the centre's margin is min(0.0785, 0.1)
        assert!((p.margin(Vector2::new(0.0315, 0.0)) - 0.0785).abs() < 1e-12);
        assert!((p.margin(Vector2::new(0.0, 0.09)) - 0.01).abs() < 1e-12);
        assert!(p.margin(Vector2::new(0.2, 0.0)) < 0.0);
    }
}
