//! Standing postures and the floating-base pose implied by a sole resting on the ground.

use nalgebra::{Isometry3, Translation3};

use super::error::BalanceError;
use super::kinematics::Kinematics;
use super::model::RobotModel;

/// NAO's crouched stand: knees at 0.7 rad keep the legs away from the straight-knee
/// singularity while keeping them long (a longer leg tilts less for a lateral torso
/// shift, which lowers the torso yaw that fixed feet force during the hula-hoop);
/// feet flat (hip + knee + ankle pitch = 0), arms at the sides. rad, one per dof.
pub fn nao_stand(model: &RobotModel) -> Result<Vec<f64>, BalanceError> {
    let pairs = [
        ("LHipPitch", -0.35),
        ("LKneePitch", 0.7),
        ("LAnklePitch", -0.35),
        ("RHipPitch", -0.35),
        ("RKneePitch", 0.7),
        ("RAnklePitch", -0.35),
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

/// World pose of link `sole` when the world is the robot frame of the stance at `q`:
/// origin on the ground midway between the two soles, x along the first sole's heading,
/// z up. `kin` is scratch.
pub fn sole_in_robot_frame(
    model: &RobotModel,
    kin: &mut Kinematics,
    q: &[f64],
    sole: usize,
    other_sole: usize,
) -> Result<Isometry3<f64>, BalanceError> {
    kin.update(model, &Isometry3::identity(), q)?;
    let a = *kin.pose(sole);
    let b = *kin.pose(other_sole);
    let mid = (a.translation.vector + b.translation.vector) * 0.5;
    let heading = a.rotation * nalgebra::Vector3::x();
    let yaw = heading.y.atan2(heading.x);
    let frame = Isometry3::from_parts(
        Translation3::from(mid),
        nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
    );
    Ok(frame.inverse() * a)
}

/// World pose of the base at joints `q` when the world is the robot frame of the stance
/// at `q` (see [`sole_in_robot_frame`]): where the balancer and the hula-hoop source put
/// the robot on its first posture. `kin` ends at that base pose.
pub fn base_in_robot_frame(
    model: &RobotModel,
    kin: &mut Kinematics,
    q: &[f64],
    sole: usize,
    other_sole: usize,
) -> Result<Isometry3<f64>, BalanceError> {
    let sole_world = sole_in_robot_frame(model, kin, q, sole, other_sole)?;
    base_from_sole(model, kin, q, sole, &sole_world)
}
