//! BalanceQp: every solve is checked against the KKT conditions of the problem that was
//! built and against the full-space constraints recomputed from the model (sole
//! Jacobians, joint bounds, CoM), in nominal, unreachable, limit-bound and near-singular
//! situations.

use ambit_balance::stance::{base_from_sole, nao_left_sole_world, nao_stand};
use ambit_balance::{
    BASE_DOF, BalanceConfig, BalanceError, BalanceQp, BalanceStatus, BalanceTarget, FrameTarget,
    FrameTaskConfig, IdealServoBody, Kinematics, RobotBody, RobotModel,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};

const TOL: f64 = 1e-6;

struct Rig {
    model: RobotModel,
    kin: Kinematics,
    body: IdealServoBody,
    qp: BalanceQp,
    sole: usize,
}

impl Rig {
    fn new(config: BalanceConfig, q0: Vec<f64>) -> Self {
        let model = RobotModel::nao_h25().unwrap();
        let mut kin = Kinematics::new(&model);
        let sole = model.link_index("l_sole").unwrap();
        let base = base_from_sole(&model, &mut kin, &q0, sole, &nao_left_sole_world()).unwrap();
        let qp = BalanceQp::new(model.clone(), config, &base, &q0).unwrap();
        let body = IdealServoBody::new(&model, &q0).unwrap();
        Self {
            model,
            kin,
            body,
            qp,
            sole,
        }
    }

    fn base(&mut self) -> Isometry3<f64> {
        let q = self.body.joint_positions().to_vec();
        base_from_sole(
            &self.model,
            &mut self.kin,
            &q,
            self.sole,
            &nao_left_sole_world(),
        )
        .unwrap()
    }

    /// One checked closed-loop step; returns the status.
    fn step(&mut self, target: &BalanceTarget) -> BalanceStatus {
        let base = self.base();
        let q = self.body.joint_positions().to_vec();
        let dt = self.qp.config().dt_s;
        let step = self.qp.solve(&base, &q, target).unwrap().clone();
        assert!(step.velocity.iter().all(|v| v.is_finite()), "NaN velocity");
        let check = self.qp.check_last_step();
        assert!(
            check.kkt.worst() < TOL,
            "KKT {:?} ({:?})",
            check.kkt,
            step.status
        );
        assert!(check.feet_residual < TOL, "feet {}", check.feet_residual);
        assert!(
            check.bound_violation < TOL,
            "bounds {}",
            check.bound_violation
        );
        assert_eq!(check.excluded_velocity, 0.0);
        // Balance first: the predicted CoM never leaves the shrunk polygon (or, if it
        // already was outside, never moves further out).
        let margin = self.qp.config().com_margin_m;
        let need = (step.com_margin_m - margin).min(0.0) + margin - 1e-9;
        assert!(
            step.com_margin_next_m >= need,
            "{} < {need}",
            step.com_margin_next_m
        );
        let r = self.body.command(step.joint_velocities(), dt).unwrap();
        assert_eq!(r.limit_violations, 0);
        assert!(r.max_speed_ratio <= 1.0);
        step.status
    }

    fn com_margin(&mut self) -> f64 {
        let _ = self.base();
        let c = self.kin.com();
        self.qp.support_polygon().margin(Vector2::new(c.x, c.y))
    }
}

fn shifted(pose: &Isometry3<f64>, d: Vector3<f64>, rot: Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(pose.translation.vector + d),
        UnitQuaternion::from_scaled_axis(rot) * pose.rotation,
    )
}

