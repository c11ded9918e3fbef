//! Gait parameters (paper Table I) and the footstep planner's limits.

use ambit_geom::Pose2;
use ambit_walk::gait::{MAX_STEP_THETA, MAX_STEP_X, MAX_STEP_Y, STEP_HEIGHT};
use ambit_walk::{Foot, FootstepPlanner, GaitConfig, GaitParams, VelocityCommand};
use proptest::prelude::*;

fn standing() -> (Pose2, Pose2) {
    (Pose2::new(0.0, 0.05, 0.0), Pose2::new(0.0, -0.05, 0.0))
}

#[test]
fn table_one_defaults_and_fixed_values() {
    let g = GaitParams::default();
    assert_eq!(
        (
            g.max_step_x(),
            g.min_step_x(),
            g.max_step_y(),
            g.max_step_theta()
        ),
        (0.04, -0.04, 0.14, 0.349)
    );
    assert_eq!((g.min_step_period(), g.max_step_period()), (0.42, 0.6));
    assert_eq!(g.step_height(), 0.02);
    assert_eq!((g.torso_wx(), g.torso_wy()), (0.0, 0.0));
    assert_eq!((g.foot_separation(), g.min_foot_separation()), (0.1, 0.088));
}

#[test]
fn every_settable_parameter_accepts_its_range_and_rejects_beyond() {
    type Setter = fn(&mut GaitParams, f64) -> Result<(), ambit_walk::WalkError>;
    let cases: [(&str, f64, f64, Setter); 7] = [
        ("MaxStepX", 0.001, 0.08, GaitParams::set_max_step_x),
        ("MaxStepY", 0.101, 0.16, GaitParams::set_max_step_y),
        ("MaxStepTheta", 0.001, 0.524, GaitParams::set_max_step_theta),
        (
            "MaxStepFrequency",
            0.0,
            1.0,
            GaitParams::set_max_step_frequency,
        ),
        ("StepHeight", 0.005, 0.04, GaitParams::set_step_height),
        ("TorsoWx", -0.122, 0.122, GaitParams::set_torso_wx),
        ("TorsoWy", -0.122, 0.122, GaitParams::set_torso_wy),
    ];
    for (name, lo, hi, set) in cases {
        let mut g = GaitParams::default();
        set(&mut g, lo).unwrap();
        set(&mut g, hi).unwrap();
        for bad in [lo - 1e-6, hi + 1e-6, f64::NAN, f64::INFINITY] {
            let msg = set(&mut g, bad).unwrap_err().to_string();
            assert!(msg.contains(name), "{msg}");
            assert!(msg.contains("Table I"), "{msg}");
        }
    }
    assert_eq!(MAX_STEP_X.max, 0.08);
    assert_eq!(MAX_STEP_Y.min, 0.101);
    assert_eq!(MAX_STEP_THETA.max, 0.524);
    assert_eq!(STEP_HEIGHT.min, 0.005);
}

