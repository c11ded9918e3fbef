//! The balance actors on the bus, sim clock: `manifests/hula-hoop.toml` end to end
//! (hula source -> balance.qp -> balance.sim_body) and refusal of bad targets.

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{Actor, ActorError, ClockKind, Context, Manifest, Ports, Pub, Registry};
use ambit_schemas::BalanceTarget;
use serde::Deserialize;

fn run(name: &str, text: &str, reg: &Registry) -> serde_json::Map<String, serde_json::Value> {
    let checked = Manifest::parse(name, text)
        .and_then(|m| m.check(reg))
        .unwrap_or_else(|d| panic!("{d}"));
    let opts = RunOptions {
        clock: Some(ClockKind::Sim),
        ..RunOptions::default()
    };
    launcher::run(&checked, reg, &opts, std::path::Path::new("/x"))
        .unwrap()
        .results
}

#[test]
fn hula_hoop_manifest_meets_the_balance_requirements() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("manifests/hula-hoop.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let r = run("manifests/hula-hoop.toml", &text, &ambit_actors::registry());
    let b = &r["balance"];
    // The body publishes first, so the balancer solves from the second cycle: 249.
    assert_eq!(b["solves"], 249, "{r:?}");
    assert_eq!(b["status_counts"]["hold"], 0);
    assert!(b["min_com_margin_m"].as_f64().unwrap() >= 0.0);
    assert_eq!(b["joint_limit_violations"], 0);
    assert!(b["max_joint_speed_ratio"].as_f64().unwrap() <= 1.0);
    assert!(b["torso_rms_error_m"].as_f64().unwrap() <= 0.002, "{b}");
    assert!(
        b["torso_rms_error_rad"].as_f64().unwrap() <= 0.5f64.to_radians(),
        "{b}"
    );
    assert!(b["solve_ns"]["p50"].as_u64().unwrap() > 0);
    assert_eq!(b["refused_inputs"], 0);
    assert_eq!(r["sim_body"]["limit_violations"], 0);
    // The LfD metrics (paper eq. 7-9, 11) of the torso path against the checkpoint path:
    // the resampled path error is the torso RMS error by another road.
    let l = &b["lfd"];
    let f = |k: &str| l[k].as_f64().unwrap_or_else(|| panic!("{k}: {l}"));
    assert_eq!(l["samples"], 248, "{l}");
    assert!(f("end_point_error_m") <= 0.002, "{l}");
    let rms = b["torso_rms_error_m"].as_f64().unwrap();
    assert!((f("path_rms_error_m") - rms).abs() <= 2e-4, "{l} vs {rms}");
    assert!(f("dtw_cost_m") > 0.0 && f("gmm_mean_log_likelihood").is_finite());
    assert_eq!(l["duration_s"]["robot"], l["duration_s"]["demo"]);
    let arc = |w: &str| l["arc_length_m"][w].as_f64().unwrap();
    assert!(
        (arc("robot") - arc("demo")).abs() <= 0.05 * arc("demo"),
        "{l}"
    );
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Nothing {}

/// Publishes a torso target with a NaN every 5th tick, a valid hold pose otherwise.
struct PoisonTargets {
    out: Pub<BalanceTarget>,
}

impl Actor for PoisonTargets {
    const KIND: &'static str = "test.poison_targets";
    type Config = Nothing;
    fn new(_: Nothing, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            out: ports.publish("out")?,
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let poison = ctx.tick_index() % 5 == 4;
        self.out.publish_with(|m| {
            m.torso_position.x = if poison { f64::NAN } else { 0.0 };
            m.torso_position.z = 0.31;
            m.torso_orientation.w = 1.0;
            // Both feet down where NAO's stance has them (sole-box centres).
            for (f, y) in [(&mut m.left_foot, 0.056), (&mut m.right_foot, -0.056)] {
                f.position.x = 0.0315;
                f.position.y = y;
                f.orientation.w = 1.0;
                f.contact = 1;
            }
        })
    }
}

#[test]
fn non_finite_targets_are_refused_and_counted() {
    let mut reg = ambit_actors::registry();
    reg.register::<PoisonTargets>();
    let text = "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"1s\"\n\
        [[actor]]\nname = \"src\"\nkind = \"test.poison_targets\"\nrate_hz = 50\npublish = { out = \"balance/target\" }\n\
        [[actor]]\nname = \"balancer\"\nkind = \"balance.qp\"\nrate_hz = 50\n\
        subscribe = { target = \"balance/target\", state = { topic = \"robot/joint_state\", feedback = true } }\n\
        publish = { joints = \"robot/joint_targets\" }\n\
        [[actor]]\nname = \"body\"\nkind = \"balance.sim_body\"\nrate_hz = 50\n\
        subscribe = { targets = \"robot/joint_targets\" }\npublish = { state = \"robot/joint_state\" }\n";
    let r = run("poison.toml", text, &reg);
    let b = &r["balance"];
    assert_eq!(b["refused_inputs"], 10, "{b}");
    assert_eq!(b["solves"], 49);
    assert_eq!(b["status_counts"]["hold"], 0);
    assert_eq!(b["joint_limit_violations"], 0);
    assert!(b["min_com_margin_m"].as_f64().unwrap() > 0.0);
}