#[test]
fn unreachable_torso_target_gives_the_closest_balanced_motion() {
    let model = RobotModel::nao_h25().unwrap();
    let q0 = nao_stand(&model).unwrap();
    let config = BalanceConfig {
        com_margin_m: 0.045,
        ..BalanceConfig::default()
    };
    let mut rig = Rig::new(config, q0);
    let start = rig.base();
    // 0.3 m forward and 4 cm down: the CoM would leave the support polygon.
    let target = BalanceTarget {
        torso: FrameTarget::hold(shifted(
            &start,
            Vector3::new(0.3, 0.0, -0.04),
            Vector3::zeros(),
        )),
        com: None,
        feet: Vec::new(),
        frames: vec![],
    };
    let mut limited = 0;
    for _ in 0..150 {
        let st = rig.step(&target);
        if st == BalanceStatus::TaskLimited {
            limited += 1;
        }
    }
    assert!(
        limited > 50,
        "the CoM bound should limit the task ({limited})"
    );
    let m = rig.com_margin();
    // The CoM ends at the shrunk boundary (margin 0.045 m), not beyond.
    assert!(m > 0.0449 && m < 0.0455, "final CoM margin {m}");
    // ... helped by the arms swung back to their shoulder-pitch limit (within the margin).
    let sp = rig.model.dof_index("LShoulderPitch").unwrap();
    let up = rig.model.dofs()[sp].upper;
    let q = rig.body.joint_positions()[sp];
    assert!(
        (up - q - rig.qp.config().joint_limit_margin_rad).abs() < 1e-6,
        "{q} vs {up}"
    );
}

fn reaching_rig(q0: Vec<f64>) -> (Rig, BalanceTarget) {
    let config = BalanceConfig {
        frame_tasks: vec![FrameTaskConfig {
            frame: "l_gripper".into(),
            weight_linear: 1.0,
            weight_angular: 0.0,
        }],
        // Screen nothing in advance: limit rows come from the post-solve check.
        limit_screen_rad_s: 0.0,
        limit_slots: 4,
        // Let the reach ask for more than the joints can do.
        max_task_linear_m_s: 10.0,
        ..BalanceConfig::default()
    };
    let mut rig = Rig::new(config, q0);
    let start = rig.base();
    let mut kin = Kinematics::new(&rig.model);
    kin.update(&rig.model, &start, rig.body.joint_positions())
        .unwrap();
    let l = rig.model.link_index("l_gripper").unwrap();
    // Reach 1 m out to the left: far beyond the arm.
    let goal = shifted(kin.pose(l), Vector3::new(0.0, 1.0, 0.0), Vector3::zeros());
    let target = BalanceTarget {
        torso: FrameTarget::hold(start),
        com: None,
        feet: Vec::new(),
        frames: vec![FrameTarget::hold(goal)],
    };
    (rig, target)
}

#[test]
fn joint_limits_bind_and_screened_rows_are_added_when_violated() {
    let model = RobotModel::nao_h25().unwrap();
    let (mut rig, target) = reaching_rig(nao_stand(&model).unwrap());
    let arm: Vec<usize> = [
        "LShoulderPitch",
        "LShoulderRoll",
        "LElbowYaw",
        "LElbowRoll",
        "LWristYaw",
    ]
    .iter()
    .map(|n| model.dof_index(n).unwrap())
    .collect();
    // From rest nothing is screened in; the fast reach exceeds velocity bounds, which
    // the post-solve check must add and re-solve (Rig::step asserts every bound held).
    let mut resolves = 0;
    let mut peak_ratio: f64 = 0.0;
    for _ in 0..30 {
        rig.step(&target);
        let s = rig.qp.last_step();
        resolves += u32::from(s.solves > 1);
        for &j in &arm {
            peak_ratio = peak_ratio.max(s.velocity[BASE_DOF + j].abs() / model.dofs()[j].velocity);
        }
    }
    assert!(
        resolves > 0,
        "some limit must have been added after a violation"
    );
    assert!(
        peak_ratio > 0.97,
        "velocity limits should bind: {peak_ratio}"
    );
}

#[test]
fn near_straight_knees_stay_bounded() {
    let model = RobotModel::nao_h25().unwrap();
    let mut q0 = nao_stand(&model).unwrap();
    for (n, v) in [
        ("LHipPitch", -0.005),
        ("LKneePitch", 0.01),
        ("LAnklePitch", -0.005),
        ("RHipPitch", -0.005),
        ("RKneePitch", 0.01),
        ("RAnklePitch", -0.005),
    ] {
        q0[model.dof_index(n).unwrap()] = v;
    }
    let mut rig = Rig::new(BalanceConfig::default(), q0);
    let start = rig.base();
    // Ask to rise 2 cm (impossible: the legs are straight) and to sway.
    let target = BalanceTarget {
        torso: FrameTarget::hold(shifted(
            &start,
            Vector3::new(0.01, 0.01, 0.02),
            Vector3::new(0.05, 0.0, 0.0),
        )),
        com: None,
        feet: Vec::new(),
        frames: vec![],
    };
    let dofs = rig.model.dofs().to_vec();
    for _ in 0..50 {
        rig.step(&target);
        let v = rig.qp.last_step().velocity.clone();
        for (i, d) in dofs.iter().enumerate() {
            assert!(
                v[BASE_DOF + i].abs() <= d.velocity,
                "{} {}",
                d.name,
                v[BASE_DOF + i]
            );
        }
    }
}

