//! WalkEngine closed loop: the ZMP stays inside the support polygon on straight,
//! lateral, turning and random walks; steps respect the gait limits; swing feet reach
//! StepHeight; the robot stops; the fall predicate fires when balance is lost.

use ambit_geom::Pose2;
use ambit_walk::{
    Foot, GaitParams, SupportPhase, SupportPolygon, VelocityCommand, WalkConfig, WalkEngine,
    WalkState,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Independent check of "ZMP inside the support polygon": in single support, the ZMP
/// in the stance foot's frame must lie in NAO's sole box; in double support, inside the
/// hull of both soles. Returns the margin in single support (m).
fn check_zmp(s: &WalkState) -> f64 {
    let p = Pose2::new(s.zmp[0], s.zmp[1], 0.0);
    let box_margin = |foot: Foot, pose: &Pose2| {
        let r = pose.between(&p);
        let (y0, y1) = match foot {
            Foot::Left => (-0.038, 0.050),
            Foot::Right => (-0.050, 0.038),
        };
        (r.x + 0.047).min(0.11 - r.x).min(r.y - y0).min(y1 - r.y)
    };
    match s.phase {
        SupportPhase::Left => {
            assert_eq!(s.left.z, 0.0, "stance foot on the ground");
            box_margin(Foot::Left, &s.left.pose)
        }
        SupportPhase::Right => {
            assert_eq!(s.right.z, 0.0, "stance foot on the ground");
            box_margin(Foot::Right, &s.right.pose)
        }
        SupportPhase::Double => {
            assert!(s.left.z == 0.0 && s.right.z == 0.0);
            let hull = SupportPolygon::double(&s.left.pose, &s.right.pose);
            let inside_a_foot =
                box_margin(Foot::Left, &s.left.pose).max(box_margin(Foot::Right, &s.right.pose));
            // The hull contains each sole, so it is at least as permissive.
            assert!(hull.margin(s.zmp) >= inside_a_foot - 1e-12);
            hull.margin(s.zmp)
        }
    }
}

struct Run {
    min_margin: f64,
    states: Vec<WalkState>,
    landings: Vec<(Foot, Pose2, Pose2)>, // foot, landing, support
}

/// Tick through `cmds` (one per tick), checking every state.
fn walk(engine: &mut WalkEngine, cmds: impl IntoIterator<Item = VelocityCommand>) -> Run {
    let mut run = Run {
        min_margin: f64::INFINITY,
        states: Vec::new(),
        landings: Vec::new(),
    };
    let mut prev = *engine.state();
    for cmd in cmds {
        let s = *engine.tick(&cmd).unwrap();
        let m = check_zmp(&s);
        run.min_margin = run.min_margin.min(m);
        assert!(!s.falling, "fall predicate at t = {} s", s.time_s);
        assert!((s.support_margin - s.support.margin(s.zmp)).abs() < 1e-15);
        // A landing: a foot's ground pose changed from the previous tick's contact.
        for (foot, before, after, other) in [
            (Foot::Left, prev.left, s.left, s.right),
            (Foot::Right, prev.right, s.right, s.left),
        ] {
            let landed = before.z > 0.0 && after.z == 0.0 && s.phase == SupportPhase::Double;
            if landed {
                run.landings.push((foot, after.pose, other.pose));
            }
        }
        prev = s;
        run.states.push(s);
    }
    run
}

fn repeat(cmd: VelocityCommand, ticks: usize) -> impl Iterator<Item = VelocityCommand> {
    std::iter::repeat_n(cmd, ticks)
}

fn check_landings(run: &Run, gait: &GaitParams) {
    for (foot, landing, support) in &run.landings {
        let rel = support.between(landing);
        let lat = foot.sign() * rel.y;
        assert!(rel.x <= gait.max_step_x() + 1e-9 && rel.x >= gait.min_step_x() - 1e-9);
        assert!(lat <= gait.max_step_y() + 1e-9 && lat >= gait.min_foot_separation() - 1e-9);
        assert!(rel.theta.abs() <= gait.max_step_theta() + 1e-9);
    }
}

fn engine() -> WalkEngine {
    WalkEngine::new(&WalkConfig::default()).unwrap()
}

#[test]
fn straight_walk_at_default_speed_keeps_zmp_inside() {
    let mut e = engine();
    // 0.2 m/s asks for more than the limit: clamped to 0.04 m per 0.42 s.
    let run = walk(&mut e, repeat(VelocityCommand::new(0.2, 0.0, 0.0), 750));
    assert!(run.min_margin > 0.02, "min margin {}", run.min_margin);
    check_landings(&run, e.gait());
    assert!(run.landings.len() > 30);
    // Steady speed of the CoM over 11 full gait cycles (2 steps = 42 ticks).
    let (a, b) = (&run.states[249], &run.states[249 + 42 * 11]);
    let v = (b.com[0] - a.com[0]) / (b.time_s - a.time_s);
    assert!((v - 0.04 / 0.42).abs() < 0.002, "speed {v} m/s");
    assert!(b.com[1].abs() < 0.03 && b.torso.yaw.abs() < 1e-12);
}

#[test]
fn lateral_walks_keep_zmp_inside_and_lead_with_the_outer_foot() {
    for (vy, lead) in [(0.05, Foot::Left), (-0.05, Foot::Right)] {
        let mut e = engine();
        let run = walk(&mut e, repeat(VelocityCommand::new(0.0, vy, 0.0), 600));
        assert!(
            run.min_margin > 0.015,
            "vy {vy}: min margin {}",
            run.min_margin
        );
        check_landings(&run, e.gait());
        assert_eq!(run.landings[0].0, lead);
        // Leading steps open to MaxStepY at most, trailing steps close to FootSeparation.
        let wide = run.landings.iter().filter(|(f, ..)| *f == lead);
        for (f, l, s) in wide {
            let lat = f.sign() * s.between(l).y;
            assert!(lat > 0.1 + 1e-6 && lat <= 0.14 + 1e-9, "{lat}");
        }
        // Lateral speed: 0.04 m per two steps (0.84 s) at the limit = 0.0476 m/s.
        let (a, b) = (&run.states[199], &run.states[199 + 42 * 9]);
        let v = (b.com[1] - a.com[1]) / (b.time_s - a.time_s);
        assert!(
            (v - vy.signum() * 0.04 / 0.84).abs() < 0.003,
            "lateral speed {v}"
        );
    }
}

#[test]
fn turning_walks_keep_zmp_inside() {
    for cmd in [
        VelocityCommand::new(0.0, 0.0, 0.5),
        VelocityCommand::new(0.0, 0.0, -0.5),
        VelocityCommand::new(0.08, 0.0, 0.3),
        VelocityCommand::new(-0.08, 0.03, -0.3),
    ] {
        let mut e = engine();
        let run = walk(&mut e, repeat(cmd, 600));
        assert!(
            run.min_margin > 0.02,
            "{cmd:?}: min margin {}",
            run.min_margin
        );
        check_landings(&run, e.gait());
        // Unwrapped turn from the landings; the leading steps take 2 vθ T each,
        // clamped by MaxStepTheta (0.349 rad), one per 0.84 s gait cycle.
        let turned: f64 = run
            .landings
            .iter()
            .map(|(_, l, s)| s.between(l).theta)
            .sum();
        let per_cycle = (2.0 * cmd.vtheta.abs() * 0.42).min(0.349);
        let cycles = run.landings.len() as f64 / 2.0;
        assert!(turned.signum() == cmd.vtheta.signum(), "{turned}");
        assert!(
            (turned.abs() - per_cycle * cycles).abs() <= per_cycle,
            "{turned}"
        );
    }
}

#[test]
fn random_commands_never_unbalance_or_exceed_limits() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut cmds = Vec::new();
    while cmds.len() < 3000 {
        let hold = rng.random_range(1..50);
        let cmd = VelocityCommand {
            vx: rng.random_range(-0.3..0.3),
            vy: rng.random_range(-0.2..0.2),
            vtheta: rng.random_range(-1.5..1.5),
            frequency: rng.random_range(0.0..=1.0),
        };
        let cmd = if rng.random_bool(0.1) {
            VelocityCommand::default()
        } else {
            cmd
        };
        cmds.extend(repeat(cmd, hold));
    }
    let mut e = engine();
    let capacity = e.queue_capacity();
    let run = walk(&mut e, cmds);
    assert!(run.min_margin > 0.01, "min margin {}", run.min_margin);
    check_landings(&run, e.gait());
    assert_eq!(
        e.queue_capacity(),
        capacity,
        "the segment queue reallocated"
    );
}

