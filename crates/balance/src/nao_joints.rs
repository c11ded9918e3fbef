//! NAO H25 V5.0's 26 joint slots: the order in which a NAO speaks its joints (NAOqi,
//! and the robot bridge's joint arrays), 25 DoF plus RHipYawPitch, which mimics
//! LHipYawPitch. The NAO model ([`crate::NAO_H25_V50_URDF`]) names its joints so.

/// Number of NAO joint slots.
pub const NAO_JOINT_COUNT: usize = 26;

/// One NAO joint slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NaoJointSlot {
    /// NAOqi name (`"LHipYawPitch"`), the model's joint name.
    pub name: &'static str,
    /// Slot of the joint this one mimics (RHipYawPitch follows LHipYawPitch).
    pub mimic: Option<usize>,
}

/// The 26 slots in NAO V5.0's order: head, left leg, right leg, left arm, right arm.
#[rustfmt::skip]
pub const NAO_JOINTS: [NaoJointSlot; NAO_JOINT_COUNT] = [
    NaoJointSlot { name: "HeadYaw", mimic: None },
    NaoJointSlot { name: "HeadPitch", mimic: None },
    NaoJointSlot { name: "LHipYawPitch", mimic: None },
    NaoJointSlot { name: "LHipRoll", mimic: None },
    NaoJointSlot { name: "LHipPitch", mimic: None },
    NaoJointSlot { name: "LKneePitch", mimic: None },
    NaoJointSlot { name: "LAnklePitch", mimic: None },
    NaoJointSlot { name: "LAnkleRoll", mimic: None },
    NaoJointSlot { name: "RHipYawPitch", mimic: Some(2) },
    NaoJointSlot { name: "RHipRoll", mimic: None },
    NaoJointSlot { name: "RHipPitch", mimic: None },
    NaoJointSlot { name: "RKneePitch", mimic: None },
    NaoJointSlot { name: "RAnklePitch", mimic: None },
    NaoJointSlot { name: "RAnkleRoll", mimic: None },
    NaoJointSlot { name: "LShoulderPitch", mimic: None },
    NaoJointSlot { name: "LShoulderRoll", mimic: None },
    NaoJointSlot { name: "LElbowYaw", mimic: None },
    NaoJointSlot { name: "LElbowRoll", mimic: None },
    NaoJointSlot { name: "LWristYaw", mimic: None },
    NaoJointSlot { name: "LHand", mimic: None },
    NaoJointSlot { name: "RShoulderPitch", mimic: None },
    NaoJointSlot { name: "RShoulderRoll", mimic: None },
    NaoJointSlot { name: "RElbowYaw", mimic: None },
    NaoJointSlot { name: "RElbowRoll", mimic: None },
    NaoJointSlot { name: "RWristYaw", mimic: None },
    NaoJointSlot { name: "RHand", mimic: None },
];

/// The slot of a joint by NAOqi name, `None` if unknown.
pub fn nao_joint_index(name: &str) -> Option<usize> {
    NAO_JOINTS.iter().position(|j| j.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RobotModel;

    /// The embedded NAO model drives every slot, and every model joint is a slot.
    #[test]
    fn the_nao_model_speaks_the_slots() {
        let model = RobotModel::nao_h25().unwrap();
        for d in model.dofs() {
            assert!(nao_joint_index(&d.name).is_some(), "{}", d.name);
        }
        for slot in &NAO_JOINTS {
            let master = slot.mimic.map_or(slot.name, |m| NAO_JOINTS[m].name);
            assert!(model.dof_index(master).is_ok(), "{master}");
        }
        assert_eq!(nao_joint_index("RHipYawPitch"), Some(8));
        assert_eq!(NAO_JOINTS[8].mimic, Some(2));
    }
}
