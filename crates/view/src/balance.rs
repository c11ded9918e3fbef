//! The walk's balance in the view: the support polygon of the feet in contact, the CoM
//! and the ZMP, from the balancer's target (`ambit::BalanceTarget`, odom frame: the
//! walk's CoM and its feet with their contacts), drawn in the `odom` frame; `map ->
//! odom` comes from the robot's true map pose and its leg odometry.
//!
//! The ZMP is the cart-table model's (the model the LIPM walk plans with): `p = c -
//! (c_z / g) c̈` on the ground, `c̈` the second difference of three consecutive CoM
//! samples (header sequence numbers one apart, so a skipped sample never makes a
//! spurious acceleration).

use ambit_balance::support::{SoleRect, SupportPolygon};
use ambit_schemas::{BalanceTarget, FootState, Odometry, Pose};
use foxglove::messages::{
    Color, FrameTransform, Point3, SceneEntity, SceneUpdate, SpherePrimitive, Vector3,
    line_primitive,
};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use crate::scene::{MAP_FRAME, line, pose, timestamp, transform};

/// The odometry frame's id in the view (the walk's leg odometry: x, y, yaw).
pub const ODOM_FRAME: &str = "odom";
/// The entity id of the balance drawing.
pub const BALANCE_ID: &str = "balance";
/// Gravity, m/s².
pub const G: f64 = 9.81;

/// A NAO sole about its centre (a foot's `position` in a balance target is the sole
/// centre), m.
pub fn centred(r: SoleRect) -> SoleRect {
    let (hx, hy) = (0.5 * (r.x_max - r.x_min), 0.5 * (r.y_max - r.y_min));
    SoleRect {
        x_min: -hx,
        x_max: hx,
        y_min: -hy,
        y_max: hy,
    }
}

fn iso(f: &FootState) -> Option<Isometry3<f64>> {
    let (p, q) = (f.position, f.orientation);
    let q = Quaternion::new(q.w, q.x, q.y, q.z);
    (q.norm() > 0.5 && [p.x, p.y, p.z].iter().all(|v| v.is_finite())).then(|| {
        Isometry3::from_parts(
            Translation3::new(p.x, p.y, p.z),
            UnitQuaternion::from_quaternion(q),
        )
    })
}

/// The support polygon of the feet in contact of `t` (odom frame, ground plane).
pub fn support_polygon(t: &BalanceTarget) -> SupportPolygon {
    let mut soles = Vec::with_capacity(2);
    for (f, rect) in [
        (&t.left_foot, SoleRect::NAO_LEFT),
        (&t.right_foot, SoleRect::NAO_RIGHT),
    ] {
        if f.in_contact()
            && let Some(i) = iso(f)
        {
            soles.push((i, centred(rect)));
        }
    }
    SupportPolygon::from_soles(&soles)
}

/// The cart-table ZMP from the last three CoM samples.
#[derive(Debug, Default, Clone)]
pub struct Zmp {
    /// `(seq, stamp ns, CoM m)`, oldest first.
    last: Vec<(u64, u64, [f64; 3])>,
    /// The newest ZMP on the ground `(x, y)`, m (odom frame).
    pub zmp: Option<[f64; 2]>,
}

impl Zmp {
    /// Takes one CoM sample (every sample of the topic, in order).
    pub fn push(&mut self, seq: u64, stamp_ns: u64, com: [f64; 3]) {
        if self.last.last().is_some_and(|&(s, _, _)| s + 1 != seq) {
            self.last.clear();
        }
        if self.last.len() == 3 {
            self.last.remove(0);
        }
        self.last.push((seq, stamp_ns, com));
        if let [(_, t0, c0), (_, t1, c1), (_, t2, c2)] = self.last[..] {
            let (d1, d2) = (
                (t1.saturating_sub(t0)) as f64 * 1e-9,
                (t2.saturating_sub(t1)) as f64 * 1e-9,
            );
            if d1 <= 0.0 || d2 <= 0.0 {
                return;
            }
            let acc = |k: usize| 2.0 * ((c2[k] - c1[k]) / d2 - (c1[k] - c0[k]) / d1) / (d1 + d2);
            let h = c2[2] / G;
            self.zmp = Some([c2[0] - h * acc(0), c2[1] - h * acc(1)]);
        }
    }

    /// Forgets the history (a new episode: the walk starts again).
    pub fn restart(&mut self) {
        self.last.clear();
        self.zmp = None;
    }
}

fn color(r: f64, g: f64, b: f64) -> Color {
    Color { r, g, b, a: 1.0 }
}

fn sphere(p: [f64; 3], d: f64, c: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: Some(pose(p, [0.0, 0.0, 0.0, 1.0])),
        size: Some(Vector3 { x: d, y: d, z: d }),
        color: Some(c),
    }
}