#[test]
fn first_step_lifts_off_after_the_preview_and_start_phase() {
    let mut e = engine();
    let run = walk(&mut e, repeat(VelocityCommand::new(0.1, 0.0, 0.0), 100));
    let first = run
        .states
        .iter()
        .find(|s| s.phase != SupportPhase::Double)
        .unwrap();
    // Window 0.8 s + start double support 0.4 s.
    assert!(
        (first.time_s - 1.2).abs() < 0.021,
        "lift-off at {} s",
        first.time_s
    );
}

#[test]
fn swing_reaches_step_height_and_lands_softly() {
    for h in [0.02, 0.04] {
        let mut cfg = WalkConfig::default();
        cfg.gait.step_height = Some(h);
        let mut e = WalkEngine::new(&cfg).unwrap();
        let run = walk(&mut e, repeat(VelocityCommand::new(0.1, 0.0, 0.0), 300));
        let zmax = run
            .states
            .iter()
            .map(|s| s.left.z.max(s.right.z))
            .fold(0.0, f64::max);
        // Sampled every 20 ms over a 0.315 s swing, the apex is seen within 2%.
        assert!(zmax <= h + 1e-15 && zmax > 0.98 * h, "apex {zmax}");
        // Touch-down: the last airborne sample is within 0.5 mm of the ground, so the
        // foot arrives with almost no vertical speed (z ~ (1-τ)³ near landing).
        for w in run.states.windows(2) {
            for (a, b) in [(w[0].left, w[1].left), (w[0].right, w[1].right)] {
                if a.z > 0.0 && b.z == 0.0 {
                    assert!(a.z < 5e-4 * h / 0.02, "last airborne z {}", a.z);
                }
            }
        }
    }
}

