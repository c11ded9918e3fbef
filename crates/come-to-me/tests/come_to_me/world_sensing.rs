//! The come-to-me world's sensing against hand-computed cases: the head camera's FOV,
//! the Kinect's view, latency and its compensation, dropouts, the robot's own camera,
//! odometry drift.

use super::world::{at, polar, quiet, static_spec};
use ambit_come_to_me::head_camera::HeadCameraConfig;
use ambit_come_to_me::{
    ComeToMeTask, ComeToMeWorld, Condition, SimHuman, TaskConfig, Visibility, WalkVelocity,
    WorldConfig,
};
use ambit_geom::delay_line::DelayLine;
use ambit_perception::kinect_planar::PlanarKinectConfig;
use std::f64::consts::PI;

#[test]
fn head_camera_fov_hand_computed() {
    let cam = HeadCameraConfig::default(); // 60.97 deg: half 30.485 deg, 5 m
    let r = at(1.0, 1.0, PI / 2.0);
    assert!(cam.in_view(&r, polar(r, 2.0, 30.0)));
    assert!(cam.in_view(&r, polar(r, 2.0, -30.4)));
    assert!(!cam.in_view(&r, polar(r, 2.0, 30.6)));
    assert!(!cam.in_view(&r, polar(r, 2.0, -31.0)));
    assert!(!cam.in_view(&r, polar(r, 2.0, 180.0)));
    assert!(cam.in_view(&r, polar(r, 4.99, 0.0)));
    assert!(!cam.in_view(&r, polar(r, 5.01, 0.0)));
    // The same through the world: seen at 25 deg, not at 40 deg (noise-free).
    let wc = quiet();
    let task = ComeToMeTask::new(TaskConfig::default(), &wc).unwrap();
    let robot = at(2.0, 0.0, 0.0);
    let w = ComeToMeWorld::new(wc, &static_spec(&task, robot, polar(robot, 2.0, 25.0))).unwrap();
    let o = w.observation(Condition::NoContext);
    assert_eq!(o.visibility, Visibility::Visible);
    assert!((o.bearing - 25f64.to_radians()).abs() < 1e-12 && (o.distance - 2.0).abs() < 1e-12);
    let w = ComeToMeWorld::new(wc, &static_spec(&task, robot, polar(robot, 2.0, 40.0))).unwrap();
    assert_eq!(
        w.observation(Condition::NoContext).visibility,
        Visibility::NeverSeen
    );
}

#[test]
fn kinect_view_hand_computed() {
    let k = PlanarKinectConfig::default(); // at the origin facing +x, 70 deg, 0.5-4.5 m
    let p = |d: f64, deg: f64| [d * deg.to_radians().cos(), d * deg.to_radians().sin()];
    assert!(k.in_view(p(2.0, 34.9)) && k.in_view(p(2.0, -34.9)));
    assert!(!k.in_view(p(2.0, 35.1)) && !k.in_view(p(2.0, -35.1)));
    assert!(!k.in_view(p(0.49, 0.0)) && k.in_view(p(0.51, 0.0)));
    assert!(k.in_view(p(4.49, 0.0)) && !k.in_view(p(4.51, 0.0)));
    assert!(!k.in_view(p(2.0, 180.0)));
}

#[test]
fn delay_line_releases_after_the_latency() {
    let mut line: DelayLine<u32, 2> = DelayLine::new(0.05);
    line.push(0.0, 1);
    let mut out = Vec::new();
    for t in [0.02, 0.04] {
        line.drain_ready(t, |x| out.push(x));
        assert!(out.is_empty(), "released early at {t}");
    }
    line.push(1.0 / 30.0, 2); // ready at 0.0833
    assert_eq!(line.drain_ready(0.06, |x| out.push(x)), 1);
    assert_eq!(out, [1]);
    assert_eq!(line.drain_ready(0.08, |x| out.push(x)), 0);
    assert_eq!(line.drain_ready(0.10, |x| out.push(x)), 1);
    assert_eq!(out, [1, 2]);
    // Full line drops the oldest.
    line.push(0.2, 3);
    line.push(0.2, 4);
    line.push(0.2, 5);
    assert_eq!(line.overflows(), 1);
    line.drain_ready(1.0, |x| out.push(x));
    assert_eq!(out, [1, 2, 4, 5]);
}

#[test]
fn context_arrives_after_latency_and_compensates_it_with_odometry() {
    let wc = quiet();
    let task = ComeToMeTask::new(TaskConfig::default(), &wc).unwrap();
    let robot = at(2.0, 0.0, 0.0);
    let mut w = ComeToMeWorld::new(wc, &static_spec(&task, robot, [3.0, 1.0])).unwrap();
    // Frame captured at t = 0 is delivered at the first step >= 0.05 s: t = 0.06.
    for k in 0..3 {
        assert_eq!(
            w.observation(Condition::Context).visibility,
            Visibility::NeverSeen,
            "step {k}"
        );
        w.step(WalkVelocity::STOP);
    }
    assert!((w.time_s() - 0.06).abs() < 1e-12);
    assert_eq!(
        w.observation(Condition::Context).visibility,
        Visibility::Visible
    );
    // Turning and walking: every fix is 50-83 ms old, yet the fused bearing equals the
    // truth, because fusion carries the fix forward by the odometry since its capture.
    for _ in 0..50 {
        w.step(WalkVelocity::new(0.05, 0.0, 0.3));
    }
    let (d, b) = w.robot_pose().range_bearing(w.human_position());
    let o = w.observation(Condition::Context);
    assert!(
        (o.bearing - b).abs() < 1e-9 && (o.distance - d).abs() < 1e-9,
        "{o:?} vs {d} {b}"
    );
}

