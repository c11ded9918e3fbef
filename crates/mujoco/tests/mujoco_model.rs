//! The MJCF compiled by MuJoCo 3.17.0 against the URDF, the kinematics crate and the
//! reference joint table (feature `mujoco`).
#![cfg(feature = "mujoco")]

mod common;

use ambit_balance::RobotModel;
use ambit_balance::kinematics::Kinematics;
use ambit_mujoco::MujocoError;
use ambit_mujoco::body::{FallConfig, MUJOCO_VERSION, MujocoBody};
use ambit_mujoco::mjcf::{NAO_H25_V50_MJCF, NaoMjcf};
use mujoco_rs::prelude::*;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

fn compiled() -> MjModel {
    assert_eq!(mujoco_rs::mujoco_version(), MUJOCO_VERSION);
    MjModel::from_xml_string(NAO_H25_V50_MJCF).expect("MuJoCo compiles the NAO MJCF")
}

/// MuJoCo's total mass is the URDF's within 1%.
#[test]
fn total_mass_within_one_percent_of_the_urdf() {
    let model = compiled();
    let urdf = RobotModel::nao_h25().unwrap().total_mass();
    let mj = model.totalmass();
    assert!(
        (mj - urdf).abs() <= 0.01 * urdf,
        "MuJoCo {mj} kg vs URDF {urdf} kg"
    );
}

/// At the zero pose MuJoCo's CoM is the kinematics crate's within 2 mm.
#[test]
fn zero_pose_com_within_2mm_of_the_kinematics_crate() {
    let model = compiled();
    let mut data = MjData::new(&model);
    data.forward();
    let torso = model.name_to_id(MjtObjBase::mjOBJ_BODY, "torso").unwrap();
    let mj = data.subtree_com()[torso];
    let base_z = data.xpos()[torso];
    let kin_model = RobotModel::nao_h25().unwrap();
    let mut kin = Kinematics::new(&kin_model);
    let base = Isometry3::from_parts(
        Translation3::new(base_z[0], base_z[1], base_z[2]),
        UnitQuaternion::identity(),
    );
    kin.update(&kin_model, &base, &vec![0.0; kin_model.dof_count()])
        .unwrap();
    let c = kin.com();
    let err = ((mj[0] - c.x).powi(2) + (mj[1] - c.y).powi(2) + (mj[2] - c.z).powi(2)).sqrt();
    assert!(
        err <= 0.002,
        "CoM MuJoCo {mj:?} vs kinematics {c:?}: {err} m"
    );
    // And the soles are on the floor at the zero pose.
    let sole = model.name_to_id(MjtObjBase::mjOBJ_SITE, "l_sole").unwrap();
    assert!(data.site_xpos()[sole][2].abs() < 1e-9);
}

/// Every joint's range and every servo's torque limit in the compiled model equal the
/// reference table; the coupled hip has no motor of its own.
#[test]
fn every_compiled_limit_equals_the_reference_table() {
    let model = compiled();
    for r in common::reference_joints() {
        let j = model
            .name_to_id(MjtObjBase::mjOBJ_JOINT, &r.name)
            .unwrap_or_else(|| panic!("{}", r.name));
        assert_eq!(model.jnt_range()[j], [r.lower, r.upper], "{} range", r.name);
        match model.name_to_id(MjtObjBase::mjOBJ_ACTUATOR, &r.name) {
            Some(a) => {
                assert!(r.mimic.is_none(), "{} is coupled yet has a motor", r.name);
                assert_eq!(
                    model.actuator_forcerange()[a],
                    [-r.effort, r.effort],
                    "{} torque",
                    r.name
                );
                assert_eq!(
                    model.actuator_ctrlrange()[a],
                    [r.lower, r.upper],
                    "{} ctrl",
                    r.name
                );
            }
            None => assert!(r.mimic.is_some(), "{} has no motor", r.name),
        }
    }
    assert_eq!(model.nu(), 25);
    assert_eq!(model.neq(), 1);
    assert_eq!(model.nsensor(), 10);
}

/// A model MuJoCo cannot compile stops with MuJoCo's message and the file.
#[test]
fn a_model_that_fails_to_compile_names_the_file_and_mujocos_message() {
    let bad = NAO_H25_V50_MJCF.replace(
        "<freejoint name=\"root\"/>",
        "<freejoint name=\"root\"/><joint type=\"bogus\"/>",
    );
    let err = MujocoBody::from_xml(
        &bad,
        "robots/broken.xml",
        NaoMjcf::nao_h25().unwrap(),
        FallConfig::default(),
    )
    .err()
    .expect("a bogus joint type does not compile");
    let text = err.to_string();
    assert!(matches!(err, MujocoError::Compile { .. }), "{text}");
    assert!(
        text.contains("robots/broken.xml") && text.contains("bogus"),
        "{text}"
    );
}