#[test]
fn stops_and_settles_over_the_middle_of_the_feet() {
    let mut e = engine();
    walk(&mut e, repeat(VelocityCommand::new(0.1, 0.02, 0.2), 300));
    let run = walk(&mut e, repeat(VelocityCommand::default(), 250));
    assert!(run.min_margin > 0.02);
    assert!(e.is_standing());
    let s = e.state();
    let rel = s.right.pose.between(&s.left.pose);
    assert!(rel.x.abs() < 1e-9 && (rel.y - 0.1).abs() < 1e-9 && rel.theta.abs() < 1e-9);
    let mid = s.left.pose.to_parent([0.0315, 0.006]);
    let mid_r = s.right.pose.to_parent([0.0315, -0.006]);
    let centre = [(mid[0] + mid_r[0]) / 2.0, (mid[1] + mid_r[1]) / 2.0];
    assert!((s.com[0] - centre[0]).abs() < 1e-3 && (s.com[1] - centre[1]).abs() < 1e-3);
    assert!(s.com_velocity[0].abs() < 1e-3 && s.com_velocity[1].abs() < 1e-3);
}

#[test]
fn zmp_matches_cart_table_of_the_com_trajectory() {
    let mut e = engine();
    let run = walk(&mut e, repeat(VelocityCommand::new(0.1, 0.0, 0.3), 400));
    let dt = e.dt();
    let h = e.preview().config().com_height / e.preview().config().gravity;
    let mut worst = 0.0f64;
    for k in 1..run.states.len() - 1 {
        for axis in 0..2 {
            let (a, b, c) = (
                run.states[k - 1].com[axis],
                run.states[k].com[axis],
                run.states[k + 1].com[axis],
            );
            let acc = (a - 2.0 * b + c) / (dt * dt);
            worst = worst.max((b - h * acc - run.states[k].zmp[axis]).abs());
            // Velocity by central difference too.
            let v = (c - a) / (2.0 * dt);
            assert!((v - run.states[k].com_velocity[axis]).abs() < 0.01);
        }
    }
    assert!(worst < 2e-3, "cart-table mismatch {worst} m");
}

