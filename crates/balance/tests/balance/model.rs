//! NAO H25 model: forward kinematics and CoM against hand-computed poses, Jacobians
//! against central finite differences.

use ambit_balance::{BASE_DOF, Kinematics, RobotModel, SoleRect, SupportPolygon};
use nalgebra::{DMatrix, Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};

fn nao() -> RobotModel {
    RobotModel::nao_h25().expect("embedded NAO URDF loads")
}

fn q_named(m: &RobotModel, pairs: &[(&str, f64)]) -> Vec<f64> {
    let mut q = vec![0.0; m.dof_count()];
    for (n, v) in pairs {
        q[m.dof_index(n).unwrap()] = *v;
    }
    q
}

#[test]
fn file_and_embedded_urdf_agree() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/nao_h25_v50.urdf");
    let a = RobotModel::from_urdf_file(&path).unwrap();
    let b = nao();
    assert_eq!(a.dof_count(), b.dof_count());
    assert_eq!(a.links().len(), b.links().len());
    // 25 dof: head 2, arms 2 x 6 (with hands), legs 11 (RHipYawPitch mimics).
    assert_eq!(a.dof_count(), 25);
    assert!(
        a.dof_index("RHipYawPitch").is_err(),
        "mimic joint is not a dof"
    );
}

#[test]
fn zero_pose_com_is_02975_above_the_sole() {
    let m = nao();
    let mut k = Kinematics::new(&m);
    k.update(&m, &Isometry3::identity(), &vec![0.0; m.dof_count()])
        .unwrap();
    let sole = k.pose(m.link_index("r_sole").unwrap()).translation.vector;
    assert!((sole - Vector3::new(0.0, -0.05, -0.33301)).norm() < 1e-12);
    // Hand computation: sum m_i (p_link + c_i) / M over the 26 massive links = 0.297459 m
    // above the sole (torso frame CoM (0.021179, 0, -0.035551)).
    let c = k.com();
    assert!((c.z - sole.z - 0.297459).abs() < 1e-5, "{}", c.z - sole.z);
    assert!((c.x - 0.021179).abs() < 1e-5, "{}", c.x);
    assert!(c.y.abs() < 1e-9);
}

#[test]
fn bent_knee_leg_matches_planar_hand_computation() {
    // Hip pitch a, knee b, ankle pitch -(a+b): foot flat, sole below the hip at
    // x = -(L1 sin a + L2 sin(a+b)), z = -(L1 cos a + L2 cos(a+b)) - 0.04511.
    let m = nao();
    let (a, b) = (-0.45, 0.9);
    let q = q_named(
        &m,
        &[
            ("LHipPitch", a),
            ("LKneePitch", b),
            ("LAnklePitch", -(a + b)),
        ],
    );
    let mut k = Kinematics::new(&m);
    k.update(&m, &Isometry3::identity(), &q).unwrap();
    let p = k.pose(m.link_index("l_sole").unwrap());
    let (l1, l2) = (0.1, 0.1029);
    let x = -(l1 * f64::sin(a) + l2 * f64::sin(a + b));
    let z = -0.085 - (l1 * f64::cos(a) + l2 * f64::cos(a + b)) - 0.04511;
    assert!((p.translation.vector - Vector3::new(x, 0.05, z)).norm() < 1e-12);
    assert!(
        p.rotation.angle() < 1e-12,
        "sole stays parallel to the torso"
    );
}

fn random_state(m: &RobotModel, seed: u64) -> (Isometry3<f64>, Vec<f64>) {
    let mut s = seed;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let base = Isometry3::from_parts(
        Translation3::new(0.1 * next(), 0.1 * next(), 0.3 + 0.05 * next()),
        UnitQuaternion::from_euler_angles(0.3 * next(), 0.3 * next(), next()),
    );
    let q = m
        .dofs()
        .iter()
        .map(|d| {
            let (lo, hi) = (d.lower.max(-2.0), d.upper.min(2.0));
            lo + (hi - lo) * 0.5 * (next() + 1.0)
        })
        .collect();
    (base, q)
}