#[test]
fn dropouts_hide_the_human_from_the_context() {
    let mut wc = quiet();
    wc.kinect.dropout_start_prob = 1.0;
    wc.kinect.dropout_end_prob = 0.001;
    let task = ComeToMeTask::new(TaskConfig::default(), &wc).unwrap();
    // The human 1 m behind the robot: out of its own camera's view.
    let mut w = ComeToMeWorld::new(wc, &static_spec(&task, at(2.0, 0.0, 0.0), [1.0, 0.0])).unwrap();
    for _ in 0..100 {
        w.step(WalkVelocity::STOP);
        assert_eq!(
            w.observation(Condition::Context).visibility,
            Visibility::NeverSeen
        );
    }
    let (frames, dropped) = w.kinect_frames();
    assert!(frames >= 60 && dropped == frames, "{frames} {dropped}");
}

#[test]
fn context_is_the_robots_own_camera_while_it_sees_the_human() {
    let mut wc = quiet();
    wc.kinect.dropout_start_prob = 1.0;
    wc.kinect.dropout_end_prob = 0.001;
    let task = ComeToMeTask::new(TaskConfig::default(), &wc).unwrap();
    // The human 1 m ahead: the Kinect drops every frame, the head camera sees them.
    let mut w = ComeToMeWorld::new(wc, &static_spec(&task, at(2.0, 0.0, 0.0), [3.0, 0.0])).unwrap();
    for _ in 0..50 {
        w.step(WalkVelocity::STOP);
        let (own, context) = (
            w.observation(Condition::NoContext),
            w.observation(Condition::Context),
        );
        assert_eq!(own.visibility, Visibility::Visible);
        assert_eq!(context, own);
    }
}

#[test]
fn own_camera_remembers_the_side_and_the_spot() {
    let wc = quiet();
    let task = ComeToMeTask::new(TaskConfig::default(), &wc).unwrap();
    let robot = at(2.0, 0.0, 0.0);
    let mut w = ComeToMeWorld::new(wc, &static_spec(&task, robot, [4.0, 0.0])).unwrap();
    assert_eq!(
        w.observation(Condition::NoContext).visibility,
        Visibility::Visible
    );
    // Turn left at 0.4 rad/s for 2 s (after the ramp: well past the 30.5 deg edge).
    for _ in 0..100 {
        w.step(WalkVelocity::new(0.0, 0.0, 0.4));
    }
    let o = w.observation(Condition::NoContext);
    assert_eq!(o.visibility, Visibility::LostRight, "{o:?}");
    let (d, b) = w.robot_pose().range_bearing(w.human_position());
    assert!(b < -0.5 * wc.head_camera.hfov_rad);
    // Noise-free odometry: the remembered spot re-projects exactly.
    assert!((o.bearing - b).abs() < 1e-9 && (o.distance - d).abs() < 1e-9);
    assert!(o.since_seen_s > 0.3 && o.since_seen_s < 0.6, "{o:?}"); // left the view at about 1.5 s
    // Keep turning left: the human comes back into view after a full circle.
    let mut seen_again = false;
    for _ in 0..1000 {
        w.step(WalkVelocity::new(0.0, 0.0, 0.4));
        if w.observation(Condition::NoContext).visibility == Visibility::Visible {
            seen_again = true;
            break;
        }
    }
    assert!(seen_again);
}

#[test]
fn odometry_drift_grows_with_distance_walked() {
    let wc = WorldConfig::default();
    let task = ComeToMeTask::new(TaskConfig::default(), &wc).unwrap();
    let (mut e_short, mut e_long, mut e_still) = (0.0, 0.0, 0.0);
    let seeds = 40;
    for seed in 0..seeds {
        let spec = task.custom_episode(
            0,
            seed,
            at(1.0, 0.0, 0.0),
            SimHuman {
                start: [4.0, 1.0],
                walk: None,
            },
        );
        let mut w = ComeToMeWorld::new(wc, &spec).unwrap();
        let err = |w: &ComeToMeWorld| {
            let (t, o) = (w.robot_pose(), w.odometry());
            (t.x - o.x).hypot(t.y - o.y)
        };
        for _ in 0..100 {
            w.step(WalkVelocity::STOP);
        }
        e_still += err(&w);
        let mut short_done = false;
        while w.walked_m() < 2.0 {
            w.step(WalkVelocity::new(1.0, 0.0, 0.0));
            if !short_done && w.walked_m() >= 0.5 {
                e_short += err(&w);
                short_done = true;
            }
        }
        e_long += err(&w);
    }
    let n = seeds as f64;
    let (s, l) = (e_short / n, e_long / n);
    assert_eq!(e_still, 0.0, "standing still must not drift");
    assert!(s > 0.005, "0.5 m walked: mean drift {s}");
    // Stride bias alone makes drift proportional to distance (4x); heading bias makes
    // it grow faster; random walks (sqrt) slower.
    assert!(l > 3.0 * s, "drift 0.5 m: {s}, 2 m: {l}");
}