#[test]
fn fall_predicate_fires_when_the_controller_cannot_keep_up() {
    // A jerk weight 10^4 times Kajita's makes the ZMP lag: walking sideways it leaves
    // the single-support sole.
    let mut cfg = WalkConfig::default();
    cfg.preview.r_input = 1e-2;
    let mut e = WalkEngine::new(&cfg).unwrap();
    let mut fell = false;
    for _ in 0..400 {
        let s = e.tick(&VelocityCommand::new(0.0, 0.05, 0.0)).unwrap();
        fell |= s.falling;
        assert_eq!(s.falling, s.support_margin < 0.0);
    }
    assert!(fell);
}

#[test]
fn bad_commands_are_errors_not_panics() {
    let mut e = engine();
    let e1 = e
        .tick(&VelocityCommand::new(f64::NAN, 0.0, 0.0))
        .unwrap_err();
    assert!(e1.to_string().contains("vx"));
    let cmd = VelocityCommand {
        frequency: 1.5,
        ..VelocityCommand::new(0.1, 0.0, 0.0)
    };
    assert!(e.tick(&cmd).unwrap_err().to_string().contains("frequency"));
    assert_eq!(
        e.state().tick,
        0,
        "a rejected command does not advance time"
    );
}

#[test]
fn reset_places_the_robot_and_torso_follows_the_feet() {
    let mut e = engine();
    e.reset(Pose2::new(1.0, 2.0, 0.5));
    let b = e.body_pose();
    assert!((b.x - 1.0).abs() < 1e-12 && (b.y - 2.0).abs() < 1e-12);
    let run = walk(&mut e, repeat(VelocityCommand::new(0.1, 0.0, 0.0), 200));
    let s = run.states.last().unwrap();
    assert!((s.torso.yaw - 0.5).abs() < 1e-12);
    assert_eq!(s.torso.position, s.com);
    // Walked along its heading of 0.5 rad.
    let (dx, dy) = (s.com[0] - 1.0, s.com[1] - 2.0);
    assert!((dy.atan2(dx) - 0.5).abs() < 0.1, "{}", dy.atan2(dx));
}

