//! JSON forms and validation of the message types.

use ambit_schemas::*;

fn header() -> Header {
    Header {
        seq: 7,
        stamp_ns: 1_000_000_123,
        frame: Frame::Kinect as u32,
        reserved: 0,
    }
}

#[test]
fn skeleton_round_trips_through_json() {
    let mut s = Skeleton {
        header: header(),
        body_count: 2,
        ..Default::default()
    };
    s.bodies[1].tracking_id = 72_057_594_037_927_936;
    s.bodies[1].tracked = 1;
    let j = &mut s.bodies[1].joints[JointType::HandRight.index()];
    j.position = Vec3f::new(0.25, 0.5, 2.0);
    j.orientation = Quatf::new(0.0, 0.0, 0.0, 1.0);
    j.tracking = TrackingState::Inferred as u32;
    let text = serde_json::to_string(&s).unwrap();
    let back: Skeleton = serde_json::from_str(&text).unwrap();
    assert_eq!(back, s);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["bodies"][1]["joints"][11]["position"]["z"], 2.0);
    assert_eq!(v["bodies"][1]["tracking_id"], 72_057_594_037_927_936u64);
    assert!(
        v["bodies"][1].get("reserved").is_none(),
        "padding is not part of the JSON form"
    );
    assert_eq!(back.bodies().len(), 2);
}

#[test]
fn joint_type_table_is_microsofts_order() {
    assert_eq!(JointType::SpineBase.index(), 0);
    assert_eq!(JointType::SpineShoulder.index(), 20);
    assert_eq!(JointType::ThumbRight.index(), 24);
    for (i, j) in JointType::ALL.iter().enumerate() {
        assert_eq!(j.index(), i);
        assert_eq!(JointType::from_name(j.name()), Some(*j));
    }
    assert_eq!(JointType::from_name("Spine"), None);
    assert_eq!(TrackingState::from_u32(3), None);
}

#[test]
fn pose_covariance_is_a_list_of_36() {
    let mut p = Pose {
        header: header(),
        orientation: Quat::IDENTITY,
        ..Default::default()
    };
    for i in 0..6 {
        p.covariance[i * 6 + i] = (i + 1) as f64 * 0.01;
    }
    let v = serde_json::to_value(p).unwrap();
    assert_eq!(v["covariance"].as_array().unwrap().len(), 36);
    assert_eq!(v["covariance"][35], 0.06);
    let back: Pose = serde_json::from_value(v.clone()).unwrap();
    assert_eq!(back, p);
    let mut short = v;
    short["covariance"].as_array_mut().unwrap().pop();
    let e = serde_json::from_value::<Pose>(short)
        .unwrap_err()
        .to_string();
    assert!(e.contains("exactly 36"), "{e}");
    assert_eq!(p.validate(), Ok(()));
}

#[test]
fn validation_names_the_field() {
    let mut s = Skeleton {
        body_count: 1,
        ..Default::default()
    };
    s.bodies[0].joints[7].position.y = f32::NAN;
    let e = s.validate().unwrap_err().to_string();
    assert!(
        e.contains("bodies[0].joints[7] (HandLeft).position.y"),
        "{e}"
    );
    s.bodies[0].joints[7].position.y = 0.0;
    s.bodies[0].joints[3].tracking = 9;
    assert!(
        s.validate()
            .unwrap_err()
            .to_string()
            .contains("joints[3] (Head).tracking")
    );
    s.bodies[0].joints[3].tracking = 2;
    assert_eq!(s.validate(), Ok(()));
    s.body_count = 7;
    assert!(matches!(
        s.validate(),
        Err(ValidationError::OutOfRange { .. })
    ));

    let mut p = Pose {
        orientation: Quat::new(0.0, 0.0, 0.6, 0.6),
        ..Default::default()
    };
    assert!(
        p.validate()
            .unwrap_err()
            .to_string()
            .contains("orientation: quaternion norm is 0.848528")
    );
    p.orientation = Quat::from_yaw(0.3);
    p.covariance[1] = 0.5;
    assert!(
        p.validate()
            .unwrap_err()
            .to_string()
            .contains("covariance[1]: covariance is not symmetric")
    );
    p.covariance[6] = 0.5;
    assert_eq!(p.validate(), Ok(()));
    p.position.z = f64::INFINITY;
    assert_eq!(
        p.validate().unwrap_err().to_string(),
        "position.z is inf: send a finite number"
    );

    let w = WalkCommand {
        vx: 0.05,
        vtheta: 0.2,
        step_frequency: 1.5,
        ..Default::default()
    };
    assert_eq!(
        w.validate().unwrap_err().to_string(),
        "step_frequency is 1.5, outside [0, 1] (normalised)"
    );
}

