//! The come-to-me task against hand-computed cases: success edge cases, the reference
//! time, determinism, reward, criterion; and the quiet world the world tests share
//! (sensing: `world_sensing`).

use ambit_come_to_me::{
    ComeToMeTask, ComeToMeWorld, Condition, EpisodeRun, EpisodeSpec, ExpertConfig, ExpertPolicy,
    HumanWalk, PathTrace, Pose2, Referee, SimHuman, TaskConfig, WalkVelocity, WorldConfig,
    run_episode, run_episode_traced,
};
use std::f64::consts::PI;

/// A world without noise, slip, missed detections or dropouts.
pub(super) fn quiet() -> WorldConfig {
    let mut wc = WorldConfig::default();
    let s = &mut wc.body.slip;
    s.scale_bias_sd = 0.0;
    s.yaw_bias_sd_per_m = 0.0;
    s.turn_scale_bias_sd = 0.0;
    s.position_rw = 0.0;
    s.yaw_rw = 0.0;
    wc.head_camera.bearing_sd_rad = 0.0;
    wc.head_camera.range_sd_frac = 0.0;
    wc.head_camera.detection_prob = 1.0;
    wc.kinect.robot_sigma = 0.0;
    wc.kinect.robot_yaw_sigma = 0.0;
    wc.kinect.human_sigma = 0.0;
    wc.kinect.dropout_start_prob = 0.0;
    wc
}

/// The referee's success predicate on the world's true state.
pub(super) fn reached(task: &ComeToMeTask, w: &ComeToMeWorld) -> bool {
    Referee::new(*task.config(), Condition::Context).reached(
        &w.robot_pose(),
        w.human_position(),
        w.body_velocity(),
        w.fallen(),
    )
}

pub(super) fn static_spec(task: &ComeToMeTask, robot: Pose2, human: [f64; 2]) -> EpisodeSpec {
    task.custom_episode(
        0,
        7,
        robot,
        SimHuman {
            start: human,
            walk: None,
        },
    )
}

/// A robot at (2, 0) facing +x, well inside the Kinect's view (Kinect at the origin).
pub(super) fn at(x: f64, y: f64, th: f64) -> Pose2 {
    Pose2::new(x, y, th)
}

pub(super) fn polar(from: Pose2, d: f64, bearing_deg: f64) -> [f64; 2] {
    let b = bearing_deg.to_radians();
    from.to_parent([d * b.cos(), d * b.sin()])
}

#[test]
fn success_edge_cases_hand_computed() {
    let wc = quiet();
    let task = ComeToMeTask::new(TaskConfig::default(), &wc).unwrap();
    let robot = at(2.0, 0.0, 0.0);
    let world =
        |human: [f64; 2]| ComeToMeWorld::new(wc, &static_spec(&task, robot, human)).unwrap();
    assert!(reached(&task, &world(polar(robot, 0.34, 0.0))));
    assert!(!reached(&task, &world(polar(robot, 0.36, 0.0))));
    assert!(reached(&task, &world(polar(robot, 0.30, 19.0))));
    assert!(!reached(&task, &world(polar(robot, 0.30, -21.0))));
    // Moving is not stopped: within reach but walking past.
    let mut w = world(polar(robot, 0.30, 0.0));
    for _ in 0..5 {
        w.step(WalkVelocity::new(0.0, 0.0, 0.4));
    }
    assert!(w.body_velocity().vtheta > 0.05 && !reached(&task, &w));
    // Fallen is not reached: run at the human, then reverse hard.
    let mut w = world(polar(robot, 0.30, 0.0));
    for _ in 0..30 {
        w.step(WalkVelocity::new(-1.0, 0.0, 0.0));
    }
    let mut k = 0;
    while !w.fallen() && k < 50 {
        w.step(WalkVelocity::new(1.0, 0.0, 0.0));
        k += 1;
    }
    assert!(w.fallen());
    assert!(!reached(&task, &w));
    // A stop policy next to the human succeeds on the first step; its time limit is
    // the 2 s slack (optimal 0).
    let mut w = world(polar(robot, 0.30, 0.0));
    let o = run_episode(&mut w, &task, Condition::NoContext, &mut |_| {
        WalkVelocity::STOP
    });
    assert!(o.success() && o.success_only(), "{o:?}");
    assert_eq!(o.steps, 1);
    assert_eq!(o.optimal_s, 0.0);
    assert_eq!(o.time_limit_s, 2.0);
    // Late: same outcome past the limit is success-only; a fall is neither.
    let late = ambit_come_to_me::EpisodeOutcome { time_s: 2.02, ..o };
    assert!(!late.success() && late.success_only());
    let at_limit = ambit_come_to_me::EpisodeOutcome { time_s: 2.0, ..o };
    assert!(at_limit.success());
    let fell = ambit_come_to_me::EpisodeOutcome {
        termination: ambit_come_to_me::Termination::Fell,
        ..o
    };
    assert!(!fell.success() && !fell.success_only() && fell.fell());
    // The external fall hook ends the episode as a fall on the next step.
    let mut w = world(polar(robot, 2.0, 0.0));
    let mut run = EpisodeRun::begin(&mut w, &task, Condition::Context);
    run.step(WalkVelocity::new(1.0, 0.0, 0.0));
    run.fall();
    let t = run.step(WalkVelocity::new(1.0, 0.0, 0.0));
    let o = t.outcome.expect("a fall ends the episode");
    assert!(o.fell() && o.steps == 2, "{o:?}");
    assert!((t.reward - (-task.config().reward.fall_penalty - 0.01)).abs() < 1e-9);
    // A robot that never moves, human out of reach: timeout at 60 s.
    let mut w = world(polar(robot, 2.0, 90.0));
    let o = run_episode(&mut w, &task, Condition::Context, &mut |_| {
        WalkVelocity::STOP
    });
    assert_eq!(o.termination, ambit_come_to_me::Termination::Timeout);
    assert!((o.time_s - 60.0).abs() < 1e-9 && o.steps == 3000);
}

