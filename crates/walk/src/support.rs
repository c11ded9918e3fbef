//! Planar foot poses, NAO's sole box and the support polygon (convex hull of the soles
//! in contact), with the fall predicate "ZMP outside the support polygon".

use ambit_geom::{Pose2, wrap_angle};

/// Which foot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Foot {
    /// Left foot (+y side).
    Left,
    /// Right foot (-y side).
    Right,
}

impl Foot {
    /// +1 for the left foot, -1 for the right: the side the foot is on along y.
    pub fn sign(self) -> f64 {
        match self {
            Foot::Left => 1.0,
            Foot::Right => -1.0,
        }
    }
    /// The other foot.
    pub fn other(self) -> Foot {
        match self {
            Foot::Left => Foot::Right,
            Foot::Right => Foot::Left,
        }
    }
}

/// The walk frame midway between two foot poses: the mean position (m) and the
/// heading half way from `r` to `l` along the shorter arc (rad).
pub fn feet_midpoint(l: &Pose2, r: &Pose2) -> Pose2 {
    let dth = wrap_angle(l.theta - r.theta);
    Pose2::new(
        0.5 * (l.x + r.x),
        0.5 * (l.y + r.y),
        wrap_angle(r.theta + 0.5 * dth),
    )
}

/// NAO H25 sole box of the LEFT foot in its ankle frame (m): x in [-0.047, 0.11],
/// y in [-0.038, 0.050]. The right foot mirrors y.
pub const SOLE_X: [f64; 2] = [-0.047, 0.11];
/// See [`SOLE_X`].
pub const SOLE_Y_LEFT: [f64; 2] = [-0.038, 0.050];

/// Corners of a foot's sole box in the world frame (m), counter-clockwise.
pub fn sole_corners(foot: Foot, pose: &Pose2) -> [[f64; 2]; 4] {
    let (y0, y1) = match foot {
        Foot::Left => (SOLE_Y_LEFT[0], SOLE_Y_LEFT[1]),
        Foot::Right => (-SOLE_Y_LEFT[1], -SOLE_Y_LEFT[0]),
    };
    [
        pose.to_parent([SOLE_X[0], y0]),
        pose.to_parent([SOLE_X[1], y0]),
        pose.to_parent([SOLE_X[1], y1]),
        pose.to_parent([SOLE_X[0], y1]),
    ]
}

/// Centre of a foot's sole box in the foot's ankle frame (m).
pub fn sole_centre(foot: Foot) -> [f64; 2] {
    let cx = 0.5 * (SOLE_X[0] + SOLE_X[1]);
    let cy = 0.5 * (SOLE_Y_LEFT[0] + SOLE_Y_LEFT[1]);
    [cx, foot.sign() * cy]
}

/// Convex support polygon (at most 8 vertices, counter-clockwise); fixed size, no
/// allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupportPolygon {
    vertices: [[f64; 2]; 8],
    len: usize,
}

impl SupportPolygon {
    /// Polygon of one foot in contact.
    pub fn single(foot: Foot, pose: &Pose2) -> Self {
        let mut vertices = [[0.0; 2]; 8];
        vertices[..4].copy_from_slice(&sole_corners(foot, pose));
        Self { vertices, len: 4 }
    }

    /// Convex hull of both soles (double support).
    pub fn double(left: &Pose2, right: &Pose2) -> Self {
        let mut pts = [[0.0; 2]; 8];
        pts[..4].copy_from_slice(&sole_corners(Foot::Left, left));
        pts[4..].copy_from_slice(&sole_corners(Foot::Right, right));
        Self::hull(pts)
    }

    /// Convex hull (Andrew's monotone chain) of 8 points.
    fn hull(mut pts: [[f64; 2]; 8]) -> Self {
        pts.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        let mut out = [[0.0; 2]; 17];
        let mut k = 0usize;
        for p in pts.iter() {
            while k >= 2 && cross(out[k - 2], out[k - 1], *p) <= 0.0 {
                k -= 1;
            }
            out[k] = *p;
            k += 1;
        }
        let lower = k + 1;
        for p in pts.iter().rev().skip(1) {
            while k >= lower && cross(out[k - 2], out[k - 1], *p) <= 0.0 {
                k -= 1;
            }
            out[k] = *p;
            k += 1;
        }
        let len = (k - 1).min(8);
        let mut vertices = [[0.0; 2]; 8];
        vertices[..len].copy_from_slice(&out[..len]);
        Self { vertices, len }
    }

    /// Vertices, counter-clockwise (m).
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices[..self.len]
    }

    /// Signed margin (m) of a point: the smallest distance to an edge's line, positive
    /// inside, negative outside (outside it is a lower bound on the distance).
    pub fn margin(&self, p: [f64; 2]) -> f64 {
        let v = self.vertices();
        let mut m = f64::INFINITY;
        for i in 0..v.len() {
            let a = v[i];
            let b = v[(i + 1) % v.len()];
            let ex = b[0] - a[0];
            let ey = b[1] - a[1];
            let len = (ex * ex + ey * ey).sqrt();
            if len < 1e-12 {
                continue;
            }
            // Left of a counter-clockwise edge is inside.
            let d = (ex * (p[1] - a[1]) - ey * (p[0] - a[0])) / len;
            m = m.min(d);
        }
        m
    }

    /// Whether a point is inside or on the boundary.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        self.margin(p) >= -1e-12
    }
}

/// The fall predicate: the ZMP (m) lies outside the support polygon.
pub fn zmp_outside(zmp: [f64; 2], polygon: &SupportPolygon) -> bool {
    !polygon.contains(zmp)
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_foot_margin_is_distance_to_nearest_edge() {
        let p = SupportPolygon::single(Foot::Left, &Pose2::default());
        // Ankle origin: nearest edge is the inner one at y = -0.038.
        assert!((p.margin([0.0, 0.0]) - 0.038).abs() < 1e-12);
        assert!(zmp_outside([0.12, 0.0], &p));
        let r = SupportPolygon::single(Foot::Right, &Pose2::default());
        assert!((r.margin([0.0, 0.0]) - 0.038).abs() < 1e-12);
        assert!(r.contains([0.0, -0.049]) && !r.contains([0.0, 0.039]));
    }

    #[test]
    fn double_support_hull_spans_both_feet() {
        let l = Pose2::new(0.0, 0.05, 0.0);
        let r = Pose2::new(0.0, -0.05, 0.0);
        let p = SupportPolygon::double(&l, &r);
        assert_eq!(p.vertices().len(), 4);
        // Hull is x in [-0.047, 0.11], y in [-0.1, 0.1]; midpoint margin 0.047 (heel).
        assert!((p.margin([0.0, 0.0]) - 0.047).abs() < 1e-12);
        assert!(p.contains([0.1, 0.099]) && !p.contains([0.0, 0.101]));
    }

    #[test]
    fn feet_midpoint_heads_along_the_shorter_arc() {
        let l = Pose2::new(0.0, 0.05, 3.0);
        let r = Pose2::new(0.0, -0.05, -3.0);
        let m = feet_midpoint(&l, &r);
        assert!(m.x.abs() < 1e-12 && m.y.abs() < 1e-12);
        assert!((m.theta.abs() - std::f64::consts::PI).abs() < 1e-12);
    }
}
