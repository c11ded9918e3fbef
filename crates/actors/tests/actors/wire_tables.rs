//! The balancer's own NAO joint slots and status codes are the wire's: `ambit-balance`
//! keeps its tables without the schemas, the bus keeps its copies, and these pin them
//! together.

use ambit_balance::{BalanceStatus, RobotModel};
use ambit_schemas::BalanceTelemetry;

#[test]
fn nao_joint_slots_agree_with_the_wire_table() {
    assert_eq!(
        ambit_balance::NAO_JOINT_COUNT,
        ambit_schemas::NAO_JOINT_COUNT
    );
    for (slot, wire) in ambit_balance::NAO_JOINTS
        .iter()
        .zip(&ambit_schemas::NAO_JOINTS)
    {
        assert_eq!((slot.name, slot.mimic), (wire.name, wire.mimic));
    }
    // The wire's limits are the embedded URDF's (a mimic slot has no dof of its own).
    let model = RobotModel::nao_h25().unwrap();
    for wire in ambit_schemas::NAO_JOINTS
        .iter()
        .filter(|j| j.mimic.is_none())
    {
        let d = &model.dofs()[model.dof_index(wire.name).unwrap()];
        assert!(
            (d.lower - wire.lower).abs() < 1e-5 && (d.upper - wire.upper).abs() < 1e-5,
            "{}: [{}, {}] vs [{}, {}]",
            wire.name,
            d.lower,
            d.upper,
            wire.lower,
            wire.upper
        );
    }
}

#[test]
fn balance_status_codes_and_names_are_the_telemetry_ones() {
    let wire = [
        BalanceTelemetry::TRACKING,
        BalanceTelemetry::TASK_LIMITED,
        BalanceTelemetry::FEET_RELAXED,
        BalanceTelemetry::HOLD,
    ];
    for (s, code) in BalanceStatus::ALL.iter().zip(wire) {
        assert_eq!(s.code(), code);
        assert_eq!(BalanceTelemetry::status_name(s.code()), Some(s.as_str()));
    }
    assert_eq!(
        BalanceTelemetry::STATUS_NAMES.len(),
        BalanceStatus::ALL.len()
    );
    assert_eq!(BalanceTelemetry::status_name(4), None);
}
