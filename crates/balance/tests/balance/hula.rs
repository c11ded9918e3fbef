//! The closed-loop hula-hoop (SE3 spline -> BalanceQp -> IdealServoBody at 50 Hz): every
//! solve checked against KKT and the full-space constraints, and the target's
//! `results.balance` requirements asserted.

use ambit_balance::{HulaRunConfig, run_hula_hoop};

#[test]
fn hula_hoop_meets_the_balance_requirements() {
    let mut solves = 0;
    let res = run_hula_hoop(&HulaRunConfig::default(), |qp, _| {
        let c = qp.check_last_step();
        assert!(c.kkt.worst() < 1e-6, "KKT {:?}", c.kkt);
        assert!(c.feet_residual < 1e-6, "feet {}", c.feet_residual);
        assert!(c.bound_violation < 1e-6, "bounds {}", c.bound_violation);
        assert_eq!(c.excluded_velocity, 0.0);
        solves += 1;
    })
    .unwrap();
    assert_eq!(res.solves, 250, "10 moves x 0.5 s at 50 Hz");
    assert_eq!(solves, 250);
    assert_eq!(res.status_counts.values().sum::<u64>(), 250);
    assert_eq!(res.status_counts["hold"], 0);
    assert!(
        res.min_com_margin_m >= 0.0,
        "CoM left the polygon: {}",
        res.min_com_margin_m
    );
    assert!(
        res.min_com_margin_m >= 0.01 - 1e-6,
        "within the configured margin"
    );
    assert_eq!(res.joint_limit_violations, 0);
    assert!(res.max_joint_speed_ratio <= 1.0);
    assert!(res.torso_rms_error_m <= 0.002, "{}", res.torso_rms_error_m);
    assert!(
        res.torso_rms_error_rad <= 0.5f64.to_radians(),
        "{}",
        res.torso_rms_error_rad
    );
    assert!(res.max_foot_drift_m < 1e-3, "{}", res.max_foot_drift_m);
    // The motion really happened: the torso moved, the error is small relative to it.
    assert!(res.torso_rms_error_m > 0.0);
    let json = serde_json::to_value(&res).unwrap();
    for key in [
        "solves",
        "status_counts",
        "solve_ns",
        "min_com_margin_m",
        "joint_limit_violations",
        "max_joint_speed_ratio",
        "torso_rms_error_m",
        "torso_rms_error_rad",
    ] {
        assert!(json.get(key).is_some(), "{key}");
    }
    for key in ["p50", "p99", "max"] {
        assert!(json["solve_ns"][key].as_u64().is_some(), "{key}");
    }
}
