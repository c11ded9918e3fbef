//! One fusion update: an odometry prediction plus a camera observation of the robot
//! (Kinect frame -> map, gated EKF update), and locating the human in a skeleton; and
//! the perception steps that feed it (a simulated Kinect frame, parsing and writing
//! one Kinect JSON frame, the ingress's per-message cost without the socket). The
//! fusion steps include the actor's checked conversion of the bus messages, as
//! `fusion.pose` runs them.

use ambit_actors::convert::{
    bodies_from_skeleton, observation_from_pose, pose_from_observation, pose2_from_odometry,
    skeleton_from_bodies,
};
use ambit_fusion::human_estimate::HumanEstimate;
use ambit_fusion::human_locator::HumanLocator;
use ambit_fusion::pose_fusion::{PoseFusion, PoseFusionConfig};
use ambit_geom::Pose2;
use ambit_perception::body_frame::BodyFrame;
use ambit_perception::kinect_camera::CameraExtrinsics;
use ambit_perception::kinect_sim::{HumanConfig, KinectSim, KinectSimConfig};
use ambit_perception::robot_observation::RobotObservation;
use ambit_schemas::{Odometry, Pose, Quat, Skeleton, Vec3};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let camera = CameraExtrinsics {
        position: [0.0, 0.0, 0.8],
        yaw: 0.0,
        pitch: 0.1,
    };
    let config: PoseFusionConfig = serde_json::from_value(serde_json::json!({
        "initial": [2.0, 0.0, 0.0],
        "camera": {"position": [0.0, 0.0, 0.8], "pitch": 0.1}
    }))
    .unwrap();
    let sim = KinectSim::new(&KinectSimConfig {
        camera,
        limits: Default::default(),
        humans: vec![HumanConfig {
            height: 1.75,
            position: [3.5, 0.5],
            heading: core::f64::consts::PI,
            script: vec![],
        }],
        robot_sigma: 0.01,
        robot_yaw_sigma: 0.02,
        frame_rate_hz: None,
        latency_s: 0.0,
        dropout_start_prob: 0.0,
        dropout_end_prob: 1.0,
    })
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    // A pool of real observations, so the update sees varied innovations.
    let truth = Pose2 {
        x: 2.0,
        y: 0.0,
        theta: 0.0,
    };
    let obs: Vec<Pose> = (0..64)
        .map(|_| {
            let mut o = RobotObservation::default();
            assert!(sim.observe_robot(truth, &mut rng, &mut o));
            let mut p = Pose::default();
            pose_from_observation(&o, &mut p);
            p
        })
        .collect();
    let mut f = PoseFusion::new(&config);
    let mut odom = Odometry {
        orientation: Quat::IDENTITY,
        ..Default::default()
    };
    let mut i = 0usize;
    c.bench_function("fusion/predict_and_camera_update", |b| {
        b.iter(|| {
            i += 1;
            // Stand still in the odometry frame but jitter, so prediction does work.
            odom.position = Vec3::new(1e-4 * (i % 7) as f64, 0.0, 0.33);
            f.predict_odometry(pose2_from_odometry(black_box(&odom)).unwrap())
                .unwrap();
            let o = observation_from_pose(black_box(&obs[i % obs.len()])).unwrap();
            black_box(f.update_camera(&o).unwrap())
        })
    });

    let mut sim = sim;
    let mut frame = BodyFrame::default();
    sim.frame(1.0 / 30.0, Some(truth), &mut rng, &mut frame);
    let mut skeleton = Skeleton::default();
    skeleton_from_bodies(&frame, &mut skeleton);
    let mut locator = HumanLocator::new(camera.map_from_camera(), 0.01, 3.0);
    let mut human = HumanEstimate::default();
    let robot = f.state();
    c.bench_function("fusion/locate_human", |b| {
        b.iter(|| {
            bodies_from_skeleton(black_box(&skeleton), &mut frame);
            black_box(locator.locate(&frame, &robot, &mut human))
        })
    });
    c.bench_function("perception/kinect_sim_frame", |b| {
        b.iter(|| sim.frame(1.0 / 30.0, Some(truth), &mut rng, black_box(&mut frame)))
    });
}

fn bench_json(c: &mut Criterion) {
    use ambit_perception::kinect_json::{parse_kinect_frame, write_kinect_frame};
    let camera = CameraExtrinsics {
        position: [0.0, 0.0, 0.8],
        yaw: 0.0,
        pitch: 0.1,
    };
    let mut sim = KinectSim::new(&KinectSimConfig {
        camera,
        limits: Default::default(),
        humans: vec![HumanConfig {
            height: 1.75,
            position: [2.5, 0.2],
            heading: core::f64::consts::PI,
            script: vec![],
        }],
        robot_sigma: 0.01,
        robot_yaw_sigma: 0.02,
        frame_rate_hz: None,
        latency_s: 0.0,
        dropout_start_prob: 0.0,
        dropout_end_prob: 1.0,
    })
    .unwrap();
    let mut skeleton = BodyFrame::default();
    sim.frame(0.0, None, &mut ChaCha8Rng::seed_from_u64(2), &mut skeleton);
    let mut text = String::new();
    write_kinect_frame(&skeleton, &mut text);
    c.bench_function("perception/write_kinect_frame", |b| {
        b.iter(|| write_kinect_frame(black_box(&skeleton), &mut text))
    });
    let mut out = BodyFrame::default();
    c.bench_function("perception/parse_kinect_frame", |b| {
        b.iter(|| parse_kinect_frame(black_box(&text), &mut out).unwrap())
    });
}

criterion_group!(benches, bench, bench_json);
criterion_main!(benches);
