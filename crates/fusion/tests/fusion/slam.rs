//! EKF-SLAM: while the external Kinect sees the robot (first 20 s) the robot also maps
//! four landmarks with its own camera; then the Kinect loses it (40 s). With the map,
//! the robot stays localised; without it, dead reckoning drifts.

use ambit_fusion::landmarks::LandmarkObservation;
use ambit_fusion::pose_fusion::{OdometryNoise, PoseFusion, PoseFusionConfig};
use ambit_geom::wrap_angle;
use ambit_perception::kinect_camera::{CameraExtrinsics, gaussian};
use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const LANDMARKS: [(u32, f64, f64); 4] = [
    (11, 1.5, 1.5),
    (12, 4.5, 1.5),
    (13, 1.5, -1.5),
    (14, 4.5, -1.5),
];

fn truth(t: f64) -> [f64; 3] {
    let phi = -core::f64::consts::FRAC_PI_2 + 0.125 * t;
    [
        2.8 + 0.8 * phi.cos(),
        0.8 * phi.sin(),
        wrap_angle(phi + core::f64::consts::FRAC_PI_2),
    ]
}

fn filter() -> PoseFusion {
    let t0 = truth(0.0);
    PoseFusion::new(&PoseFusionConfig {
        initial: t0,
        initial_sigma: [0.05, 0.05, 0.05],
        // Tuned to cover the odometry's systematic errors (5 % scale, 0.01 rad/s), not
        // only its noise: a filter that trusts biased odometry gates good landmarks out.
        odometry: OdometryNoise {
            trans_per_m: 0.1,
            rot_per_rad: 0.1,
            rot_per_m: 0.1,
            trans_floor: 2e-4,
            rot_floor: 5e-4,
        },
        camera: CameraExtrinsics {
            position: [0.0, 0.0, 0.8],
            yaw: 0.0,
            pitch: 0.0,
        },
        camera_sigma: [0.01, 0.02],
        gate: 16.266,
        reinit_after: 30,
    })
}

#[test]
fn mapped_landmarks_keep_the_robot_localised_out_of_the_kinects_view() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (mut slam, mut plain) = (filter(), filter());
    let dt = 0.02; // 50 Hz odometry
    let mut prev = truth(0.0);
    let r_cam = Matrix3::from_diagonal(&Vector3::new(1e-4, 1e-4, 4e-4));
    let (mut slam_se, mut plain_se, mut n) = (0.0, 0.0, 0);
    for k in 1..=3000 {
        let t = k as f64 * dt;
        let now = truth(t);
        // Odometry: 5 % long, 0.01 rad/s yaw bias, noise; both filters get the same.
        let (s, c) = prev[2].sin_cos();
        let (gx, gy) = (now[0] - prev[0], now[1] - prev[1]);
        let (dx, dy) = (c * gx + s * gy, -s * gx + c * gy);
        let dyaw = wrap_angle(now[2] - prev[2]);
        // The filter's own noise model per step, plus the unmodelled scale and bias.
        let nm = OdometryNoise::default();
        let d = dx.hypot(dy);
        let st = nm.trans_per_m * d + nm.trans_floor;
        let sr = nm.rot_per_rad * dyaw.abs() + nm.rot_per_m * d + nm.rot_floor;
        let m = (
            1.05 * dx + st * gaussian(&mut rng),
            1.05 * dy + st * gaussian(&mut rng),
            dyaw + 0.01 * dt + sr * gaussian(&mut rng),
        );
        slam.predict(m.0, m.1, m.2);
        plain.predict(m.0, m.1, m.2);
        prev = now;
        if t <= 20.0 && k % 2 == 0 {
            // The Kinect at 25 Hz.
            let z = Vector3::new(
                now[0] + 0.01 * gaussian(&mut rng),
                now[1] + 0.01 * gaussian(&mut rng),
                now[2] + 0.02 * gaussian(&mut rng),
            );
            slam.update_map_pose(z, r_cam).unwrap();
            plain.update_map_pose(z, r_cam).unwrap();
        }
        if k % 5 == 0 {
            // The robot's camera at 10 Hz: landmarks within 3 m and +-30 deg.
            for (id, lx, ly) in LANDMARKS {
                let (ddx, ddy) = (lx - now[0], ly - now[1]);
                let (range, bearing) = (ddx.hypot(ddy), wrap_angle(ddy.atan2(ddx) - now[2]));
                if range < 3.0 && bearing.abs() < 30f64.to_radians() {
                    let o = LandmarkObservation {
                        id,
                        range: range + 0.02 * gaussian(&mut rng),
                        bearing: bearing + 0.01 * gaussian(&mut rng),
                        range_sigma: 0.02,
                        bearing_sigma: 0.01,
                    };
                    slam.update_landmark(&o).unwrap();
                }
            }
        }
        if t > 20.0 {
            let e =
                |f: &PoseFusion| (f.state().x - now[0]).powi(2) + (f.state().y - now[1]).powi(2);
            slam_se += e(&slam);
            plain_se += e(&plain);
            n += 1;
        }
    }
    let (slam_rmse, plain_rmse) = ((slam_se / n as f64).sqrt(), (plain_se / n as f64).sqrt());
    let st = slam.stats();
    eprintln!(
        "after the Kinect lost the robot (40 s): SLAM RMSE {slam_rmse:.4} m, odometry-only {plain_rmse:.4} m; {} landmarks, {} updates, {} gated",
        st.landmarks_mapped, st.landmark_updates, st.landmark_rejected
    );
    assert_eq!(slam.landmark_count(), 4);
    for (id, lx, ly) in LANDMARKS {
        let (l, _) = slam.landmark(id).unwrap();
        assert!((l.x - lx).hypot(l.y - ly) < 0.1, "landmark {id} at {l}");
    }
    assert!(slam_rmse < 0.06, "SLAM RMSE {slam_rmse}");
    assert!(
        plain_rmse > 3.0 * slam_rmse,
        "odometry {plain_rmse} vs SLAM {slam_rmse}"
    );
}