#[test]
fn config_from_json_uses_naoqi_names_and_rejects_unknown_or_fixed() {
    let c: GaitConfig = serde_json::from_str(r#"{"MaxStepX": 0.06, "StepHeight": 0.03}"#).unwrap();
    let g = GaitParams::try_from(c).unwrap();
    assert_eq!(
        (g.max_step_x(), g.step_height(), g.max_step_y()),
        (0.06, 0.03, 0.14)
    );
    assert!(serde_json::from_str::<GaitConfig>(r#"{"MinStepPeriod": 0.3}"#).is_err());
    let c: GaitConfig = serde_json::from_str(r#"{"MaxStepTheta": 0.6}"#).unwrap();
    let e = GaitParams::try_from(c).unwrap_err().to_string();
    assert!(e.contains("MaxStepTheta") && e.contains("0.524"), "{e}");
}

#[test]
fn default_speed_is_4cm_per_042s() {
    let p = FootstepPlanner::new(GaitParams::default());
    let (l, r) = standing();
    // Ask far beyond the limit: the step is clamped to MaxStepX at MinStepPeriod.
    let cmd = VelocityCommand::new(5.0, 0.0, 0.0);
    let mut steps = [p.next_step(Foot::Left, &r, &cmd); 10];
    p.plan(&l, &r, &cmd, &mut steps);
    let dist = steps[9].pose.x - steps[1].pose.x;
    let time: f64 = steps[2..].iter().map(|s| s.period).sum();
    assert!((dist / time - 0.04 / 0.42).abs() < 1e-12, "{}", dist / time);
    // Halve MaxStepFrequency: period 0.6 - 0.5 * 0.18 = 0.51 s.
    let mut g = GaitParams::default();
    g.set_max_step_frequency(0.5).unwrap();
    assert!((FootstepPlanner::new(g).period(&cmd) - 0.51).abs() < 1e-12);
}

#[test]
fn turning_in_place_turns_about_the_body_centre() {
    let p = FootstepPlanner::new(GaitParams::default());
    let (l, r) = standing();
    let cmd = VelocityCommand::new(0.0, 0.0, 0.3);
    let mut steps = [p.next_step(Foot::Left, &r, &cmd); 2];
    p.plan(&l, &r, &cmd, &mut steps);
    assert_eq!(
        steps[0].foot,
        Foot::Left,
        "left turn leads with the left foot"
    );
    // dθ = 2 · 0.3 rad/s · 0.42 s = 0.252 rad on the leading step, 0 on the trailing.
    assert!((steps[0].relative.theta - 0.252).abs() < 1e-12);
    assert!(steps[1].relative.theta.abs() < 1e-12);
    let (nl, nr) = (steps[0].pose, steps[1].pose);
    assert!(((nl.x + nr.x) / 2.0).abs() < 1e-12 && ((nl.y + nr.y) / 2.0).abs() < 1e-12);
    // Feet parallel at FootSeparation after the pair.
    let rel = nl.between(&nr);
    assert!((rel.y + 0.1).abs() < 1e-12 && rel.x.abs() < 1e-12);
}

#[test]
fn clamp_keeps_the_commanded_direction() {
    let p = FootstepPlanner::new(GaitParams::default());
    // 2 vy T = 0.084 m wants 2.1x the 0.04 m lateral limit; forward 0.042 m is 1.05x.
    let d = p.body_motion(Foot::Left, &VelocityCommand::new(0.1, 0.1, 0.0));
    assert!((d.y - 0.04).abs() < 1e-12);
    assert!(
        (d.x / d.y - 0.5).abs() < 1e-12,
        "direction dx/dy kept at 0.5"
    );
}

fn arb_gait() -> impl Strategy<Value = GaitParams> {
    (
        0.001..=0.08f64,
        0.101..=0.16f64,
        0.001..=0.524f64,
        0.0..=1.0f64,
    )
        .prop_map(|(x, y, t, f)| {
            let mut g = GaitParams::default();
            g.set_max_step_x(x).unwrap();
            g.set_max_step_y(y).unwrap();
            g.set_max_step_theta(t).unwrap();
            g.set_max_step_frequency(f).unwrap();
            g
        })
}

proptest! {
    #![proptest_config(ambit_testkit::proptest_config(200))]

    /// Whatever the command and settings, steps alternate feet and never exceed the
    /// limits, and the feet never come closer than MinFootSeparation.
    #[test]
    fn steps_never_exceed_limits(
        gait in arb_gait(),
        cmds in proptest::collection::vec(
            (-1.0..1.0f64, -1.0..1.0f64, -3.0..3.0f64, 0.0..=1.0f64), 1..12),
    ) {
        let p = FootstepPlanner::new(gait);
        let (mut l, mut r) = standing();
        let mut swing = Foot::Left;
        for (vx, vy, vt, f) in cmds {
            let cmd = VelocityCommand { vx, vy, vtheta: vt, frequency: f };
            let support = if swing == Foot::Left { r } else { l };
            let step = p.next_step(swing, &support, &cmd);
            prop_assert_eq!(step.foot, swing);
            // Recompute the relative pose from the world poses, independently.
            let rel = support.between(&step.pose);
            let lat = swing.sign() * rel.y;
            prop_assert!(rel.x <= gait.max_step_x() + 1e-9 && rel.x >= -0.04 - 1e-9, "x {}", rel.x);
            prop_assert!(lat <= gait.max_step_y() + 1e-9, "y {}", lat);
            prop_assert!(lat >= 0.088 - 1e-9, "feet too close: {}", lat);
            prop_assert!(rel.theta.abs() <= gait.max_step_theta() + 1e-9, "theta {}", rel.theta);
            prop_assert!(step.period >= 0.42 - 1e-12 && step.period <= 0.6 + 1e-12);
            prop_assert!(p.within_limits(swing, &step.relative));
            match swing { Foot::Left => l = step.pose, Foot::Right => r = step.pose }
            swing = swing.other();
        }
    }
}

#[test]
fn walk_config_deserialises_sections_and_rejects_unknown_fields() {
    use ambit_walk::{WalkConfig, WalkEngine};
    let c: WalkConfig = serde_json::from_str(
        r#"{"gait": {"MaxStepX": 0.06}, "preview": {"com_height": 0.28},
            "timing": {"commit_horizon": 0.6}}"#,
    )
    .unwrap();
    let e = WalkEngine::new(&c).unwrap();
    assert_eq!(e.gait().max_step_x(), 0.06);
    assert_eq!(e.preview().config().com_height, 0.28);
    assert_eq!(
        e.preview().config().horizon,
        40,
        "unset fields keep defaults"
    );
    for bad in [
        r#"{"gait": {"MaxStepZ": 0.06}}"#,
        r#"{"preview": {"horizon_s": 0.8}}"#,
        r#"{"walk": {}}"#,
    ] {
        assert!(serde_json::from_str::<WalkConfig>(bad).is_err(), "{bad}");
    }
    let c: WalkConfig = serde_json::from_str(r#"{"gait": {"MaxStepY": 0.2}}"#).unwrap();
    let e = WalkEngine::new(&c).unwrap_err().to_string();
    assert!(e.contains("MaxStepY") && e.contains("0.16"), "{e}");
}
