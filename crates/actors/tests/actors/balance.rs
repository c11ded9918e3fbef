//! The balance actors on the bus, sim clock: `manifests/hula-hoop.toml` end to end
//! (hula source -> balance.qp -> balance.sim_body) its `BalanceTelemetry` on the bus, and refusal of bad targets.

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{Actor, ActorError, ClockKind, Context, Manifest, Ports, Pub, Registry, Sub};
use ambit_schemas::{BalanceTarget, BalanceTelemetry};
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

/// Reads the balancer's `BalanceTelemetry` off the bus and reports what it saw.
struct TelemetryProbe {
    telemetry: Sub<BalanceTelemetry>,
    seen: Vec<BalanceTelemetry>,
}

impl Actor for TelemetryProbe {
    const KIND: &'static str = "test.balance_telemetry_probe";
    type Config = Nothing;
    fn new(_: Nothing, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            telemetry: ports.subscribe("telemetry")?,
            seen: Vec::new(),
        })
    }
    fn tick(&mut self, _: &mut Context) -> Result<(), ActorError> {
        self.telemetry.drain(|m| self.seen.push(*m))?;
        Ok(())
    }
    fn results(&self) -> Option<serde_json::Value> {
        let s = &self.seen;
        let n = s.len().max(1) as f64;
        let rms = |f: fn(&BalanceTelemetry) -> f64| {
            (s.iter().map(|m| f(m) * f(m)).sum::<f64>() / n).sqrt()
        };
        Some(serde_json::json!({ "probe": {
            "messages": s.len(),
            "statuses": s.iter().map(|m| m.status).collect::<std::collections::BTreeSet<_>>(),
            "stances": s.iter().map(|m| m.stance).collect::<std::collections::BTreeSet<_>>(),
            "min_solve_ns": s.iter().map(|m| m.solve_ns).min(),
            "min_iterations": s.iter().map(|m| m.iterations).min(),
            "unconstrained": s.iter().filter(|m| m.iterations == 0).count(),
            "min_com_margin_m": s.iter().map(|m| m.com_margin_m).fold(f64::INFINITY, f64::min),
            "max_joint_speed_ratio": s.iter().map(|m| m.max_joint_speed_ratio).fold(0.0, f64::max),
            "torso_rms_error_m": rms(|m| m.torso_error_m),
            "torso_rms_error_rad": rms(|m| m.torso_error_rad),
            "safe_mode": s.iter().any(|m| m.safe_mode != 0),
            "seq_gaps": s.windows(2).filter(|w| w[1].header.seq != w[0].header.seq + 1).count(),
        }}))
    }
}

const PROBE: &str = "\n[[actor]]\nname = \"probe\"\nkind = \"test.balance_telemetry_probe\"\n\
    rate_hz = 50\nsubscribe = { telemetry = \"balance/telemetry\" }\n";

#[test]
fn hula_hoop_manifest_meets_the_balance_requirements() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../manifests/hula-hoop.toml");
    let text = std::fs::read_to_string(&path).unwrap() + PROBE;
    let mut reg = ambit_actors::registry();
    reg.register::<TelemetryProbe>();
    let r = run(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../manifests/hula-hoop.toml"
        ),
        &text,
        &reg,
    );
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

    // The same solves on the bus, one BalanceTelemetry each, and they tell the story the
    // report tells: all tracking in double support, the same margin, speed and error.
    let p = &r["probe"];
    let g = |k: &str| p[k].as_f64().unwrap_or_else(|| panic!("{k}: {p}"));
    assert_eq!(p["messages"], b["solves"], "{p}");
    assert_eq!(p["seq_gaps"], 0, "{p}");
    assert_eq!(
        p["statuses"],
        serde_json::json!([BalanceTelemetry::TRACKING]),
        "{p}"
    );
    assert_eq!(p["stances"], serde_json::json!([0b11]), "{p}");
    assert!(p["min_solve_ns"].as_u64().unwrap() > 0);
    // Standing, no bound binds: every step is the unconstrained minimiser (0 clarabel
    // iterations on the bus), as the report counts.
    assert_eq!(p["unconstrained"], b["unconstrained_solves"], "{p} {b}");
    assert_eq!(b["unconstrained_solves"], b["solves"], "{b}");
    assert_eq!(p["safe_mode"], false);
    assert!(
        g("min_com_margin_m") >= b["min_com_margin_m"].as_f64().unwrap() - 1e-9,
        "{p} {b}"
    );
    assert!(g("min_com_margin_m") > 0.0);
    assert_eq!(
        g("max_joint_speed_ratio"),
        b["max_joint_speed_ratio"].as_f64().unwrap()
    );
    // The report averages over the solves that had a target due (one fewer).
    let close = |a: f64, b: f64| (a - b).abs() <= 0.01 * b;
    assert!(
        close(g("torso_rms_error_m") * (249.0f64 / 248.0).sqrt(), rms),
        "{p} {b}"
    );
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Nothing {}

/// Publishes a bad target every 5th tick (in turn a torso NaN and a left-foot contact
/// code 2, neither swing nor stance), a valid hold pose otherwise.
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
        let k = ctx.tick_index() % 10;
        let (nan, bad_code) = (k == 4, k == 9);
        self.out.publish_with(|m| {
            m.torso_position.x = if nan { f64::NAN } else { 0.0 };
            m.torso_position.z = 0.31;
            m.torso_orientation.w = 1.0;
            // Both feet down where NAO's stance has them (sole-box centres).
            for (f, y) in [(&mut m.left_foot, 0.056), (&mut m.right_foot, -0.056)] {
                f.position.x = 0.0315;
                f.position.y = y;
                f.orientation.w = 1.0;
                f.contact = 1;
            }
            if bad_code {
                m.left_foot.contact = 2;
            }
        })
    }
}

#[test]
fn non_finite_and_unreadable_targets_are_refused_and_counted() {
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
