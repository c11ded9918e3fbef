//! Unit tests of [`super`] (hand-computed cases).
use super::*;
use ambit_geom::glam::{DQuat, DVec3};
use core::f64::consts::FRAC_PI_2;

fn config() -> PoseFusionConfig {
    PoseFusionConfig {
        initial: [1.0, 2.0, FRAC_PI_2],
        initial_sigma: [0.1, 0.02f64.sqrt(), 0.03f64.sqrt()],
        odometry: OdometryNoise {
            trans_per_m: 0.0,
            rot_per_rad: 0.0,
            rot_per_m: 0.0,
            trans_floor: 0.0,
            rot_floor: 0.0,
        },
        camera: CameraExtrinsics {
            position: [0.0, 0.0, 1.0],
            yaw: 0.0,
            pitch: 0.0,
        },
        camera_sigma: [0.01, 0.02],
        gate: CHI2_3DOF_999,
        reinit_after: 3,
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn predict_hand_computed() {
    // Facing +y, 0.1 m forward: y grows. F = [[1,0,-0.1],[0,1,0],[0,0,1]] and
    // P = F diag(0.01, 0.02, 0.03) F^T: P00 = 0.01 + 0.01 * 0.03 = 0.0103,
    // P02 = -0.1 * 0.03 = -0.003.
    let mut f = PoseFusion::new(&config());
    f.predict(0.1, 0.0, 0.0);
    let x = f.state();
    assert!(
        close(x.x, 1.0) && close(x.y, 2.1) && close(x.z, FRAC_PI_2),
        "{x}"
    );
    let p = f.covariance();
    assert!(close(p[(0, 0)], 0.0103) && close(p[(0, 2)], -0.003) && close(p[(2, 0)], -0.003));
    assert!(close(p[(1, 1)], 0.02) && close(p[(2, 2)], 0.03) && close(p[(0, 1)], 0.0));
}

#[test]
fn predict_noise_grows_with_distance() {
    let mut c = config();
    c.odometry = OdometryNoise {
        trans_per_m: 0.1,
        rot_per_rad: 0.0,
        rot_per_m: 0.0,
        trans_floor: 0.0,
        rot_floor: 0.0,
    };
    c.initial_sigma = [0.0; 3];
    c.initial = [0.0; 3];
    let mut f = PoseFusion::new(&c);
    // 0.5 m: sigma 0.05 m per axis, variance 0.0025.
    f.predict(0.5, 0.0, 0.0);
    assert!(close(f.covariance()[(0, 0)], 0.0025) && close(f.covariance()[(1, 1)], 0.0025));
}

#[test]
fn update_hand_computed() {
    let mut c = config();
    c.initial = [0.0; 3];
    c.initial_sigma = [0.2, 0.2, 0.1];
    let mut f = PoseFusion::new(&c);
    let r = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.01));
    // K = P (P + R)^-1 = diag(0.04/0.05, 0.04/0.05, 0.01/0.02) = diag(0.8, 0.8, 0.5).
    let out = f
        .update_map_pose(Vector3::new(0.1, -0.05, 0.02), r)
        .unwrap();
    // NIS = 0.01/0.05 + 0.0025/0.05 + 0.0004/0.02 = 0.27.
    match out {
        UpdateOutcome::Accepted { nis } => assert!(close(nis, 0.27), "{nis}"),
        o => panic!("{o:?}"),
    }
    let x = f.state();
    assert!(
        close(x.x, 0.08) && close(x.y, -0.04) && close(x.z, 0.01),
        "{x}"
    );
    let p = f.covariance();
    assert!(
        close(p[(0, 0)], 0.008) && close(p[(1, 1)], 0.008) && close(p[(2, 2)], 0.005),
        "{p}"
    );
}

