//! A 60 s simulated walk: NAO circles in front of the external Kinect while a
//! demonstrator stands by. Odometry drifts (5 % scale error, 0.01 rad/s yaw bias, noise);
//! the Kinect sees the robot at 30 Hz with 1 cm / 0.02 rad noise. The fused pose must
//! stay within 3 cm RMSE while odometry alone drifts at least 10x more, and the
//! human's distance from the robot must be right to a few centimetres.

use ambit_fusion::human_estimate::HumanEstimate;
use ambit_fusion::human_locator::HumanLocator;
use ambit_fusion::pose_fusion::{OdometryNoise, PoseFusion, PoseFusionConfig, UpdateOutcome};
use ambit_geom::Pose2;
use ambit_geom::wrap_angle;
use ambit_perception::body_frame::BodyFrame;
use ambit_perception::kinect_camera::{CameraExtrinsics, gaussian};
use ambit_perception::kinect_sim::{HumanConfig, KinectSim, KinectSimConfig};
use ambit_perception::robot_observation::RobotObservation;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const CENTRE: [f64; 2] = [2.8, 0.0];
const RADIUS: f64 = 0.8;
const SPEED: f64 = 0.1;

/// The true robot pose at `t` s: counter-clockwise on the circle from (2.8, -0.8).
fn truth(t: f64) -> Pose2 {
    let phi = -core::f64::consts::FRAC_PI_2 + SPEED / RADIUS * t;
    Pose2 {
        x: CENTRE[0] + RADIUS * phi.cos(),
        y: CENTRE[1] + RADIUS * phi.sin(),
        theta: wrap_angle(phi + core::f64::consts::FRAC_PI_2),
    }
}

/// `b` seen from `a`'s frame: (dx, dy, dyaw).
fn relative(a: Pose2, b: Pose2) -> (f64, f64, f64) {
    let (s, c) = a.theta.sin_cos();
    let (gx, gy) = (b.x - a.x, b.y - a.y);
    (
        c * gx + s * gy,
        -s * gx + c * gy,
        wrap_angle(b.theta - a.theta),
    )
}

struct Run {
    fused_rmse: f64,
    odom_rmse: f64,
    odom_final: f64,
    distance_err: f64,
    accepted: u64,
    rejected: u64,
    outliers: usize,
    outliers_rejected: usize,
}

