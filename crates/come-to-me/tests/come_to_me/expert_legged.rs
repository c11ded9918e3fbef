//! The hand-written expert on the bus version's world: the LIPM walk (with the
//! come-to-me manifests' one-step commit horizon) moves the robot, `LeggedWorld` slips it
//! and referees, and the expert sees the human's true distance and bearing. This is what
//! the walk itself costs against the reference ("optimal") time, with perception and
//! learning taken out; tests/task_expert.rs is the same expert on the kinematic body.

use ambit_come_to_me::{
    ComeToMeTask, ComeToMeWorld, Condition, CriterionTracker, EpisodeOutcome, ExpertConfig,
    ExpertPolicy, LegOdometry, LeggedWorld, Observation, Pose2, TaskConfig, Visibility,
    WalkVelocity, WorldConfig,
};
use ambit_walk::support::wrap_angle;
use ambit_walk::{TimingConfig, VelocityCommand, WalkConfig, WalkEngine};

const EPISODES: u64 = 100;

/// The walk's odometry sample as walk.lipm publishes it: the feet's midpoint, and the
/// CoM velocity in the body frame (the referee's "stopped" test reads it).
fn leg_odometry(engine: &WalkEngine, last: Option<Pose2>, dt: f64) -> LegOdometry {
    let p = engine.body_pose(); // the walk's own Pose2
    let pose = Pose2::new(p.x, p.y, p.theta);
    let v = engine.state().com_velocity;
    let (s, c) = pose.theta.sin_cos();
    let yaw_rate = last.map_or(0.0, |l: Pose2| wrap_angle(pose.theta - l.theta) / dt);
    LegOdometry {
        pose,
        velocity: WalkVelocity::new(c * v[0] + s * v[1], -s * v[0] + c * v[1], yaw_rate),
    }
}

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
    // The kinematic world only for the gait's limits, which the expert respects.
    let kinematic = ComeToMeWorld::new(wc, &first).unwrap();
    let mut expert = ExpertPolicy::new(
        expert_config,
        kinematic.limits(),
        kinematic.accel_limits(),
        wc.dt_s,
    );
    let mut world = LeggedWorld::new(task.clone(), wc, Condition::Context, &first).unwrap();
    let mut engine = WalkEngine::new(&WalkConfig {
        timing: TimingConfig {
            commit_horizon: horizon,
            ..TimingConfig::default()
        },
        ..WalkConfig::default()
    })
    .unwrap();
    let mut tracker = CriterionTracker::new(20, 0.9, 50);
    for i in 0..EPISODES {
        let spec = task.episode(i).unwrap();
        world.reset(&spec);
        expert.reset();
        engine.reset(engine.body_pose()); // standing where it is, as walk.lipm restarts
        let mut last = None;
        let outcome: EpisodeOutcome = loop {
            let (d, b) = world.robot_pose().range_bearing(world.human_position());
            let cmd = expert.act(&Observation {
                distance: d,
                bearing: b,
                visibility: Visibility::Visible,
                since_seen_s: 0.0,
                time_s: world.time_s(),
            });
            let s = *engine
                .tick(&VelocityCommand::new(cmd.vx, cmd.vy, cmd.vtheta))
                .unwrap();
            let leg = leg_odometry(&engine, last, wc.dt_s);
            last = Some(leg.pose);
            if let Some(o) = world.step(Some(leg), s.falling).outcome {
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