#[test]
fn optimal_time_hand_computed_and_achievable() {
    // Table I: vx = 0.04 / 0.42, yaw = 0.349 / (2 * 0.42); one step (0.42 s) to full
    // speed. Human 2 m to the left: turn pi/2, then walk 2 - 0.35 = 1.65 m.
    let (v, w) = (0.04 / 0.42, 0.349 / 0.84);
    let turn = (PI / 2.0) / w + 0.42; // ramp angle w * 0.42 = 0.17 rad < pi/2
    let walk = 1.65 / v + 0.42; // ramp distance v * 0.42 = 0.04 m < 1.65 m
    let expect = turn + walk; // 4.2007 + 17.745 = 21.9457 s
    assert!((expect - 21.9457).abs() < 1e-3);
    let wc = quiet();
    let task = ComeToMeTask::new(TaskConfig::default(), &wc).unwrap();
    let robot = at(2.0, -1.0, 0.0);
    let spec = static_spec(&task, robot, polar(robot, 2.0, 90.0));
    assert!((spec.optimal_s - expect).abs() < 1e-9, "{}", spec.optimal_s);
    assert!((spec.time_limit_s - (1.5 * expect + 2.0)).abs() < 1e-9);

    // A clairvoyant controller on the noise-free world doing exactly turn-then-walk
    // at the limits arrives within a few ticks of the formula.
    let mut world = ComeToMeWorld::new(wc, &spec).unwrap();
    let mut run = EpisodeRun::begin(&mut world, &task, Condition::Context);
    let (a_yaw, a_x) = (w / 0.42, v / 0.42);
    let mut phase_turn = true;
    let outcome = loop {
        let wd = run.world();
        let (d, b) = wd.robot_pose().range_bearing(wd.human_position());
        let vel = wd.body_velocity();
        let cmd = if phase_turn {
            // Brake when the remaining angle equals the braking angle w^2 / 2a.
            if b.abs() <= vel.vtheta * vel.vtheta / (2.0 * a_yaw) + 1e-4 {
                if vel.vtheta.abs() < 1e-9 {
                    phase_turn = false;
                }
                WalkVelocity::STOP
            } else {
                WalkVelocity::new(0.0, 0.0, w)
            }
        } else if d - 0.35 <= vel.vx * vel.vx / (2.0 * a_x) + 1e-4 {
            WalkVelocity::STOP
        } else {
            WalkVelocity::new(v, 0.0, 0.0)
        };
        if let Some(o) = run.step(cmd).outcome {
            break o;
        }
    };
    assert!(outcome.success(), "{outcome:?}");
    assert!(
        (outcome.time_s - expect).abs() < 0.15,
        "simulated {} vs reference {expect}",
        outcome.time_s
    );
}