fn walk(seed: u64, with_outliers: bool, with_human: bool) -> Run {
    let camera = CameraExtrinsics {
        position: [0.0, 0.0, 0.8],
        yaw: 0.0,
        pitch: 0.1,
    };
    let kinect = KinectSimConfig {
        camera,
        limits: Default::default(),
        humans: vec![HumanConfig {
            height: 1.75,
            position: [3.9, 0.9],
            heading: core::f64::consts::PI,
            script: vec![],
        }],
        robot_sigma: 0.01,
        robot_yaw_sigma: 0.02,
        frame_rate_hz: None,
        latency_s: 0.0,
        dropout_start_prob: 0.0,
        dropout_end_prob: 1.0,
    };
    let mut sim = KinectSim::new(&kinect).unwrap();
    let start = truth(0.0);
    let mut fusion = PoseFusion::new(&PoseFusionConfig {
        initial: [start.x + 0.1, start.y - 0.1, start.theta + 0.05],
        initial_sigma: [0.3, 0.3, 0.2],
        odometry: OdometryNoise::default(),
        camera,
        camera_sigma: [0.01, 0.02],
        gate: ambit_fusion::pose_fusion::CHI2_3DOF_999,
        reinit_after: 30,
    });
    let mut locator = HumanLocator::new(camera.map_from_camera(), 0.01, 3.0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = OdometryNoise::default();

    // 150 Hz base tick: odometry every 3rd (50 Hz), camera every 5th (30 Hz).
    let dt = 1.0 / 150.0;
    let steps = 60 * 150;
    let mut odom = Pose2::default(); // the robot's own odometry frame starts at 0
    let mut prev_truth = start;
    let (mut fused_se, mut odom_se, mut n) = (0.0, 0.0, 0usize);
    let (mut dist_err, mut dist_n) = (0.0, 0usize);
    let mut skeleton = BodyFrame::default();
    let mut human = HumanEstimate::default();
    let mut odom_final = 0.0;
    let (mut outliers, mut outliers_rejected) = (0, 0);
    fusion.predict_odometry(odom).unwrap();
    for k in 1..=steps {
        let t = k as f64 * dt;
        let now = truth(t);
        if k % 3 == 0 {
            // Odometry: the true increment, scaled, biased and noisy.
            let (dx, dy, dyaw) = relative(prev_truth, now);
            let d = dx.hypot(dy);
            let st = noise.trans_per_m * d + noise.trans_floor;
            let sr = noise.rot_per_rad * dyaw.abs() + noise.rot_per_m * d + noise.rot_floor;
            let (mx, my) = (
                1.05 * dx + st * gaussian(&mut rng),
                1.05 * dy + st * gaussian(&mut rng),
            );
            let myaw = dyaw + 0.01 * 3.0 * dt + sr * gaussian(&mut rng);
            let (s, c) = odom.theta.sin_cos();
            odom = Pose2 {
                x: odom.x + c * mx - s * my,
                y: odom.y + s * mx + c * my,
                theta: wrap_angle(odom.theta + myaw),
            };
            fusion.predict_odometry(odom).unwrap();
            prev_truth = now;
        }
        if k % 5 == 0 {
            let mut obs = RobotObservation::default();
            if sim.observe_robot(now, &mut rng, &mut obs) {
                let outlier = with_outliers && k % 500 == 0;
                if outlier {
                    obs.position.z += 1.0; // a sudden 1 m jump in depth
                    outliers += 1;
                }
                let outcome = fusion.update_camera(&obs).unwrap();
                if outlier && matches!(outcome, UpdateOutcome::Rejected { .. }) {
                    outliers_rejected += 1;
                }
            }
            if with_human {
                sim.frame(5.0 * dt, Some(now), &mut rng, &mut skeleton);
                let x = fusion.state();
                if locator.locate(&skeleton, &x, &mut human) && t > 1.0 {
                    let true_d = (3.9 - now.x).hypot(0.9 - now.y);
                    dist_err += (human.distance - true_d).abs();
                    dist_n += 1;
                }
            }
        }
        if k % 3 == 0 && t > 1.0 {
            // Odometry alone, aligned with the true start (its best case).
            let (s, c) = start.theta.sin_cos();
            let (ox, oy) = (
                start.x + c * odom.x - s * odom.y,
                start.y + s * odom.x + c * odom.y,
            );
            let x = fusion.state();
            fused_se += (x.x - now.x).powi(2) + (x.y - now.y).powi(2);
            let e2 = (ox - now.x).powi(2) + (oy - now.y).powi(2);
            odom_se += e2;
            odom_final = e2.sqrt();
            n += 1;
        }
    }
    let st = fusion.stats();
    Run {
        fused_rmse: (fused_se / n as f64).sqrt(),
        odom_rmse: (odom_se / n as f64).sqrt(),
        odom_final,
        distance_err: dist_err / dist_n.max(1) as f64,
        accepted: st.accepted,
        rejected: st.rejected,
        outliers,
        outliers_rejected,
    }
}

#[test]
fn sixty_second_walk_context_beats_dead_reckoning() {
    let r = walk(1, false, true);
    eprintln!(
        "60 s walk: fused RMSE {:.4} m, odometry-only RMSE {:.4} m (final {:.3} m), ratio {:.1}x; human distance error {:.4} m; {} fused, {} gated",
        r.fused_rmse,
        r.odom_rmse,
        r.odom_final,
        r.odom_rmse / r.fused_rmse,
        r.distance_err,
        r.accepted,
        r.rejected
    );
    assert!(r.fused_rmse <= 0.03, "fused RMSE {} m", r.fused_rmse);
    assert!(
        r.odom_rmse >= 10.0 * r.fused_rmse,
        "odometry {} vs fused {}",
        r.odom_rmse,
        r.fused_rmse
    );
    assert!(
        r.distance_err < 0.05,
        "human distance error {} m",
        r.distance_err
    );
    assert!(
        r.accepted > 1700,
        "the robot stays in view: {} fused",
        r.accepted
    );
}

#[test]
fn one_metre_jumps_are_gated_out() {
    let dirty = walk(2, true, false);
    eprintln!(
        "with 1 m outliers every 3.3 s: fused RMSE {:.4} m, {}/{} outliers gated ({} gated in all)",
        dirty.fused_rmse, dirty.outliers_rejected, dirty.outliers, dirty.rejected
    );
    // k = 500, 1000, ..., 9000.
    assert_eq!(dirty.outliers, 18);
    assert_eq!(dirty.outliers_rejected, 18, "every 1 m jump is rejected");
    assert!(dirty.fused_rmse <= 0.03);
}
