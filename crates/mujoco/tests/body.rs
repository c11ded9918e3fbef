//! The MuJoCo NAO body: standing, a push it survives and one it does not, determinism,
//! bad inputs (feature `mujoco`).
#![cfg(feature = "mujoco")]

use ambit_balance::nao_joints::{NAO_JOINT_COUNT, nao_joint_index};
use ambit_mujoco::body::{FallCause, FallConfig, MujocoBody, raw_stand_steps};

const PERIOD_S: f64 = 0.02;

fn nao() -> MujocoBody {
    MujocoBody::nao(FallConfig::default()).unwrap()
}

fn horizontal(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Holding NAO's stand posture for 60 s: no fall, CoM drift under 5 mm, the feet carry
/// the robot's weight (FSRs and floor agree), the IMU reads gravity, the ZMP is the CoM's
/// ground projection when still.
#[test]
fn stands_60_s_without_falling_or_drifting() {
    let mut body = nao();
    let start = body.observe();
    for _ in 0..(60.0 / PERIOD_S) as usize {
        assert_eq!(
            body.step(PERIOD_S).unwrap(),
            None,
            "fell at t = {}",
            body.time()
        );
    }
    let end = body.observe();
    assert!((end.time_s - 60.0).abs() < 1e-9);
    let drift = horizontal(end.truth.com, start.truth.com);
    assert!(drift <= 0.005, "CoM drifted {drift} m");
    let weight = 5.305354 * 9.81;
    assert!(
        (end.truth.floor_normal_force - weight).abs() < 0.02 * weight,
        "{:?}",
        end.truth
    );
    assert!(
        (end.fsr_total_n - end.truth.floor_normal_force).abs() < 1e-6 * weight,
        "FSRs {} vs floor {}",
        end.fsr_total_n,
        end.truth.floor_normal_force
    );
    for foot in &end.feet {
        assert!(
            foot.normal_force > 0.3 * weight && foot.cop.is_some(),
            "{foot:?}"
        );
    }
    assert!(
        (end.imu.accelerometer[2] - 9.81).abs() < 0.05,
        "{:?}",
        end.imu
    );
    let zmp = end.truth.zmp.unwrap();
    assert!(
        horizontal([zmp[0], zmp[1], 0.0], end.truth.com) < 0.002,
        "ZMP {zmp:?} CoM {:?}",
        end.truth.com
    );
}

/// Pushes `force_n` sideways at the torso for `duration_s` after 1 s of standing, then
/// watches 3 s: the fall, if any.
fn lateral_push(force_n: f64, duration_s: f64) -> Option<FallCause> {
    let mut body = nao();
    for _ in 0..50 {
        body.step(PERIOD_S).unwrap();
    }
    body.set_push([0.0, force_n, 0.0]).unwrap();
    let mut fell = None;
    for _ in 0..(duration_s / PERIOD_S).round() as usize {
        fell = fell.or(body.step(PERIOD_S).unwrap());
    }
    body.clear_push();
    for _ in 0..150 {
        fell = fell.or(body.step(PERIOD_S).unwrap());
    }
    fell
}

/// A 15 N lateral push for 0.1 s (1.5 N s: 0.28 m/s of CoM velocity) is survived; this
/// model falls between 30 and 40 N for 0.1 s, and a rigid NAO tips over its outer sole
/// edge (0.09 m from the CoM, CoM 0.27 m high) above about d sqrt(g/h) = 0.54 m/s, so
/// 15 N is half of what it can take. 60 N (1.1 m/s) is a fall, judged by physics.
#[test]
fn survives_a_15_n_lateral_push_and_falls_under_60_n() {
    assert_eq!(lateral_push(15.0, 0.1), None);
    let fell = lateral_push(60.0, 0.1).expect("a 6 N s push topples NAO");
    assert!(matches!(
        fell,
        FallCause::Tilted(_) | FallCause::Touched(_) | FallCause::TorsoLow(_)
    ));
}

/// Same inputs, bit-identical states: two bodies driven alike, with a push and moving
/// targets.
#[test]
fn same_inputs_give_bit_identical_qpos() {
    let run = || {
        let mut body = nao();
        let mut position = body.observe().position;
        let stiffness = [1.0; NAO_JOINT_COUNT];
        let shoulder = nao_joint_index("LShoulderPitch").unwrap();
        for t in 0..200 {
            position[shoulder] = 1.4 - 0.5 * (t as f64 * 0.05).sin();
            assert!(body.set_targets(&position, &stiffness));
            if t == 50 {
                body.set_push([3.0, 5.0, 0.0]).unwrap();
            }
            if t == 60 {
                body.clear_push();
            }
            body.step(PERIOD_S).unwrap();
        }
        body.qpos()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<u64>>()
    };
    let a = run();
    assert_eq!(a, run());
    // And the moving arm did move the state away from the keyframe.
    let still = nao()
        .qpos()
        .iter()
        .map(|v| v.to_bits())
        .collect::<Vec<u64>>();
    assert_ne!(a, still);
}

/// NaN targets are refused and counted (the previous targets stay); out-of-limit ones
/// are clamped and counted; a period that is not whole time steps is an error.
#[test]
fn bad_targets_are_refused_or_clamped_and_counted() {
    let mut body = nao();
    let mut position = body.observe().position;
    let stiffness = [1.0; NAO_JOINT_COUNT];
    let knee = nao_joint_index("LKneePitch").unwrap();
    position[knee] = f64::NAN;
    assert!(!body.set_targets(&position, &stiffness));
    assert_eq!(body.input_counts().refused_commands, 1);
    position[knee] = 5.0; // past 2.11255
    let mut stiff = stiffness;
    stiff[0] = 1.5;
    assert!(body.set_targets(&position, &stiff));
    let c = body.input_counts();
    assert_eq!((c.clamped_positions, c.clamped_stiffness), (1, 1));
    for _ in 0..25 {
        body.step(PERIOD_S).unwrap();
    }
    let knee_q = body.observe().position[knee];
    assert!(knee_q <= 2.11255 + 0.02, "knee {knee_q}");
    let err = body.step(0.003).unwrap_err();
    assert!(err.to_string().contains("whole number"), "{err}");
    assert!(body.set_push([f64::NAN, 0.0, 0.0]).is_err());
}

/// Reset puts the body back in the keyframe, not fallen.
#[test]
fn reset_returns_to_the_stand_keyframe() {
    let mut body = nao();
    let start: Vec<u64> = body.qpos().iter().map(|v| v.to_bits()).collect();
    body.set_push([0.0, 80.0, 0.0]).unwrap();
    let mut fell = false;
    for _ in 0..100 {
        fell |= body.step(PERIOD_S).unwrap().is_some();
    }
    assert!(fell && body.fallen().is_some());
    body.reset().unwrap();
    assert!(body.fallen().is_none());
    assert_eq!(
        body.qpos()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<u64>>(),
        start
    );
    assert_eq!(body.time(), 0.0);
}

/// Around the physics the body adds nothing: holding the stand targets at stiffness 1 for
/// 2 s gives the torso height of MuJoCo's bare `mj_step` loop, bit for bit.
#[test]
fn the_body_steps_the_physics_as_bare_mujoco_does() {
    let mut body = nao();
    for _ in 0..100 {
        body.step(PERIOD_S).unwrap();
    }
    let raw = raw_stand_steps(1000).unwrap();
    assert_eq!(
        body.observe().truth.base_position[2].to_bits(),
        raw.to_bits()
    );
}