#[test]
fn nao_joint_table_matches_the_urdf() {
    assert_eq!(NAO_JOINTS.len(), 26);
    assert_eq!(NAO_JOINTS[0].name, "HeadYaw");
    let l = nao_joint_index("LHipYawPitch").unwrap();
    let r = nao_joint_index("RHipYawPitch").unwrap();
    assert_eq!(NAO_JOINTS[r].mimic, Some(l));
    assert_eq!(
        NAO_JOINTS.iter().filter(|j| j.mimic.is_some()).count(),
        1,
        "25 DoF + 1 mimic"
    );
    let knee = &NAO_JOINTS[nao_joint_index("LKneePitch").unwrap()];
    assert_eq!((knee.lower, knee.upper), (-0.0923279, 2.11255));
    let mut names: Vec<_> = NAO_JOINTS.iter().map(|j| j.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), 26);

    // All zeros is outside LElbowRoll's [-1.54462, -0.0349066]: the first slot that fails.
    let mut t = JointTargets::default();
    let e = t.validate().unwrap_err().to_string();
    assert!(
        e.starts_with("position[17] (LElbowRoll) is 0, outside [-1.54462, -0.0349066] rad"),
        "{e}"
    );
    for (i, j) in NAO_JOINTS.iter().enumerate() {
        t.position[i] = 0.5 * (j.lower + j.upper);
    }
    assert_eq!(t.validate(), Ok(()));
    t.position[knee_index()] = 2.5;
    let e = t.validate().unwrap_err().to_string();
    assert!(e.contains("(LKneePitch)"), "{e}");
}

fn knee_index() -> usize {
    nao_joint_index("LKneePitch").unwrap()
}

#[test]
fn fuzzy_activation_serialises_only_the_active_rules() {
    let mut f = FuzzyActivation::default();
    f.set(&[0.25, 0.75, 0.0]).unwrap();
    let v = serde_json::to_value(f).unwrap();
    assert_eq!(v["strengths"], serde_json::json!([0.25, 0.75, 0.0]));
    let back: FuzzyActivation = serde_json::from_value(v).unwrap();
    assert_eq!(back, f);
    assert_eq!(back.count, 3);
    assert!(f.set(&[0.0; MAX_RULES + 1]).is_err());
    assert_eq!(f.count, 3, "a failed set changes nothing");
    f.strengths[1] = 1.5;
    assert!(
        f.validate()
            .unwrap_err()
            .to_string()
            .starts_with("strengths[1] is 1.5")
    );
}

#[test]
fn context_event_holds_a_checked_document() {
    let doc = r#"{"@context":"https://ambit.invalid/context.jsonld","@type":"Observation"}"#;
    let e = ContextEvent::from_document(header(), doc).unwrap();
    assert_eq!(e.document().unwrap(), doc);
    assert_eq!(e.len as usize, doc.len());
    assert_eq!(e.validate(), Ok(()));
    let v = serde_json::to_value(e).unwrap();
    assert_eq!(v["document"], doc);
    let back: ContextEvent = serde_json::from_value(v).unwrap();
    assert_eq!(back, e);

    let big = "x".repeat(CONTEXT_CAPACITY + 1);
    assert!(
        ContextEvent::from_document(header(), &big)
            .unwrap_err()
            .to_string()
            .contains("4097")
    );

    let mut bad = e;
    bad.data[3] = 0xff;
    let err = bad.document().unwrap_err().to_string();
    assert!(err.contains("data[3]") && err.contains("UTF-8"), "{err}");
    assert!(
        serde_json::to_string(&bad).is_err(),
        "bad bytes never become JSON silently"
    );
    bad.len = 5000;
    assert!(bad.document().is_err());

    let not_json = ContextEvent::from_document(header(), "{\"a\":").unwrap();
    assert!(
        not_json
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("document:1:5")
    );
    let not_object = ContextEvent::from_document(header(), "[1]").unwrap();
    assert!(not_object.validate().is_err());
}

#[test]
fn quaternion_yaw() {
    for yaw in [-3.0, -1.0, 0.0, 0.5, 3.1] {
        let q = Quat::from_yaw(yaw);
        assert!((q.yaw() - yaw).abs() < 1e-12);
        assert!((q.norm() - 1.0).abs() < 1e-12);
    }
}
