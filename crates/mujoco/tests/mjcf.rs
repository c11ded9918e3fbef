//! The generated MJCF against the URDF and the reference joint table (no MuJoCo needed).

mod common;

use ambit_balance::RobotModel;
use ambit_mujoco::mjcf::{NAO_H25_V50_MJCF, NaoMjcf};

/// The committed robots/nao_h25_v50.mjcf.xml is exactly what the generator writes.
#[test]
fn the_committed_mjcf_is_the_generators_output() {
    let mjcf = NaoMjcf::nao_h25().unwrap();
    assert!(
        mjcf.xml == NAO_H25_V50_MJCF,
        "robots/nao_h25_v50.mjcf.xml is stale: run `cargo run -p ambit-mujoco --bin nao-mjcf`"
    );
}

/// Every joint of the reference table is in the MJCF with its limits, torque and speed.
#[test]
fn every_limit_equals_the_reference_table() {
    let mjcf = NaoMjcf::nao_h25().unwrap();
    let reference = common::reference_joints();
    assert_eq!(reference.len(), 26);
    assert_eq!(mjcf.joints.len(), 26);
    for r in &reference {
        let j = &mjcf.joints[mjcf
            .joint_index(&r.name)
            .unwrap_or_else(|| panic!("{} missing", r.name))];
        assert_eq!((j.lower, j.upper), (r.lower, r.upper), "{} range", r.name);
        assert_eq!(j.velocity, r.velocity, "{} velocity", r.name);
        assert_eq!(
            j.mimic.as_ref().map(|m| m.0.clone()),
            r.mimic,
            "{} mimic",
            r.name
        );
        assert_eq!(j.effort, r.effort, "{} effort", r.name);
    }
}

/// The MJCF carries the URDF's whole mass and the generator's keyframe is NAO's stand.
#[test]
fn mass_and_stand_keyframe() {
    let mjcf = NaoMjcf::nao_h25().unwrap();
    let model = RobotModel::nao_h25().unwrap();
    assert!((mjcf.total_mass - model.total_mass()).abs() <= 0.01 * model.total_mass());
    // 5.30535 kg plus the two 2e-6 kg gripper links.
    assert!(
        (mjcf.total_mass - 5.305354).abs() < 1e-9,
        "{}",
        mjcf.total_mass
    );
    let knee = mjcf.joint_index("LKneePitch").unwrap();
    assert_eq!(mjcf.stand_qpos[7 + knee], 0.7);
    // The coupled hip joint sits where its master does.
    let (l, r) = (
        mjcf.joint_index("LHipYawPitch").unwrap(),
        mjcf.joint_index("RHipYawPitch").unwrap(),
    );
    assert_eq!(mjcf.stand_qpos[7 + l], mjcf.stand_qpos[7 + r]);
    // 25 position servos (the coupled hip has one motor), 10 sensors.
    assert_eq!(NAO_H25_V50_MJCF.matches("<position ").count(), 25);
    assert_eq!(NAO_H25_V50_MJCF.matches("<touch ").count(), 8);
}

/// A URDF the generator cannot map fails with the file named.
#[test]
fn a_bad_urdf_is_an_error_naming_the_file() {
    let err = NaoMjcf::from_urdf("<robot name=\"x\"><link name=\"a\"/>", "bad.urdf").unwrap_err();
    assert!(err.to_string().contains("bad.urdf"), "{err}");
}
