//! Unit test of `BalanceQp` on the NAO stand.

use super::*;
use crate::stance::{base_from_sole, nao_left_sole_world, nao_stand};
use nalgebra::Translation3;

#[test]
fn torso_forward_step_is_kkt_optimal_and_keeps_feet() {
    let model = RobotModel::nao_h25().unwrap();
    let q = nao_stand(&model).unwrap();
    let mut kin = Kinematics::new(&model);
    let sole = model.link_index("l_sole").unwrap();
    let base = base_from_sole(&model, &mut kin, &q, sole, &nao_left_sole_world()).unwrap();
    let mut qp = BalanceQp::new(model, BalanceConfig::default(), &base, &q).unwrap();
    assert_eq!(qp.problem_size(), (17, COM_ROWS + 6));
    let goal = Isometry3::from_parts(
        Translation3::from(base.translation.vector + nalgebra::Vector3::new(0.002, 0.0, 0.0)),
        base.rotation,
    );
    let target = BalanceTarget {
        torso: FrameTarget::hold(goal),
        com: None,
        feet: Vec::new(),
        frames: vec![],
    };
    let step = qp.solve(&base, &q, &target).unwrap().clone();
    let kkt = qp.last_kkt();
    assert!(kkt.worst() < 1e-6, "{kkt:?}");
    let v = step.velocity.clone();
    // torso moves forward at gain * 2 mm
    assert!((v[0] - 25.0 * 0.002).abs() < 5e-3, "{}", v[0]);
    assert_eq!(step.status, BalanceStatus::Tracking);
    // both soles stay (J_sole nu = drift correction, ~0 here)
    let mut j = DMatrix::zeros(6, v.len());
    for l in ["l_sole", "r_sole"] {
        let li = qp.model().link_index(l).unwrap();
        qp.kinematics().frame_jacobian(qp.model(), li, &mut j);
        assert!((&j * &v).amax() < 1e-9, "{l}: {}", (&j * &v).amax());
    }
}
