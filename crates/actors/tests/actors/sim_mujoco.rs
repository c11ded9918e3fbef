//! `sim.mujoco` on the bus (feature `mujoco`): manifests/stand-mujoco.toml stands 60 s
//! and takes its push; two runs give identical results. manifests/hula-hoop-mujoco.toml
//! does the hula-hoop through the closed-loop balancer without a fall, its torso error
//! bounded by the kinematic run's (manifests/hula-hoop.toml).

use ambit_runtime::ClockKind;
use ambit_runtime::launcher::RunOptions;

const STAND: &str = include_str!("../../../../manifests/stand-mujoco.toml");
const HULA_MUJOCO: &str = include_str!("../../../../manifests/hula-hoop-mujoco.toml");
const HULA_KINEMATIC: &str = include_str!("../../../../manifests/hula-hoop.toml");

fn results(name: &str, text: &str) -> serde_json::Map<String, serde_json::Value> {
    let opts = RunOptions {
        clock: Some(ClockKind::Sim),
        ..RunOptions::default()
    };
    ambit_testkit::run_manifest(name, text, &ambit_actors::registry(), &opts)
        .unwrap()
        .results
}

fn run(text: &str) -> serde_json::Value {
    results("stand-mujoco.toml", text)["mujoco"].clone()
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// 60 s standing with a 15 N x 0.1 s lateral push at 30 s: 0 falls, CoM drift <= 5 mm
/// at the end; the same manifest twice gives identical results.
#[test]
fn stand_mujoco_manifest_stands_60_s_and_survives_its_push() {
    let r = run(STAND);
    assert_eq!(r["falls"], 0, "{r}");
    assert!((f(&r["sim_time_s"]) - 60.0).abs() < 1e-6, "{r}");
    assert!(f(&r["com_drift_m"]) <= 0.005, "{r}");
    assert!((f(&r["push"]["impulse_n_s"]) - 1.5).abs() < 1e-9, "{r}");
    assert_eq!(r["refused_commands"], 0);
    assert_eq!(r, run(STAND), "a second run differs");
}

/// The same graph with a 60 N push (6 N s) falls, and says when and why.
#[test]
fn a_push_past_what_nao_takes_is_a_fall() {
    let text = STAND
        .replace("force_n = [0.0, 15.0, 0.0]", "force_n = [0.0, 60.0, 0.0]")
        .replace("\"60s\"", "\"33s\"");
    let r = run(&text);
    assert_eq!(r["falls"], 1, "{r}");
    let t = f(&r["first_fall_s"]);
    assert!((30.0..33.0).contains(&t), "{r}");
}

/// The hula-hoop on physics (seed 1, the manifest as shipped): the whole path (5 s, and
/// 1 s held) without a fall, every solve tracking, the balancer's loop closed on the IMU
/// and the measured joints; the torso's RMS error, measured by the balancer and against
/// the simulator's truth, within 3x the kinematic run's (1.7 mm / 0.0086 rad there; the
/// servos' lag and sag account for the rest; 3.4 mm / 0.0145 rad measured on physics).
#[test]
fn hula_hoop_on_mujoco_does_not_fall_and_tracks_within_3x_the_kinematic_run() {
    let kin = results("hula-hoop.toml", HULA_KINEMATIC)["balance"].clone();
    let r = results("hula-hoop-mujoco.toml", HULA_MUJOCO);
    let (b, m) = (&r["balance"], &r["mujoco"]);
    let c = &b["closed_loop"];
    assert_eq!(m["falls"], 0, "{m}");
    assert!((f(&m["sim_time_s"]) - 6.0).abs() < 1e-6, "{m}");
    assert_eq!(b["solve_errors"], 0, "{b}");
    assert_eq!(b["status_counts"]["tracking"], b["solves"], "{b}");
    assert_eq!(c["imu_periods"], b["solves"], "{c}");
    assert!(f(&c["truth_samples"]) >= 290.0, "{c}");
    let (kin_m, kin_rad) = (f(&kin["torso_rms_error_m"]), f(&kin["torso_rms_error_rad"]));
    assert!(kin_m > 0.0 && kin_rad > 0.0, "{kin}");
    for (m_err, rad_err) in [
        (&b["torso_rms_error_m"], &b["torso_rms_error_rad"]),
        (
            &c["truth_torso_rms_error_m"],
            &c["truth_torso_rms_error_rad"],
        ),
    ] {
        assert!(f(m_err) <= 3.0 * kin_m, "{m_err} m vs kinematic {kin_m} m");
        assert!(
            f(rad_err) <= 3.0 * kin_rad,
            "{rad_err} rad vs kinematic {kin_rad} rad"
        );
    }
}
