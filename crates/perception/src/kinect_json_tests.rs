//! Unit tests of [`super`] (hand-computed cases).
use super::*;
use crate::body_frame::{BodyFrame, TrackedJoint};
use crate::joint_type::TrackingState;
use ambit_geom::glam::{Quat, Vec3};

fn joint(x: f64, extra: &str) -> String {
    format!(
        r#"{{"cameraX":{x},"cameraY":0.5,"cameraZ":2.0,"orientationX":0,"orientationY":0,"orientationZ":0,"orientationW":1{extra}}}"#
    )
}

fn frame_with(joints: &[String]) -> String {
    format!(
        r#"{{"bodies":[{{"trackingId":"72057594037927937","tracked":true,"joints":[{}]}}]}}"#,
        joints.join(",")
    )
}

fn good() -> Vec<String> {
    (0..25).map(|j| joint(0.01 * j as f64, "")).collect()
}

fn parse(text: &str) -> Result<BodyFrame, KinectJsonError> {
    let mut s = BodyFrame::default();
    parse_kinect_frame(text, &mut s).map(|_| s)
}

#[test]
fn parses_the_usual_shape() {
    let s = parse(&frame_with(&good())).unwrap();
    assert_eq!(s.body_count, 1);
    assert_eq!(s.bodies[0].tracking_id, 72_057_594_037_927_937);
    assert!(s.bodies[0].tracked);
    assert_eq!(s.bodies[0].joints[24].position, Vec3::new(0.24, 0.5, 2.0));
    assert_eq!(
        s.bodies[0].joints[3].orientation,
        Quat::from_xyzw(0.0, 0.0, 0.0, 1.0)
    );
    assert_eq!(s.bodies[0].joints[3].tracking, TrackingState::Tracked);
}

#[test]
fn round_trips_through_the_writer() {
    let mut j = good();
    j[4] = joint(
        -0.123456789,
        r#","trackingState":"Inferred","jointType":"ShoulderLeft""#,
    );
    j[7] = r#"{"cameraX":1,"cameraY":2,"cameraZ":3,"trackingState":0}"#.to_string();
    let text = format!(
        r#"{{"timestamp":1.5,"bodies":[{{"trackingId":5,"tracked":true,"joints":[{}]}},{{"trackingId":0,"isTracked":false}}]}}"#,
        j.join(",")
    );
    let mut s = BodyFrame::default();
    let info = parse_kinect_frame(&text, &mut s).unwrap();
    assert_eq!(info.stamp_ns, Some(1_500_000_000));
    assert_eq!(s.body_count, 2);
    assert!(!s.bodies[1].tracked);
    assert_eq!(s.bodies[0].joints[4].tracking, TrackingState::Inferred);
    assert_eq!(
        s.bodies[0].joints[7].orientation,
        TrackedJoint::NO_ORIENTATION
    );
    s.stamp_ns = 1_500_000_000;
    let mut out = String::new();
    write_kinect_frame(&s, &mut out);
    let mut back = BodyFrame::default();
    let info = parse_kinect_frame(&out, &mut back).unwrap();
    back.stamp_ns = info.stamp_ns.unwrap();
    assert_eq!(back, s);
}

#[test]
fn errors_name_the_place() {
    // Syntax: line and column.
    let e = parse("{\"bodies\":[{\"joints\":[}]}").unwrap_err();
    assert!(
        matches!(
            e,
            KinectJsonError::Syntax {
                line: 1,
                column: 23,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(e.reason(), "syntax");
    // Python's json.dumps(float("nan")) writes NaN: not JSON.
    let mut j = good();
    j[2] = r#"{"cameraX":NaN,"cameraY":0,"cameraZ":1}"#.into();
    let e = parse(&frame_with(&j)).unwrap_err();
    assert!(e.to_string().starts_with("1:"), "{e}");
    // JavaScript's JSON.stringify(NaN) writes null.
    j[2] = r#"{"cameraX":null,"cameraY":0,"cameraZ":1}"#.into();
    let e = parse(&frame_with(&j)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "bodies[0].joints[2] (Neck).cameraX: missing or null (NaN and infinity become null in JSON): send a finite number, m"
    );
    assert_eq!(e.reason(), "non_finite");
    // 1e999 overflows f64.
    j[2] = r#"{"cameraX":1e999,"cameraY":0,"cameraZ":1}"#.into();
    assert!(matches!(
        parse(&frame_with(&j)).unwrap_err(),
        KinectJsonError::Syntax { .. }
    ));
    j[2] = r#"{"cameraX":0,"cameraY":0,"cameraZ":11}"#.into();
    let e = parse(&frame_with(&j)).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("bodies[0].joints[2] (Neck).cameraZ: is 11, outside"),
        "{e}"
    );
    assert_eq!(e.reason(), "out_of_range");
    // Missing joints.
    let e = parse(&frame_with(&good()[..24])).unwrap_err();
    assert_eq!(e.reason(), "missing_joint");
    assert!(e.to_string().contains("got 24"));
    // Wrong types.
    let mut j = good();
    j[0] = r#"{"cameraX":"0.1","cameraY":0,"cameraZ":1}"#.into();
    let e = parse(&frame_with(&j)).unwrap_err();
    assert!(
        e.to_string()
            .contains("invalid type: string \"0.1\", expected f64"),
        "{e}"
    );
    // Partial orientation.
    j[0] = r#"{"cameraX":0.1,"cameraY":0,"cameraZ":1,"orientationW":1}"#.into();
    assert!(
        parse(&frame_with(&j))
            .unwrap_err()
            .to_string()
            .starts_with("bodies[0].joints[0] (SpineBase).orientationX: missing")
    );
    // Joint out of order.
    let mut j = good();
    j[5] = joint(0.0, r#","jointType":"Head""#);
    assert!(
        parse(&frame_with(&j))
            .unwrap_err()
            .to_string()
            .contains("jointType: is Head but this is position 5")
    );
    // Bad tracking state, too many bodies, tracked body without joints.
    let mut j = good();
    j[1] = joint(0.0, r#","trackingState":3"#);
    assert!(
        parse(&frame_with(&j))
            .unwrap_err()
            .to_string()
            .contains("trackingState 0, 1, 2")
    );
    let seven = format!(
        r#"{{"bodies":[{}]}}"#,
        [r#"{"tracked":false}"#; 7].join(",")
    );
    assert!(parse(&seven).unwrap_err().to_string().contains("at most 6"));
    assert!(
        parse(r#"{"bodies":[{"tracked":true}]}"#)
            .unwrap_err()
            .to_string()
            .starts_with("bodies[0].joints: missing")
    );
    assert!(
        parse(r#"{"body":[]}"#)
            .unwrap_err()
            .to_string()
            .contains("missing field `bodies`")
    );
}

#[test]
fn a_failed_parse_leaves_an_empty_frame() {
    let mut s = BodyFrame {
        body_count: 3,
        ..Default::default()
    };
    assert!(parse_kinect_frame("{", &mut s).is_err());
    assert_eq!(s.body_count, 0);
}
