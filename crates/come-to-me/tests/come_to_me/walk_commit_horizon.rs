//! The come-to-me manifests commit walk segments one step period ahead instead of the
//! whole preview window: commands reach the feet sooner, and the ZMP still stays inside
//! the support polygon under the learner's switching between its actions.

use ambit_come_to_me::GaitLimits;
use ambit_come_to_me::learn_setup::come_to_me_actions;
use ambit_walk::{SupportPhase, TimingConfig, VelocityCommand, WalkConfig, WalkEngine};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The config of the come-to-me manifest's actor of `kind`.
fn actor_config(text: &str, kind: &str) -> toml::Value {
    let doc: toml::Table = toml::from_str(text).unwrap();
    doc["actor"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["kind"].as_str() == Some(kind))
        .unwrap_or_else(|| panic!("a {kind} actor"))["config"]
        .clone()
}

/// The walk actor's `timing.commit_horizon` in a come-to-me manifest (s).
fn manifest_horizon(text: &str) -> f64 {
    actor_config(text, "walk.lipm")["timing"]["commit_horizon"]
        .as_float()
        .expect("walk config sets timing.commit_horizon")
}

/// The learner's candidate actions at the default gait, `[j][vx, vtheta]`.
fn actions() -> Vec<[f64; 2]> {
    come_to_me_actions(&GaitLimits::default().velocity_limits())
        .chunks(2)
        .map(|a| [a[0], a[1]])
        .collect()
}

#[test]
fn both_manifests_list_the_learners_actions() {
    for text in [
        include_str!("../../../../manifests/come-to-me.toml"),
        include_str!("../../../../manifests/come-to-me-no-context.toml"),
    ] {
        let listed: Vec<[f64; 2]> = actor_config(text, "task.fql")["actions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| [a[0].as_float().unwrap(), a[1].as_float().unwrap()])
            .collect();
        assert_eq!(listed.len(), actions().len());
        for (m, a) in listed.iter().zip(actions()) {
            assert!(
                (m[0] - a[0]).abs() < 1e-12 && (m[1] - a[1]).abs() < 1e-12,
                "{m:?} vs {a:?}"
            );
        }
    }
}

fn engine(horizon: Option<f64>) -> WalkEngine {
    WalkEngine::new(&WalkConfig {
        timing: TimingConfig {
            commit_horizon: horizon,
            ..TimingConfig::default()
        },
        ..WalkConfig::default()
    })
    .unwrap()
}

/// Lift-off time of the first step from standing (s), and how far the body goes after
/// a stop command given after 10 s of full-speed walking (m).
fn start_and_stop(horizon: Option<f64>) -> (f64, f64) {
    let mut e = engine(horizon);
    let go = VelocityCommand::new(0.04 / 0.42, 0.0, 0.0);
    let mut lift_off = None;
    for _ in 0..500 {
        let s = e.tick(&go).unwrap();
        if lift_off.is_none() && s.phase != SupportPhase::Double {
            lift_off = Some(s.time_s);
        }
    }
    let x0 = e.body_pose().x;
    for _ in 0..200 {
        e.tick(&VelocityCommand::default()).unwrap();
    }
    assert!(e.is_standing());
    (lift_off.unwrap(), e.body_pose().x - x0)
}

#[test]
fn both_manifests_commit_one_step_ahead() {
    let step = 0.42; // MinStepPeriod: a step at full frequency
    for text in [
        include_str!("../../../../manifests/come-to-me.toml"),
        include_str!("../../../../manifests/come-to-me-no-context.toml"),
    ] {
        assert_eq!(manifest_horizon(text), step);
    }
}

#[test]
fn one_step_horizon_reacts_sooner_than_the_full_window() {
    let h = manifest_horizon(include_str!("../../../../manifests/come-to-me.toml"));
    let (lift_full, over_full) = start_and_stop(None);
    let (lift, over) = start_and_stop(Some(h));
    // Full window: 0.8 s preview + 0.4 s start double support; one step: 0.42 + 0.4 s.
    assert!((lift_full - 1.2).abs() < 0.021, "{lift_full}");
    assert!((lift - 0.82).abs() < 0.021, "{lift}");
    // After a stop the committed steps still walk: 3.5 steps of 0.04 m vs 2.5.
    assert!((over_full - 0.14).abs() < 0.005, "{over_full}");
    assert!((over - 0.10).abs() < 0.005, "{over}");
}

#[test]
fn learner_like_switching_keeps_the_zmp_inside() {
    let h = manifest_horizon(include_str!("../../../../manifests/come-to-me.toml"));
    let actions = actions();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut e = engine(Some(h));
    let mut min_margin = f64::INFINITY;
    // The learner decides every 10 ticks (0.2 s); no slew, so harsher than the bus.
    for _ in 0..3000 {
        let a = actions[rng.random_range(0..actions.len())];
        for _ in 0..10 {
            let s = e.tick(&VelocityCommand::new(a[0], 0.0, a[1])).unwrap();
            assert!(!s.falling, "ZMP left the support polygon at {} s", s.time_s);
            min_margin = min_margin.min(s.support_margin);
        }
    }
    assert!(min_margin > 0.005, "min margin {min_margin} m");
}