#[test]
fn balancer_views_of_feet_and_torso() {
    let mut e = engine();
    e.reset(Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
    let s = *e.tick(&VelocityCommand::default()).unwrap();
    // Left ankle at (-0.05, 0) facing +y: sole centre 0.0315 ahead, 0.006 outward.
    let c = s.left.sole_centre_position(Foot::Left);
    assert!((c[0] - (-0.05 - 0.006)).abs() < 1e-12 && (c[1] - 0.0315).abs() < 1e-12);
    let q = s.left.orientation_quat();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!((q[2] - h).abs() < 1e-12 && (q[3] - h).abs() < 1e-12);
    let t = s.torso.orientation_quat();
    assert!((t[2] - h).abs() < 1e-12 && (t[3] - h).abs() < 1e-12);
    assert!(s.in_contact(Foot::Left) && s.in_contact(Foot::Right));
    // Torso roll alone: quaternion about x.
    let roll = ambit_walk::TorsoPose {
        roll: 0.1,
        ..Default::default()
    };
    let q = roll.orientation_quat();
    assert!((q[0] - 0.05f64.sin()).abs() < 1e-12 && (q[3] - 0.05f64.cos()).abs() < 1e-12);
}

#[test]
fn extreme_gait_settings_stay_balanced() {
    // Every settable limit at its Table I maximum (and minimum step height), random
    // commands that saturate them.
    let mut cfg = WalkConfig::default();
    cfg.gait.max_step_x = Some(0.08);
    cfg.gait.max_step_y = Some(0.16);
    cfg.gait.max_step_theta = Some(0.524);
    cfg.gait.step_height = Some(0.04);
    let mut e = WalkEngine::new(&cfg).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut cmds = Vec::new();
    while cmds.len() < 2000 {
        let cmd = VelocityCommand::new(
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.3..0.3),
            rng.random_range(-2.0..2.0),
        );
        cmds.extend(repeat(cmd, rng.random_range(20..120)));
    }
    let run = walk(&mut e, cmds);
    assert!(run.min_margin > 0.01, "min margin {}", run.min_margin);
    check_landings(&run, e.gait());
    // The limits are reached: some step at 0.08 m forward, some at 0.524 rad.
    let rel: Vec<Pose2> = run.landings.iter().map(|(_, l, s)| s.between(l)).collect();
    assert!(rel.iter().any(|r| (r.x - 0.08).abs() < 1e-9));
    assert!(rel.iter().any(|r| (r.theta.abs() - 0.524).abs() < 1e-9));
}

#[test]
fn committed_reference_never_changes_once_seen() {
    // With the default commit horizon (the whole window), sample j of tick k's window is
    // sample j-1 of tick k+1's, whatever the commands do; a 0.6 s horizon keeps this
    // for the first 30 samples only (beyond, the provisional step's timing follows the
    // commanded frequency).
    for (horizon, exact) in [(None, 40usize), (Some(0.6), 30)] {
        let mut cfg = WalkConfig::default();
        cfg.timing.commit_horizon = horizon;
        let mut e = WalkEngine::new(&cfg).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut prev: Option<(Vec<f64>, Vec<f64>)> = None;
        let mut changed_beyond = false;
        for _ in 0..1500 {
            let cmd = VelocityCommand {
                vx: rng.random_range(-0.2..0.2),
                vy: rng.random_range(-0.1..0.1),
                vtheta: rng.random_range(-1.0..1.0),
                frequency: rng.random_range(0.0..=1.0),
            };
            let s = *e.tick(&cmd).unwrap();
            assert!(
                s.support_margin > 0.01,
                "{horizon:?}: margin {}",
                s.support_margin
            );
            let (x, y) = e.reference_window();
            if let Some((px, py)) = &prev {
                for j in 1..=exact {
                    // Equal up to the rounding of t = (k + j) dt.
                    assert!(
                        (px[j] - x[j - 1]).abs() < 1e-12,
                        "{horizon:?}: x sample {j}"
                    );
                    assert!(
                        (py[j] - y[j - 1]).abs() < 1e-12,
                        "{horizon:?}: y sample {j}"
                    );
                }
                changed_beyond |= (exact + 1..=40)
                    .any(|j| (px[j] - x[j - 1]).abs() > 1e-9 || (py[j] - y[j - 1]).abs() > 1e-9);
            }
            prev = Some((x.to_vec(), y.to_vec()));
        }
        assert_eq!(
            changed_beyond,
            horizon.is_some(),
            "provisional samples follow the command"
        );
    }
    let mut cfg = WalkConfig::default();
    cfg.timing.commit_horizon = Some(0.9);
    let e = WalkEngine::new(&cfg).unwrap_err().to_string();
    assert!(e.contains("commit_horizon"), "{e}");
}