#[test]
fn episodes_are_deterministic_and_cover_the_spec() {
    let wc = WorldConfig::default();
    let task = ComeToMeTask::new(
        TaskConfig {
            seed: 11,
            ..TaskConfig::default()
        },
        &wc,
    )
    .unwrap();
    let other = ComeToMeTask::new(
        TaskConfig {
            seed: 12,
            ..TaskConfig::default()
        },
        &wc,
    )
    .unwrap();
    let mut moving = 0;
    for i in 0..100 {
        let s = task.episode(i).unwrap();
        assert_eq!(s, task.episode(i).unwrap());
        assert_ne!(s, other.episode(i).unwrap());
        let (d, _) = s.robot_start.range_bearing(s.human.start);
        assert!((1.0..=4.0).contains(&d), "episode {i}: {d} m");
        assert!(wc.kinect.in_view(s.robot_start.position()) && wc.kinect.in_view(s.human.start));
        if let Some(HumanWalk { goal, speed, .. }) = s.human.walk {
            moving += 1;
            assert!(wc.kinect.in_view(goal) && (0.2..=0.4).contains(&speed));
        }
        assert!(s.optimal_s > 0.0 && s.time_limit_s <= 60.0);
    }
    assert_eq!(moving, 50);

    // Same seed, same policy: identical paths and outcomes, in both conditions.
    let spec = task.episode(3).unwrap();
    assert!(spec.moving_human());
    let mut world = ComeToMeWorld::new(wc, &spec).unwrap();
    let mut expert = ExpertPolicy::new(
        ExpertConfig::default(),
        world.limits(),
        world.accel_limits(),
        wc.dt_s,
    );
    for c in Condition::BOTH {
        let mut runs = Vec::new();
        for _ in 0..2 {
            world.reset(&spec);
            expert.reset();
            let mut trace = PathTrace::with_capacity(3001);
            let cap = trace.samples.capacity();
            let o = run_episode_traced(
                &mut world,
                &task,
                c,
                &mut |ob| expert.act(ob),
                Some(&mut trace),
            );
            assert_eq!(trace.samples.capacity(), cap, "the trace must not grow");
            assert_eq!(trace.samples.len() as u64, o.steps + 1);
            runs.push((o, trace.samples));
        }
        assert_eq!(runs[0], runs[1], "{c:?}");
    }
    // The world does not depend on the condition: an open-loop command sequence gives
    // the same truth whichever observation is read.
    let mut truths = Vec::new();
    for c in Condition::BOTH {
        world.reset(&spec);
        let mut k = 0u32;
        let mut trace = PathTrace::with_capacity(3001);
        run_episode_traced(
            &mut world,
            &task,
            c,
            &mut |_| {
                k += 1;
                WalkVelocity::new(0.05, 0.0, if k < 200 { 0.3 } else { -0.1 })
            },
            Some(&mut trace),
        );
        truths.push(
            trace
                .samples
                .iter()
                .map(|s| (s.robot, s.human))
                .collect::<Vec<_>>(),
        );
    }
    assert_eq!(truths[0], truths[1]);
    // The world owns no heap memory, so stepping it cannot grow any.
    assert!(!std::mem::needs_drop::<ComeToMeWorld>());
}

#[test]
fn return_telescopes_for_a_static_human() {
    let wc = quiet();
    let task = ComeToMeTask::new(TaskConfig::default(), &wc).unwrap();
    let robot = at(2.0, 0.0, 0.3);
    let spec = static_spec(&task, robot, [3.5, 1.0]);
    let mut world = ComeToMeWorld::new(wc, &spec).unwrap();
    let (d0, b0) = robot.range_bearing([3.5, 1.0]);
    let mut expert = ExpertPolicy::new(
        ExpertConfig::default(),
        world.limits(),
        world.accel_limits(),
        wc.dt_s,
    );
    let o = run_episode(&mut world, &task, Condition::NoContext, &mut |ob| {
        expert.act(ob)
    });
    assert!(o.success(), "{o:?}");
    let r = task.config().reward;
    let expect = r.progress_per_m * (d0 - o.final_distance_m)
        + r.facing_per_rad * (b0.abs() - o.final_bearing_rad.abs())
        - r.time_per_s * o.time_s
        + r.success_bonus;
    assert!(
        (o.return_sum - expect).abs() < 1e-9,
        "{} vs {expect}",
        o.return_sum
    );
}
