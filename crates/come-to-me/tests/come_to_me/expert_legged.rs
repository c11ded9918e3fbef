//! The hand-written expert on the legged body: the LIPM walk (with the come-to-me
//! manifests' one-step commit horizon) moves the robot, its leg odometry slips it, the
//! `Referee` judges, and the expert sees the human's true distance and bearing. This is what
//! the walk itself costs against the reference ("optimal") time, with perception and
//! learning taken out; crates/come-to-me/tests/come_to_me/expert.rs is the same expert on the kinematic body.

use ambit_come_to_me::{
    ComeToMeTask, ComeToMeWorld, Condition, CriterionTracker, EpisodeOutcome, ExpertConfig,
    ExpertPolicy, LeggedBody, Observation, Referee, TaskConfig, Visibility, WorldConfig,
};
use ambit_walk::{TimingConfig, WalkConfig};

const EPISODES: u64 = 100;

/// Seed 1's first `EPISODES` episodes; walk segments committed `horizon` ahead.
fn run(horizon: Option<f64>, expert_config: ExpertConfig) -> CriterionTracker {
    let wc = WorldConfig::default();
    let task = ComeToMeTask::new(
        TaskConfig {
            seed: 1,
            ..TaskConfig::default()
        },
        &wc,
    )
    .unwrap();
    let first = task.episode(0).unwrap();
    let walk = WalkConfig {
        timing: TimingConfig {
            commit_horizon: horizon,
            ..TimingConfig::default()
        },
        ..WalkConfig::default()
    };
    let body = LeggedBody::new(&walk, 1.0, wc.body.slip).unwrap();
    let mut world = ComeToMeWorld::with_body(wc, &first, body).unwrap();
    let mut expert =
        ExpertPolicy::new(expert_config, world.limits(), world.accel_limits(), wc.dt_s);
    let mut referee = Referee::new(*task.config(), Condition::Context);
    let mut tracker = CriterionTracker::new(20, 0.9, 50);
    for i in 0..EPISODES {
        // The walk stands where it is, as walk.lipm restarts.
        world.reset(&task.episode(i).unwrap());
        referee.reset();
        expert.reset();
        let outcome: EpisodeOutcome = loop {
            let (d, b) = world.robot_pose().range_bearing(world.human_position());
            let cmd = expert.act(&Observation {
                distance: d,
                bearing: b,
                visibility: Visibility::Visible,
                since_seen_s: 0.0,
                time_s: world.time_s(),
            });
            if let (_, Some(o)) = referee.step(&mut world, cmd).unwrap() {
                break o;
            }
        };
        tracker.push(outcome);
    }
    tracker
}

/// The expert with its yaw gain lowered for the walk's latency (a command reaches the
/// feet about 1 s later; at the default 3 /s the heading loop hunts) and stopping a
/// little earlier for the 0.10 m the walk goes on after a stop.
fn latency_aware() -> ExpertConfig {
    ExpertConfig {
        yaw_gain: 0.5,
        stop_distance_m: 0.3,
        ..ExpertConfig::default()
    }
}

#[test]
fn expert_on_the_lipm_walk_meets_the_criterion_but_pays_for_the_walks_latency() {
    let (r1, rf) = (
        run(Some(0.42), latency_aware()).report(),
        run(None, latency_aware()).report(),
    );
    for r in [&r1, &rf] {
        assert_eq!(r.falls, 0, "{r:?}");
        assert_eq!(r.successes_only, EPISODES, "every episode reached: {r:?}");
    }
    let (t1, tf) = (
        r1.time_to_goal_over_optimal.unwrap(),
        rf.time_to_goal_over_optimal.unwrap(),
    );
    // Measured: 95 of 100 in time at 1.235x optimal (one-step horizon); 93 at 1.279x
    // (full window). The kinematic body gives the default expert about 1.1x.
    assert!(r1.successes >= 95, "{r1:?}");
    assert!((1.2..1.27).contains(&t1), "{t1}");
    assert!(tf > t1 + 0.02, "{tf} vs {t1}");
}

#[test]
fn the_kinematic_bodys_expert_hunts_on_the_walk() {
    // Yaw gain 3 /s against about 1 s of delay: the heading oscillates and the robot
    // rarely stands still facing the human.
    let r = run(Some(0.42), ExpertConfig::default()).report();
    assert!(r.successes < 10, "{r:?}");
    assert!(r.successes_only < 60, "{r:?}");
}
