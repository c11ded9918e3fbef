//! `JointMap`: model dofs <-> the 26 NAO joint slots (the robot's joint arrays).

use super::nao_joints::{NAO_JOINT_COUNT, NAO_JOINTS, nao_joint_index};

use super::error::BalanceError;
use super::model::RobotModel;

/// For each NAO slot, the model dof that drives it (mimic slots follow their master).
#[derive(Debug, Clone)]
pub struct JointMap {
    slot_dof: [usize; NAO_JOINT_COUNT],
    dof_slot: Vec<usize>,
}

impl JointMap {
    /// Maps `model` onto NAO's slots; every slot must be driven by a model dof.
    pub fn new(model: &RobotModel) -> Result<Self, BalanceError> {
        let mut dof_slot = Vec::with_capacity(model.dof_count());
        for d in model.dofs() {
            dof_slot.push(nao_joint_index(&d.name).ok_or_else(|| {
                BalanceError::Config(format!(
                    "joint `{}` is not a NAO joint slot (hint: the balance actors speak NAO's \
                     joint slots; use a NAO URDF)",
                    d.name
                ))
            })?);
        }
        let mut slot_dof = [0; NAO_JOINT_COUNT];
        for (slot, spec) in NAO_JOINTS.iter().enumerate() {
            let master = spec.mimic.map_or(spec.name, |m| NAO_JOINTS[m].name);
            slot_dof[slot] = model.dof_index(master).map_err(|_| {
                BalanceError::Config(format!(
                    "the model has no joint `{master}` for NAO slot {slot}"
                ))
            })?;
        }
        Ok(Self { slot_dof, dof_slot })
    }

    /// Copies slot values (e.g. measured joint positions) into one value per dof.
    pub fn slots_to_dofs(&self, slots: &[f64; NAO_JOINT_COUNT], dofs: &mut [f64]) {
        for (d, &slot) in self.dof_slot.iter().enumerate() {
            dofs[d] = slots[slot];
        }
    }

    /// Writes one value per dof into every slot it drives (mimic slots included).
    pub fn dofs_to_slots(&self, dofs: &[f64], slots: &mut [f64; NAO_JOINT_COUNT]) {
        for (slot, &d) in self.slot_dof.iter().enumerate() {
            slots[slot] = dofs[d];
        }
    }
}