/// The balance drawing in `odom`: the support polygon (a closed yellow line on the
/// ground), the CoM (red), its ground projection (dark red) and the ZMP (orange).
pub fn balance_scene(t: &BalanceTarget, zmp: Option<[f64; 2]>) -> SceneUpdate {
    let poly = support_polygon(t);
    let mut pts: Vec<Point3> = poly
        .vertices()
        .iter()
        .map(|v| Point3 {
            x: v.x,
            y: v.y,
            z: 0.002,
        })
        .collect();
    if let Some(&first) = pts.first() {
        pts.push(first);
    }
    let c = t.com;
    let mut spheres = vec![
        sphere([c.x, c.y, c.z], 0.03, color(1.0, 0.1, 0.1)),
        sphere([c.x, c.y, 0.0], 0.02, color(0.5, 0.0, 0.0)),
    ];
    spheres.extend(zmp.map(|z| sphere([z[0], z[1], 0.0], 0.025, color(1.0, 0.55, 0.0))));
    let mut metadata = vec![foxglove::messages::KeyValuePair {
        key: "com_margin_m".into(),
        value: format!("{:.4}", poly.margin(nalgebra::Vector2::new(c.x, c.y))),
    }];
    if let Some(z) = zmp {
        metadata.push(foxglove::messages::KeyValuePair {
            key: "zmp_margin_m".into(),
            value: format!("{:.4}", poly.margin(nalgebra::Vector2::new(z[0], z[1]))),
        });
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(timestamp(t.header.stamp_ns)),
            frame_id: ODOM_FRAME.to_string(),
            id: BALANCE_ID.into(),
            lines: vec![line(
                line_primitive::Type::LineStrip,
                0.01,
                color(1.0, 0.85, 0.0),
                pts,
            )],
            spheres,
            metadata,
            ..Default::default()
        }],
    }
}

/// `map -> odom`: the robot's true map pose composed with the inverse of its odometry
/// pose (ground plane: x, y, yaw), at the truth's stamp.
pub fn map_from_odom(truth: &Pose, odom: &Odometry) -> FrameTransform {
    let (mt, mo) = (truth.orientation.yaw(), odom.orientation.yaw());
    let yaw = mt - mo;
    let (s, c) = yaw.sin_cos();
    let (ox, oy) = (odom.position.x, odom.position.y);
    // map_from_odom = map_from_robot * robot_from_odom: t = p_map - R(yaw) p_odom.
    let x = truth.position.x - (c * ox - s * oy);
    let y = truth.position.y - (s * ox + c * oy);
    transform(
        MAP_FRAME,
        ODOM_FRAME,
        truth.header.stamp_ns,
        [x, y, 0.0],
        crate::scene::yaw_quat(yaw),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use ambit_schemas::{Quat, Vec3};

    fn feet(lc: u32, rc: u32) -> BalanceTarget {
        let mut t = BalanceTarget::default();
        t.left_foot.position = Vec3::new(0.0, 0.05, 0.0);
        t.left_foot.orientation = Quat::from_yaw(0.0);
        t.left_foot.contact = lc;
        t.right_foot.position = Vec3::new(0.0, -0.05, 0.0);
        t.right_foot.orientation = Quat::from_yaw(0.0);
        t.right_foot.contact = rc;
        t.com = Vec3::new(0.0, 0.0, 0.26);
        t
    }

    #[test]
    fn the_polygon_holds_the_feet_in_contact() {
        // Double support: both soles, 0.157 m long, 0.1 + 0.088 m wide together.
        let p = support_polygon(&feet(1, 1));
        let xs: Vec<f64> = p.vertices().iter().map(|v| v.x).collect();
        let ys: Vec<f64> = p.vertices().iter().map(|v| v.y).collect();
        let span = |v: &[f64]| {
            v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
        };
        assert!((span(&xs) - 0.157).abs() < 1e-9, "{xs:?}");
        assert!((span(&ys) - 0.188).abs() < 1e-9, "{ys:?}");
        // Left support only: the CoM between the feet is outside it.
        let left = support_polygon(&feet(1, 0));
        assert!(left.margin(nalgebra::Vector2::new(0.0, 0.0)) < 0.0);
        assert!(left.margin(nalgebra::Vector2::new(0.0, 0.05)) > 0.0);
        let s = balance_scene(&feet(1, 1), Some([0.0, 0.0]));
        let e = &s.entities[0];
        assert_eq!(e.frame_id, ODOM_FRAME);
        assert_eq!(e.lines[0].points.len(), 5); // a closed rectangle
        assert_eq!(e.spheres.len(), 3);
    }

    #[test]
    fn the_zmp_is_the_cart_tables() {
        // CoM at 0.26 m accelerating at 1 m/s² along x: the ZMP trails by 0.26/9.81 m.
        let mut z = Zmp::default();
        let dt = 0.02;
        for k in 0..3u64 {
            let t = k as f64 * dt;
            z.push(k + 1, k * 20_000_000, [0.5 * t * t, 0.0, 0.26]);
        }
        let p = z.zmp.unwrap();
        let c = 0.5 * (2.0 * dt) * (2.0 * dt);
        assert!((p[0] - (c - 0.26 / G)).abs() < 1e-9, "{p:?}");
        assert!(p[1].abs() < 1e-12);
        // A skipped sample starts the history again.
        z.push(5, 80_000_000, [1.0, 0.0, 0.26]);
        z.push(6, 100_000_000, [1.0, 0.0, 0.26]);
        assert_eq!(z.last.len(), 2);
    }

    #[test]
    fn map_from_odom_maps_the_odometry_pose_onto_the_truth() {
        let truth = Pose {
            position: Vec3::new(1.0, 2.0, 0.0),
            orientation: Quat::from_yaw(0.7),
            ..Default::default()
        };
        let odom = Odometry {
            position: Vec3::new(0.3, -0.4, 0.0),
            orientation: Quat::from_yaw(0.2),
            ..Default::default()
        };
        let t = map_from_odom(&truth, &odom);
        let (v, q) = (t.translation.unwrap(), t.rotation.unwrap());
        let q = UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z));
        let p = q * nalgebra::Vector3::new(0.3, -0.4, 0.0) + nalgebra::Vector3::new(v.x, v.y, v.z);
        assert!(
            (p.x - 1.0).abs() < 1e-12 && (p.y - 2.0).abs() < 1e-12,
            "{p}"
        );
        assert!((q.euler_angles().2 - 0.5).abs() < 1e-12);
    }
}
