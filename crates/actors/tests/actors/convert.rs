//! The boundary between the wire messages and perception's and fusion's own values:
//! what the science crates produce converts into messages that pass the schemas'
//! validation, the conversions are exact both ways, and bad messages are refused
//! before they reach a filter.

use ambit_actors::convert::{
    ConvertError, bodies_from_skeleton, context_event_from_document, human_state_from_estimate,
    observation_from_pose, observation_from_sighting, pose_from_observation, pose2_from_odometry,
    sighting_from_observation, skeleton_from_bodies, write_map_pose,
};
use ambit_fusion::human_estimate::HumanEstimate;
use ambit_fusion::human_locator::HumanLocator;
use ambit_fusion::landmarks_camera::{LandmarkCameraConfig, MapLandmark};
use ambit_fusion::pose_fusion::{PoseFusion, PoseFusionConfig};
use ambit_geom::Pose2;
use ambit_perception::body_frame::BodyFrame;
use ambit_perception::context_doc::to_context_document;
use ambit_perception::context_document::{AMBIT_CONTEXT_IRI, CONTEXT_CAPACITY, ContextDocument};
use ambit_perception::kinect_json::{parse_kinect_frame, write_kinect_frame};
use ambit_perception::kinect_sim::{KinectSim, KinectSimConfig};
use ambit_perception::robot_observation::RobotObservation;
use ambit_schemas::{
    ContextEvent, Frame, HumanState, LandmarkSightings, Odometry, Pose, Quat, Skeleton, Validate,
    Vec3,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn sim() -> KinectSim {
    let c: KinectSimConfig = serde_json::from_str(
        r#"{"camera":{"position":[0,0,0.8],"pitch":0.1},"humans":[{"position":[2.5,0.3],"heading":3.1},{"position":[3.5,-0.4]}]}"#,
    )
    .unwrap();
    KinectSim::new(&c).unwrap()
}

#[test]
fn the_vocabularies_agree() {
    assert_eq!(AMBIT_CONTEXT_IRI, ambit_schemas::AMBIT_CONTEXT_IRI);
    assert_eq!(CONTEXT_CAPACITY, ambit_schemas::CONTEXT_CAPACITY);
    assert_eq!(
        ambit_perception::joint_type::KINECT_JOINT_NAMES,
        ambit_schemas::KINECT_JOINT_NAMES
    );
    for j in ambit_perception::joint_type::JointType::ALL {
        assert_eq!(
            j as u32,
            ambit_schemas::JointType::from_name(j.name()).unwrap() as u32
        );
    }
}

#[test]
fn simulated_frames_and_observations_become_valid_messages() {
    let mut k = sim();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let robot = Pose2::new(1.5, 0.2, 0.4);
    let (mut frame, mut obs) = (BodyFrame::default(), RobotObservation::default());
    let (mut skeleton, mut pose) = (Skeleton::default(), Pose::default());
    for _ in 0..30 {
        k.frame(1.0 / 30.0, Some(robot), &mut rng, &mut frame);
        skeleton_from_bodies(&frame, &mut skeleton);
        assert_eq!(skeleton.validate(), Ok(()));
        assert_eq!(skeleton.header.frame, Frame::Kinect as u32);
        assert_eq!(skeleton.body_count, 2);
        assert!(skeleton.bodies[0].is_tracked());
        assert!(k.observe_robot(robot, &mut rng, &mut obs));
        pose_from_observation(&obs, &mut pose);
        assert_eq!(pose.validate(), Ok(()));
        assert_eq!(pose.header.frame, Frame::Kinect as u32);
        // Back to the science side, bit for bit.
        let mut back = BodyFrame::default();
        bodies_from_skeleton(&skeleton, &mut back);
        assert_eq!(back, frame);
        assert_eq!(observation_from_pose(&pose), Ok(obs));
    }
}

#[test]
fn parsed_kinect_json_is_a_valid_skeleton_and_round_trips() {
    let mut k = sim();
    let mut frame = BodyFrame::default();
    k.frame(0.0, None, &mut ChaCha8Rng::seed_from_u64(2), &mut frame);
    frame.stamp_ns = 42;
    let mut text = String::new();
    write_kinect_frame(&frame, &mut text);
    let mut parsed = BodyFrame::default();
    let info = parse_kinect_frame(&text, &mut parsed).unwrap();
    parsed.stamp_ns = info.stamp_ns.unwrap();
    assert_eq!(parsed, frame);
    let mut s = Skeleton::default();
    skeleton_from_bodies(&parsed, &mut s);
    assert_eq!(s.validate(), Ok(()));
    assert_eq!(s.header.stamp_ns, 42);
}

#[test]
fn context_documents_become_valid_context_events() {
    let text = format!(
        r#"{{"@context":"{AMBIT_CONTEXT_IRI}","type":"Observation","madeBySensor":"urn:k","observedProperty":"ambit:gesture","hasSimpleResult":"beckon","resultTime":"2026-12-14T12:00:00Z"}}"#
    );
    let mut d = ContextDocument::default();
    to_context_document(&text, &mut d).unwrap();
    d.stamp_ns = 7;
    let mut e = ContextEvent::default();
    context_event_from_document(&d, &mut e).unwrap();
    assert_eq!(e.validate(), Ok(()));
    assert_eq!(e.document().unwrap(), text);
    assert_eq!((e.header.frame, e.header.stamp_ns), (Frame::None as u32, 7));
}

#[test]
fn fusion_outputs_become_valid_messages() {
    let config: PoseFusionConfig = serde_json::from_value(serde_json::json!({
        "initial": [1.0, 2.0, core::f64::consts::FRAC_PI_2],
        "initial_sigma": [0.1, 0.1414213562373095, 0.17320508075688773],
        "camera": {"position": [0.0, 0.0, 0.8], "pitch": 0.1}
    }))
    .unwrap();
    let f = PoseFusion::new(&config);
    let mut p = Pose::default();
    write_map_pose(&f, &mut p);
    assert_eq!(p.header.frame, Frame::Map as u32);
    assert!((p.orientation.yaw() - core::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert!((p.cov(0, 0) - 0.01).abs() < 1e-12 && (p.cov(5, 5) - 0.03).abs() < 1e-12);
    assert_eq!(p.cov(2, 2), 1e-9);
    assert_eq!(p.validate(), Ok(()));

    let mut k = sim();
    let mut frame = BodyFrame::default();
    k.frame(0.0, None, &mut ChaCha8Rng::seed_from_u64(3), &mut frame);
    let mut locator = HumanLocator::new(*f.map_from_camera(), 0.01, 3.0);
    let mut h = HumanEstimate::default();
    assert!(locator.locate(&frame, &f.state(), &mut h));
    let mut m = HumanState::default();
    human_state_from_estimate(&h, &mut m);
    assert_eq!(m.validate(), Ok(()));
    assert_eq!((m.visible, m.header.frame), (1, Frame::Map as u32));
    assert_eq!(
        [m.position.x, m.position.y, m.position.z],
        h.position.to_array()
    );
    assert!((m.position.x - 2.5).abs() < 0.1, "{m:?}");
}

#[test]
fn landmark_sightings_fill_a_valid_message_and_read_back() {
    let cam = LandmarkCameraConfig::default();
    let map: Vec<MapLandmark> = (0..20)
        .map(|i| MapLandmark {
            id: i,
            position: [2.0, 0.05 * f64::from(i) - 0.5],
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut m = LandmarkSightings::default();
    for o in cam.sight(Pose2::default(), &map, &mut rng) {
        if !m.push(sighting_from_observation(&o)) {
            break;
        }
    }
    assert_eq!(m.count, 16, "full at 16 of the 20 in view");
    assert_eq!(m.validate(), Ok(()));
    let back: Vec<u32> = m
        .active()
        .iter()
        .map(|s| observation_from_sighting(s).id)
        .collect();
    assert_eq!(back, (0..16).collect::<Vec<_>>());
}

#[test]
fn bad_messages_are_refused_before_the_filter() {
    let mut p = Pose {
        orientation: Quat::IDENTITY,
        ..Default::default()
    };
    p.header.frame = Frame::Map as u32;
    assert!(matches!(
        observation_from_pose(&p),
        Err(ConvertError::WrongFrame { .. })
    ));
    p.header.frame = Frame::Kinect as u32;
    p.position.x = f64::NAN;
    assert_eq!(
        observation_from_pose(&p).unwrap_err().to_string(),
        "camera observation: position.x is NaN: send a finite number"
    );
    let mut o = Odometry {
        position: Vec3::new(5.0, 5.2, 0.3),
        orientation: Quat::from_yaw(0.25),
        ..Default::default()
    };
    let q = pose2_from_odometry(&o).unwrap();
    assert_eq!((q.x, q.y, q.theta), (5.0, 5.2, Quat::from_yaw(0.25).yaw()));
    o.orientation = Quat::default();
    assert!(
        pose2_from_odometry(&o).is_err(),
        "a zero quaternion is no rotation"
    );
}