#[test]
fn a_one_metre_jump_is_gated_out_then_reinitialises() {
    let mut c = config();
    c.initial = [0.0; 3];
    c.initial_sigma = [0.2, 0.2, 0.1];
    let mut f = PoseFusion::new(&c);
    let r = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.01));
    // NIS = 1 / 0.05 = 20 > 16.27.
    let jump = Vector3::new(1.0, 0.0, 0.0);
    match f.update_map_pose(jump, r).unwrap() {
        UpdateOutcome::Rejected { nis } => assert!((nis - 20.0).abs() < 1e-9, "{nis}"),
        o => panic!("{o:?}"),
    }
    assert_eq!(f.state(), Vector3::zeros());
    assert!(matches!(
        f.update_map_pose(jump, r).unwrap(),
        UpdateOutcome::Rejected { .. }
    ));
    assert_eq!(
        f.update_map_pose(jump, r).unwrap(),
        UpdateOutcome::Reinitialised
    );
    assert_eq!(f.state(), jump);
    assert_eq!(
        f.stats(),
        FusionStats {
            predictions: 0,
            accepted: 0,
            rejected: 2,
            reinitialised: 1,
            ..Default::default()
        }
    );
}

#[test]
fn yaw_innovation_wraps() {
    let mut c = config();
    c.initial = [0.0, 0.0, 3.1];
    c.initial_sigma = [0.1, 0.1, 0.1];
    let mut f = PoseFusion::new(&c);
    // -3.1 is 0.083 rad from 3.1 across pi, not 6.2.
    let r = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.01));
    let UpdateOutcome::Accepted { .. } =
        f.update_map_pose(Vector3::new(0.0, 0.0, -3.1), r).unwrap()
    else {
        panic!()
    };
    assert!(f.state().z.abs() > 3.1, "{}", f.state().z);
}

#[test]
fn camera_observation_in_the_map() {
    // Level camera at (0, 0, 1): Kinect (0.5, -0.67, 2.0) is map (2.0, 0.5, 0.33);
    // a robot with yaw 0.3 in the map has orientation R_cam^-1 * Rz(0.3) in Kinect.
    let f = PoseFusion::new(&config());
    let cam_from_map = f.map_from_camera().inverse();
    let mut obs = RobotObservation {
        position: DVec3::new(0.5, -0.67, 2.0),
        orientation: cam_from_map.rotation * DQuat::from_rotation_z(0.3),
        ..Default::default()
    };
    for i in 0..3 {
        obs.covariance[i * 6 + i] = 1e-4;
    }
    // Kinect y (up) rotation variance becomes map yaw variance.
    obs.covariance[4 * 6 + 4] = 4e-4;
    let (z, r) = f.camera_to_map(&obs);
    assert!((z - Vector3::new(2.0, 0.5, 0.3)).norm() < 1e-12, "{z}");
    assert!(
        close(r[(0, 0)], 1e-4) && close(r[(1, 1)], 1e-4) && close(r[(2, 2)], 4e-4),
        "{r}"
    );
    let mut f = f;
    let mut bad = obs;
    bad.position.x = f64::NAN;
    assert_eq!(
        f.update_camera(&bad).unwrap_err().to_string(),
        "camera observation: position is not finite (send finite numbers)"
    );
    let mut bad = obs;
    bad.covariance[7] = f64::INFINITY;
    assert!(matches!(
        f.update_camera(&bad),
        Err(FusionError::NonFinite {
            field: "covariance",
            ..
        })
    ));
    assert_eq!(f.stats().accepted, 0);
}

#[test]
fn odometry_increments_are_taken_in_the_robot_frame() {
    let mut c = config();
    c.initial = [0.0; 3];
    let mut f = PoseFusion::new(&c);
    let odom = |x: f64, y: f64, theta: f64| Pose2 { x, y, theta };
    // The odometry frame is rotated 90 deg from the map: moving along odom +y is
    // moving forward for a robot whose odom yaw is pi/2; in the map (yaw 0) that
    // is +x.
    f.predict_odometry(odom(5.0, 5.0, FRAC_PI_2)).unwrap();
    assert_eq!(
        f.state(),
        Vector3::zeros(),
        "the first message is the reference"
    );
    f.predict_odometry(odom(5.0, 5.2, FRAC_PI_2 + 0.1)).unwrap();
    let x = f.state();
    assert!(
        close(x.x, 0.2) && x.y.abs() < 1e-12 && close(x.z, 0.1),
        "{x}"
    );
    assert_eq!(
        f.predict_odometry(odom(f64::NAN, 0.0, 0.0))
            .unwrap_err()
            .to_string(),
        "odometry: x is not finite (send finite numbers)"
    );
}