/// Pose after moving generalised coordinate `i` by `h` (base: world-frame twist).
fn perturbed(base: &Isometry3<f64>, q: &[f64], i: usize, h: f64) -> (Isometry3<f64>, Vec<f64>) {
    let mut b = *base;
    let mut q = q.to_vec();
    if i < 3 {
        b.translation.vector[i] += h;
    } else if i < 6 {
        let mut w = Vector3::zeros();
        w[i - 3] = h;
        // rotate about the base origin in the world frame
        b.rotation = UnitQuaternion::from_scaled_axis(w) * b.rotation;
    } else {
        q[i - BASE_DOF] += h;
    }
    (b, q)
}

#[test]
fn frame_and_com_jacobians_match_finite_differences() {
    let m = nao();
    let nv = BASE_DOF + m.dof_count();
    let mut k = Kinematics::new(&m);
    let mut kp = Kinematics::new(&m);
    let mut km = Kinematics::new(&m);
    let mut j = DMatrix::zeros(6, nv);
    let mut jc = DMatrix::zeros(3, nv);
    let h = 1e-6;
    for seed in 1..6 {
        let (base, q) = random_state(&m, seed);
        k.update(&m, &base, &q).unwrap();
        k.com_jacobian(&m, &mut jc);
        for frame in [
            "l_sole",
            "r_sole",
            "gaze",
            "l_gripper",
            "r_gripper",
            "torso",
        ] {
            let f = m.link_index(frame).unwrap();
            k.frame_jacobian(&m, f, &mut j);
            for i in 0..nv {
                let (bp, qp) = perturbed(&base, &q, i, h);
                let (bm, qm) = perturbed(&base, &q, i, -h);
                kp.update(&m, &bp, &qp).unwrap();
                km.update(&m, &bm, &qm).unwrap();
                let dp =
                    (kp.pose(f).translation.vector - km.pose(f).translation.vector) / (2.0 * h);
                let dr =
                    (kp.pose(f).rotation * km.pose(f).rotation.inverse()).scaled_axis() / (2.0 * h);
                for r in 0..3 {
                    assert!(
                        (j[(r, i)] - dp[r]).abs() < 1e-6,
                        "{frame} lin col {i}: {} vs {}",
                        j[(r, i)],
                        dp[r]
                    );
                    assert!((j[(3 + r, i)] - dr[r]).abs() < 1e-6, "{frame} ang col {i}");
                }
                if frame == "torso" {
                    let dc = (kp.com() - km.com()) / (2.0 * h);
                    for r in 0..3 {
                        assert!(
                            (jc[(r, i)] - dc[r]).abs() < 1e-6,
                            "com col {i}: {} vs {}",
                            jc[(r, i)],
                            dc[r]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn mimic_column_moves_both_hips() {
    let m = nao();
    let mut k = Kinematics::new(&m);
    k.update(&m, &Isometry3::identity(), &vec![0.0; m.dof_count()])
        .unwrap();
    let mut j = DMatrix::zeros(6, BASE_DOF + m.dof_count());
    k.frame_jacobian(&m, m.link_index("r_sole").unwrap(), &mut j);
    let col = BASE_DOF + m.dof_index("LHipYawPitch").unwrap();
    // Right hip axis (0, 1, 1)/sqrt2 drives the right sole through the mimic.
    assert!((j[(4, col)] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-5);
    assert!((j[(5, col)] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-5);
}

#[test]
fn support_polygon_of_the_zero_pose() {
    let m = nao();
    let mut k = Kinematics::new(&m);
    k.update(&m, &Isometry3::identity(), &vec![0.0; m.dof_count()])
        .unwrap();
    let l = *k.pose(m.link_index("l_sole").unwrap());
    let r = *k.pose(m.link_index("r_sole").unwrap());
    let poly = SupportPolygon::from_soles(&[(l, SoleRect::NAO_LEFT), (r, SoleRect::NAO_RIGHT)]);
    assert_eq!(poly.edge_count(), 4);
    let c = k.com();
    // x in [-0.047, 0.11]: the CoM at x = 0.021179 is 0.068179 from the heel edge.
    let margin = poly.margin(Vector2::new(c.x, c.y));
    assert!((margin - (0.021179 + 0.047)).abs() < 1e-5, "{margin}");
}
