//! SE(3) spline and the hula-hoop path: waypoints hit at their times, initial twist
//! honoured, C1 continuity, twist = derivative of the pose (finite differences), speed
//! limits respected by stretching time.

use ambit_balance::{HulaHoop, Se3Spline, SpeedLimits, right_jacobian};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

fn start() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.01, 0.05, 0.31),
        UnitQuaternion::from_euler_angles(0.02, -0.03, 0.1),
    )
}

/// Finite-difference world twist of the spline at `t`.
fn fd_twist(s: &Se3Spline, t: f64) -> Vector6<f64> {
    let h = 1e-6;
    let (a, _) = s.sample(t - h);
    let (b, _) = s.sample(t + h);
    let v = (b.translation.vector - a.translation.vector) / (2.0 * h);
    let w = (b.rotation * a.rotation.inverse()).scaled_axis() / (2.0 * h);
    Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

#[test]
fn hula_path_hits_the_hand_computed_checkpoints() {
    let text = include_str!("../fixtures/balance/hula_checkpoints.json");
    let fixture: serde_json::Value = serde_json::from_str(text).unwrap();
    let s0 = start();
    let spline = HulaHoop::default().spline(&s0).unwrap();
    assert!(
        (spline.duration() - 5.0).abs() < 1e-12,
        "no stretching at NAO speeds"
    );
    for wp in fixture["waypoints"].as_array().unwrap() {
        let t = wp["t_s"].as_f64().unwrap();
        let off: Vec<f64> = wp["offset_xyz_m"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let rv: Vec<f64> = wp["rotation_vector_rad"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let (pose, _) = spline.sample(t);
        let want_p = s0.translation.vector + Vector3::new(off[0], off[1], off[2]);
        let want_r =
            UnitQuaternion::from_scaled_axis(Vector3::new(rv[0], rv[1], rv[2])) * s0.rotation;
        assert!((pose.translation.vector - want_p).norm() < 1e-12, "t={t}");
        assert!(pose.rotation.angle_to(&want_r) < 1e-12, "t={t}");
    }
    // Starts and ends at rest.
    assert!(spline.sample(0.0).1.norm() < 1e-12);
    assert!(spline.sample(5.0).1.norm() < 1e-12);
}

#[test]
fn twist_is_the_derivative_and_continuous_at_via_points() {
    let s0 = start();
    let spline = HulaHoop::default().spline(&s0).unwrap();
    for i in 1..100 {
        let t = i as f64 * 0.0497;
        let (_, tw) = spline.sample(t);
        let fd = fd_twist(&spline, t);
        assert!((tw - fd).amax() < 1e-6, "t={t}: {tw} vs {fd}");
    }
    for t in spline.waypoint_times().collect::<Vec<_>>() {
        let (_, a) = spline.sample(t - 1e-9);
        let (_, b) = spline.sample(t + 1e-9);
        assert!((a - b).amax() < 1e-6, "velocity jump at {t}");
    }
}

#[test]
fn initial_twist_and_speed_limits() {
    let s0 = start();
    let far = Isometry3::from_parts(
        Translation3::from(s0.translation.vector + Vector3::new(0.4, 0.0, 0.0)),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 1.5) * s0.rotation,
    );
    let v0 = Vector6::new(0.05, 0.0, 0.0, 0.0, 0.0, 0.2);
    let limits = SpeedLimits {
        linear_m_s: 0.2,
        angular_rad_s: 0.5,
    };
    let spline = Se3Spline::new(s0, v0, &[(far, 0.5)], limits).unwrap();
    assert!((spline.sample(0.0).1 - v0).amax() < 1e-12, "initial twist");
    // 0.4 m at <= 0.2 m/s (cubic peak 1.5 x mean) needs >= 3 s; 1.5 rad at 0.5 rad/s too.
    assert!(
        spline.duration() >= 3.0,
        "stretched to {}",
        spline.duration()
    );
    for i in 0..=400 {
        let (_, tw) = spline.sample(spline.duration() * i as f64 / 400.0);
        assert!(tw.fixed_rows::<3>(0).norm() <= 0.2 * (1.0 + 1e-6));
        assert!(tw.fixed_rows::<3>(3).norm() <= 0.5 * (1.0 + 1e-6));
    }
    assert!(
        spline
            .sample(spline.duration())
            .0
            .rotation
            .angle_to(&far.rotation)
            < 1e-12
    );
    let too_fast = Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    assert!(Se3Spline::new(s0, too_fast, &[(far, 0.5)], limits).is_err());
    assert!(Se3Spline::new(s0, v0, &[], limits).is_err());
}

#[test]
fn right_jacobian_matches_finite_differences() {
    let r = Vector3::new(0.3, -0.2, 0.5);
    let jr = right_jacobian(&r);
    let h = 1e-7;
    for k in 0..3 {
        let mut d = Vector3::zeros();
        d[k] = h;
        let a = UnitQuaternion::from_scaled_axis(r);
        let b = UnitQuaternion::from_scaled_axis(r + d);
        let body = (a.inverse() * b).scaled_axis() / h;
        assert!((body - jr.column(k)).amax() < 1e-6);
    }
}
