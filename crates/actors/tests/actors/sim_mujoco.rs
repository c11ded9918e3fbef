//! `sim.mujoco` on the bus (feature `mujoco`): manifests/stand-mujoco.toml stands 60 s
//! and takes its push; two runs give identical results.

use ambit_runtime::ClockKind;
use ambit_runtime::launcher::RunOptions;

const STAND: &str = include_str!("../../../../manifests/stand-mujoco.toml");

fn run(text: &str) -> serde_json::Value {
    let opts = RunOptions {
        clock: Some(ClockKind::Sim),
        ..RunOptions::default()
    };
    let report =
        ambit_testkit::run_manifest("stand-mujoco.toml", text, &ambit_actors::registry(), &opts)
            .unwrap();
    report.results["mujoco"].clone()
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
