//! Tests of the simulated Kinect: tracking, range and view, occlusion, the robot, noise, configs.

use super::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn sim(humans: &str) -> KinectSim {
    let c: KinectSimConfig = serde_json::from_str(&format!(
        r#"{{"camera":{{"position":[0,0,0.8]}},"limits":{{"joint_sigma":0.0}},"humans":{humans}}}"#
    ))
    .unwrap();
    KinectSim::new(&c).unwrap()
}

fn state(s: &BodyFrame, b: usize, j: J) -> TrackingState {
    s.bodies[b].joints[j as usize].tracking
}

#[test]
fn a_person_facing_the_camera_is_tracked_in_the_kinect_frame() {
    // 2.5 m in front of a level camera at 0.8 m, facing it (heading pi).
    let mut k = sim(r#"[{"position":[2.5,0.3],"heading":3.14159265358979}]"#);
    let mut s = BodyFrame::default();
    k.frame(1.0 / 30.0, None, &mut ChaCha8Rng::seed_from_u64(1), &mut s);
    assert_eq!(s.body_count, 1);
    assert!(s.bodies[0].tracked);
    let base = s.bodies[0].joints[J::SpineBase as usize];
    // Kinect frame: z = depth 2.5, x = left 0.3, y = 0.9625 - 0.8 up.
    assert!(
        (base.position.z - 2.5).abs() < 1e-5 && (base.position.x - 0.3).abs() < 1e-5,
        "{base:?}"
    );
    assert!((base.position.y - (0.550 * 1.75 - 0.8) as f32).abs() < 1e-5);
    assert_eq!(state(&s, 0, J::SpineBase), TrackingState::Tracked);
    // Head (1.64 m) is 0.84 m above the camera at 2.5 m: atan(0.84/2.5) = 18.6 deg, in view.
    assert_eq!(state(&s, 0, J::Head), TrackingState::Tracked);
    // Feet at 0.03 m: 0.77 m below over 2.5 m = 17 deg: in view too.
    assert_eq!(state(&s, 0, J::FootLeft), TrackingState::Tracked);
    assert!(s.bodies().iter().all(|b| {
        b.joints
            .iter()
            .all(|j| j.position.is_finite() && j.orientation.is_finite())
    }));
}

#[test]
fn out_of_range_and_out_of_view_are_not_tracked() {
    let mut k = sim(
        r#"[{"position":[5.0,0.0]},{"position":[1.0,1.5]},{"position":[1.2,0.0],"heading":3.14159}]"#,
    );
    let mut s = BodyFrame::default();
    k.frame(0.0, None, &mut ChaCha8Rng::seed_from_u64(1), &mut s);
    assert_eq!(s.body_count, 3);
    assert!(!s.bodies[0].tracked, "5 m is beyond 4.5 m");
    assert!(
        !s.bodies[1].tracked,
        "atan(1.5/1.0) = 56 deg is outside +-35 deg"
    );
    // At 1.2 m the SpineShoulder (0.67 m above the camera) is at 29 deg, seen, but
    // the head (0.84 m above) is at atan(0.84/1.2) = 35 deg > 30 deg: NotTracked,
    // and the feet (0.77 m below, nearer) too.
    assert!(s.bodies[2].tracked);
    assert_eq!(state(&s, 2, J::Head), TrackingState::NotTracked);
    assert_eq!(state(&s, 2, J::FootRight), TrackingState::NotTracked);
    assert_eq!(s.bodies[2].joints[J::Head as usize].position, Vec3::ZERO);
}

#[test]
fn a_person_behind_another_is_inferred() {
    // A child (1.1 m) 2 m away in front of an adult (1.95 m) 3.5 m away, camera at
    // 0.8 m: the line of sight to the adult's SpineMid (1.27 m) crosses x = 2 m at
    // 1.07 m, through the child's head; to the adult's head (1.83 m) at 1.39 m,
    // above the child.
    let mut k =
        sim(r#"[{"position":[2.0,0.0],"height":1.1},{"position":[3.5,0.0],"height":1.95}]"#);
    let mut s = BodyFrame::default();
    k.frame(0.0, None, &mut ChaCha8Rng::seed_from_u64(1), &mut s);
    assert_eq!(state(&s, 0, J::SpineMid), TrackingState::Tracked);
    assert_eq!(state(&s, 1, J::SpineMid), TrackingState::Inferred);
    assert_eq!(state(&s, 1, J::Head), TrackingState::Tracked);
}

#[test]
fn the_robot_hides_legs_and_is_observed() {
    let mut k = sim(r#"[{"position":[3.0,0.0]}]"#);
    let mut s = BodyFrame::default();
    let robot = Pose2 {
        x: 1.5,
        y: 0.0,
        theta: 0.5,
    };
    k.frame(0.0, Some(robot), &mut ChaCha8Rng::seed_from_u64(1), &mut s);
    // The line of sight to the ankles (0.07 m) crosses x = 1.5 m at 0.43 m high,
    // inside NAO's capsule (0.05-0.50 m, radius 0.12 m); the knees' passes above.
    assert_eq!(state(&s, 0, J::AnkleLeft), TrackingState::Inferred);
    assert_eq!(state(&s, 0, J::KneeLeft), TrackingState::Tracked);
    assert_eq!(state(&s, 0, J::Head), TrackingState::Tracked);

    let mut p = RobotObservation::default();
    assert!(k.observe_robot(robot, &mut ChaCha8Rng::seed_from_u64(2), &mut p));
    // Noise free would be Kinect (0, 0.33 - 0.8, 1.5); sigma 1 cm.
    assert!(
        (p.position.z - 1.5).abs() < 0.05 && (p.position.y + 0.47).abs() < 0.05,
        "{p:?}"
    );
    assert!((p.orientation.length() - 1.0).abs() < 1e-12);
    assert!(p.covariance.iter().all(|c| c.is_finite()));
    // Yaw noise lies about the map's vertical: the camera frame's y for a level camera.
    assert!(
        (p.cov(4, 4) - 0.02f64.powi(2) - 1e-8).abs() < 1e-12,
        "{p:?}"
    );
    assert!(!k.observe_robot(
        Pose2 {
            x: 0.2,
            y: 0.0,
            theta: 0.0
        },
        &mut ChaCha8Rng::seed_from_u64(2),
        &mut p
    ));
}

#[test]
fn noise_has_the_configured_sigma() {
    let c: KinectSimConfig = serde_json::from_str(
        r#"{"camera":{"position":[0,0,0.8]},"humans":[{"position":[2.0,0.0],"heading":3.14159}]}"#,
    )
    .unwrap();
    let mut k = KinectSim::new(&c).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut s = BodyFrame::default();
    let (mut sum, mut sum2, n) = (0.0, 0.0, 2000);
    for _ in 0..n {
        k.frame(0.0, None, &mut rng, &mut s);
        let z = f64::from(s.bodies[0].joints[J::SpineMid as usize].position.z) - 2.0;
        sum += z;
        sum2 += z * z;
    }
    let sd = (sum2 / n as f64 - (sum / n as f64).powi(2)).sqrt();
    assert!((sd - 0.01).abs() < 0.001, "sd {sd}");
}

#[test]
fn refuses_bad_configs() {
    let c: KinectSimConfig = serde_json::from_str(r#"{"camera":{"position":[0,0,1]},"humans":[{"position":[1,0]},{"position":[1,0]},{"position":[1,0]},{"position":[1,0]},{"position":[1,0]},{"position":[1,0]},{"position":[1,0]}]}"#).unwrap();
    assert_eq!(
        KinectSim::new(&c).err(),
        Some(KinectSimError::TooManyHumans(7))
    );
    let c: KinectSimConfig = serde_json::from_str(
        r#"{"camera":{"position":[0,0,1]},"humans":[{"position":[1,0],"height":0.2}]}"#,
    )
    .unwrap();
    assert!(
        KinectSim::new(&c)
            .err()
            .unwrap()
            .to_string()
            .starts_with("humans[0].height")
    );
}
