//! Standing postures and the floating-base pose implied by a sole resting on the ground.

use nalgebra::{Isometry3, Translation3};

use super::error::BalanceError;
use super::kinematics::Kinematics;
use super::model::RobotModel;

/// NAO's crouched stand (bent knees keep the legs away from the straight-knee
/// singularity; arms hang at the sides). Joint positions in rad, one per dof.
pub fn nao_stand(model: &RobotModel) -> Result<Vec<f64>, BalanceError> {
    let pairs = [
        ("LHipPitch", -0.45),
        ("LKneePitch", 0.9),
        ("LAnklePitch", -0.45),
        ("RHipPitch", -0.45),
        ("RKneePitch", 0.9),
        ("RAnklePitch", -0.45),
        ("LShoulderPitch", 1.4),
        ("LShoulderRoll", 0.15),
        ("LElbowYaw", -1.2),
        ("LElbowRoll", -0.5),
        ("RShoulderPitch", 1.4),
        ("RShoulderRoll", -0.15),
        ("RElbowYaw", 1.2),
        ("RElbowRoll", 0.5),
    ];
    let mut q = vec![0.0; model.dof_count()];
    for (name, v) in pairs {
        q[model.dof_index(name)?] = v;
    }
    Ok(q)
}

/// World pose of the base such that link `sole` sits at `sole_world`, for joints `q`.
/// `kin` is used as scratch (it ends at the returned base pose).
pub fn base_from_sole(
    model: &RobotModel,
    kin: &mut Kinematics,
    q: &[f64],
    sole: usize,
    sole_world: &Isometry3<f64>,
) -> Result<Isometry3<f64>, BalanceError> {
    kin.update(model, &Isometry3::identity(), q)?;
    let base = sole_world * kin.pose(sole).inverse();
    kin.update(model, &base, q)?;
    Ok(base)
}

/// The sole pose NAO stands on: left sole at (0, 0.05, 0), flat.
pub fn nao_left_sole_world() -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(0.0, 0.05, 0.0), Default::default())
}