#[test]
fn hold_target_keeps_still_and_bad_targets_are_errors() {
    let model = RobotModel::nao_h25().unwrap();
    let q0 = nao_stand(&model).unwrap();
    let mut rig = Rig::new(BalanceConfig::default(), q0.clone());
    let start = rig.base();
    let hold = BalanceTarget {
        torso: FrameTarget::hold(start),
        com: None,
        feet: Vec::new(),
        frames: vec![],
    };
    for _ in 0..5 {
        assert_eq!(rig.step(&hold), BalanceStatus::Tracking);
    }
    let moved: f64 = rig
        .body
        .joint_positions()
        .iter()
        .zip(&q0)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved < 1e-7, "{moved}");

    let mut bad = hold.clone();
    bad.torso.twist[2] = f64::NAN;
    let q = rig.body.joint_positions().to_vec();
    assert!(matches!(
        rig.qp.solve(&start, &q, &bad),
        Err(BalanceError::NonFinite(_))
    ));
    let extra = BalanceTarget {
        torso: hold.torso,
        com: None,
        feet: Vec::new(),
        frames: vec![hold.torso],
    };
    assert!(matches!(
        rig.qp.solve(&start, &q, &extra),
        Err(BalanceError::Dimension { .. })
    ));
    assert!(rig.qp.solve(&start, &q[..3], &hold).is_err());
}

#[test]
fn config_errors_name_the_field() {
    let model = RobotModel::nao_h25().unwrap();
    let q0 = nao_stand(&model).unwrap();
    let base = Isometry3::identity();
    let bad = BalanceConfig {
        damping_weight: 0.0,
        ..BalanceConfig::default()
    };
    let e = BalanceQp::new(model.clone(), bad, &base, &q0)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("damping_weight"), "{e}");
    let bad = BalanceConfig {
        excluded_joints: vec!["Tail".into()],
        ..BalanceConfig::default()
    };
    let e = BalanceQp::new(model, bad, &base, &q0)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("Tail"), "{e}");
    let unknown = serde_json::from_str::<BalanceConfig>(r#"{"com_margin": 0.1}"#)
        .unwrap_err()
        .to_string();
    assert!(unknown.contains("com_margin"), "{unknown}");
}

#[test]
fn single_support_pulls_the_com_over_the_stance_sole() {
    use ambit_balance::ContactConfig;
    let model = RobotModel::nao_h25().unwrap();
    let q0 = nao_stand(&model).unwrap();
    let left = ContactConfig {
        frame: "l_sole".into(),
        x_min: -0.047,
        x_max: 0.11,
        y_min: -0.038,
        y_max: 0.050,
    };
    let config = BalanceConfig {
        contacts: vec![left],
        ..BalanceConfig::default()
    };
    let mut rig = Rig::new(config, q0);
    assert_eq!(
        rig.qp.problem_size().0,
        23,
        "17 - 6 + 12 unknowns on one sole"
    );
    let start = rig.base();
    let hold = BalanceTarget {
        torso: FrameTarget::hold(start),
        com: None,
        feet: Vec::new(),
        frames: vec![],
    };
    // The CoM starts between the feet, 0.012 m outside the left sole (+0.01 margin).
    assert!(rig.com_margin() < 0.0);
    for _ in 0..60 {
        rig.step(&hold);
    }
    let m = rig.com_margin();
    assert!(
        m > 0.01 - 1e-4,
        "CoM should be over the stance sole: margin {m}"
    );
}
