//! Filter consistency: with noise drawn from the filter's own models, the normalised
//! estimation error squared (NEES) averaged over Monte-Carlo runs stays in its
//! chi-square band (Bar-Shalom, Li & Kirubarajan, 5.4).

use ambit_fusion::pose_fusion::{OdometryNoise, PoseFusion, PoseFusionConfig, UpdateOutcome};
use ambit_geom::wrap_angle;
use ambit_perception::kinect_camera::{CameraExtrinsics, gaussian};
use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const RUNS: usize = 20;
const STEPS: usize = 300;
/// chi-square(60) quantiles 0.025 and 0.975 (tables), divided by 20 runs: the 95 %
/// band of the average NEES of 20 runs with 3 degrees of freedom.
const BAND: (f64, f64) = (40.482 / 20.0, 83.298 / 20.0);

#[test]
fn average_nees_stays_in_the_chi_square_band() {
    let noise = OdometryNoise::default();
    let r = Matrix3::from_diagonal(&Vector3::new(
        0.01f64.powi(2),
        0.01f64.powi(2),
        0.02f64.powi(2),
    ));
    let mut nees = vec![0.0; STEPS];
    let mut nis_sum = 0.0;
    for run in 0..RUNS {
        let mut rng = ChaCha8Rng::seed_from_u64(100 + run as u64);
        let s0 = [0.2, 0.2, 0.1];
        let mut truth = Vector3::new(1.0, -0.5, 0.3);
        // The start estimate is itself drawn from the initial covariance.
        let initial = [
            truth.x + s0[0] * gaussian(&mut rng),
            truth.y + s0[1] * gaussian(&mut rng),
            truth.z + s0[2] * gaussian(&mut rng),
        ];
        let mut f = PoseFusion::new(&PoseFusionConfig {
            initial,
            initial_sigma: s0,
            odometry: noise,
            camera: CameraExtrinsics {
                position: [0.0, 0.0, 1.0],
                yaw: 0.0,
                pitch: 0.0,
            },
            camera_sigma: [0.01, 0.02],
            gate: f64::INFINITY,
            reinit_after: u32::MAX,
        });
        for (k, slot) in nees.iter_mut().enumerate() {
            // Walk 3 cm and turn 0.02 rad per step; the filter gets a noisy increment.
            let (dx, dy, dyaw) = (0.03, 0.0, 0.02);
            let d = 0.03f64;
            let st = noise.trans_per_m * d + noise.trans_floor;
            let sr = noise.rot_per_rad * dyaw + noise.rot_per_m * d + noise.rot_floor;
            let (tx, ty, tyaw) = (
                dx + st * gaussian(&mut rng),
                dy + st * gaussian(&mut rng),
                dyaw + sr * gaussian(&mut rng),
            );
            let (s, c) = truth.z.sin_cos();
            truth = Vector3::new(
                truth.x + c * tx - s * ty,
                truth.y + s * tx + c * ty,
                wrap_angle(truth.z + tyaw),
            );
            f.predict(dx, dy, dyaw);
            if k % 3 == 0 {
                let z = Vector3::new(
                    truth.x + 0.01 * gaussian(&mut rng),
                    truth.y + 0.01 * gaussian(&mut rng),
                    truth.z + 0.02 * gaussian(&mut rng),
                );
                match f.update_map_pose(z, r).unwrap() {
                    UpdateOutcome::Accepted { nis } => nis_sum += nis,
                    o => panic!("{o:?}"),
                }
            }
            let mut e = truth - f.state();
            e.z = wrap_angle(e.z);
            *slot +=
                (e.transpose() * f.covariance().try_inverse().unwrap() * e)[(0, 0)] / RUNS as f64;
        }
    }
    let inside = nees.iter().filter(|&&v| v >= BAND.0 && v <= BAND.1).count();
    let mean = nees.iter().sum::<f64>() / STEPS as f64;
    let mean_nis = nis_sum / (RUNS * STEPS.div_ceil(3)) as f64;
    eprintln!(
        "NEES: mean {mean:.3} (3 expected), {inside}/{STEPS} steps in [{:.3}, {:.3}]; mean NIS {mean_nis:.3}",
        BAND.0, BAND.1
    );
    // 95 % of steps are expected inside; allow for the correlation between steps.
    assert!(
        inside as f64 >= 0.85 * STEPS as f64,
        "{inside} of {STEPS} inside the band"
    );
    assert!((mean - 3.0).abs() < 0.5, "mean NEES {mean}");
    assert!((mean_nis - 3.0).abs() < 0.3, "mean NIS {mean_nis}");
}
