//! Pins the C layout of every message: a change here is a wire-format change that the
//! Python mirrors (`python/ambit/messages.py`) and any C/C++ client must follow.
//! The numbers were worked out by hand from the C declarations in the doc comments.

use ambit_schemas::*;
use core::mem::{align_of, offset_of, size_of};

macro_rules! pin {
    ($t:ty, size $size:expr, align $align:expr, { $($field:ident @ $off:expr),* $(,)? }) => {{
        assert_eq!(size_of::<$t>(), $size, "size_of {}", stringify!($t));
        assert_eq!(align_of::<$t>(), $align, "align_of {}", stringify!($t));
        $( assert_eq!(offset_of!($t, $field), $off, "offset_of {}.{}", stringify!($t), stringify!($field)); )*
    }};
}

#[test]
fn value_types() {
    pin!(Header, size 24, align 8, { seq @ 0, stamp_ns @ 8, frame @ 16, reserved @ 20 });
    pin!(Vec3, size 24, align 8, { x @ 0, y @ 8, z @ 16 });
    pin!(Quat, size 32, align 8, { x @ 0, y @ 8, z @ 16, w @ 24 });
    pin!(Vec3f, size 12, align 4, { x @ 0, y @ 4, z @ 8 });
    pin!(Quatf, size 16, align 4, { x @ 0, y @ 4, z @ 8, w @ 12 });
    pin!(Joint, size 32, align 4, { position @ 0, orientation @ 12, tracking @ 28 });
    pin!(Body, size 816, align 8, { tracking_id @ 0, tracked @ 8, reserved @ 12, joints @ 16 });
    pin!(FootState, size 64, align 8, { position @ 0, orientation @ 24, contact @ 56, reserved @ 60 });
}

#[test]
fn messages() {
    pin!(Skeleton, size 4928, align 8, { header @ 0, body_count @ 24, reserved @ 28, bodies @ 32 });
    pin!(Pose, size 368, align 8, { header @ 0, position @ 24, orientation @ 48, covariance @ 80 });
    pin!(Odometry, size 416, align 8, {
        header @ 0, position @ 24, orientation @ 48, linear_velocity @ 80,
        angular_velocity @ 104, covariance @ 128,
    });
    pin!(HumanState, size 168, align 8, {
        header @ 0, tracking_id @ 24, position @ 32, heading @ 56, distance @ 64,
        bearing @ 72, position_covariance @ 80, heading_variance @ 152, visible @ 160,
        reserved @ 164,
    });
    pin!(WalkCommand, size 56, align 8, { header @ 0, vx @ 24, vy @ 32, vtheta @ 40, step_frequency @ 48 });
    pin!(JointState, size 648, align 8, { header @ 0, position @ 24, velocity @ 232, effort @ 440 });
    pin!(JointTargets, size 648, align 8, { header @ 0, position @ 24, velocity @ 232, stiffness @ 440 });
    pin!(BalanceTarget, size 232, align 8, {
        header @ 0, torso_position @ 24, torso_orientation @ 48, com @ 80, left_foot @ 104,
        right_foot @ 168,
    });
    pin!(FuzzyActivation, size 1056, align 8, { header @ 0, count @ 24, reserved @ 28, strengths @ 32 });
    pin!(LearnerTelemetry, size 96, align 8, {
        header @ 0, episode @ 24, step @ 32, reward @ 40, episode_return @ 48, td_error @ 56,
        q @ 64, v_next @ 72, epsilon @ 80, done @ 88, reserved @ 92,
    });
    pin!(ActorMetrics, size 104, align 8, {
        name @ 0, ticks @ 48, deadline_misses @ 56, tick_p50_ns @ 64, tick_p99_ns @ 72,
        jitter_p50_ns @ 80, jitter_p99_ns @ 88, restarts @ 96,
    });
    pin!(TopicMetrics, size 72, align 8, { name @ 0, published @ 48, received @ 56, lost @ 64 });
    pin!(RunMetrics, size 5720, align 8, {
        header @ 0, process @ 24, actor_count @ 72, topic_count @ 76, uptime_ns @ 80,
        actors @ 88, topics @ 3416,
    });
    pin!(TickRelease, size 48, align 8, { header @ 0, tick @ 24, now_ns @ 32, command @ 40, safe_mode @ 44 });
    pin!(TickDone, size 16432, align 8, { header @ 0, tick @ 24, status @ 32, flags @ 36, len @ 40, reserved @ 44, text @ 48 });
    pin!(ImuState, size 88, align 8, { header @ 0, accelerometer @ 24, gyrometer @ 48, angle @ 72 });
    pin!(FootContacts, size 152, align 8, {
        header @ 0, fsr @ 24, cop @ 88, normal_force @ 120, total_normal_force @ 136, loaded @ 144,
    });
    pin!(BodyTruth, size 136, align 8, {
        header @ 0, base_position @ 24, base_orientation @ 48, com @ 80, zmp @ 104,
        floor_normal_force @ 120, zmp_valid @ 128, fallen @ 132,
    });
    pin!(Stability, size 40, align 8, { header @ 0, margin_m @ 24, outside @ 32, source @ 36 });
    pin!(TaskEpisode, size 128, align 8, {
        header @ 0, episode @ 24, budget @ 32, episodes_to_criterion @ 40, phase @ 48,
        termination @ 52, success @ 56, moving_human @ 60, time_s @ 64, optimal_s @ 72,
        time_limit_s @ 80, episode_return @ 88, window_success_rate @ 96, start_x @ 104,
        start_y @ 112, start_yaw @ 120,
    });
    pin!(ContextEvent, size 4128, align 8, { header @ 0, len @ 24, reserved @ 28, data @ 32 });
    pin!(LandmarkSighting, size 40, align 8, {
        id @ 0, reserved @ 4, range @ 8, bearing @ 16, range_sigma @ 24, bearing_sigma @ 32,
    });
    pin!(LandmarkSightings, size 672, align 8, { header @ 0, count @ 24, reserved @ 28, sightings @ 32 });
    pin!(BalanceTelemetry, size 112, align 8, {
        header @ 0, solve_ns @ 24, com_margin_m @ 32, com_margin_next_m @ 40,
        torso_error_m @ 48, torso_error_rad @ 56, com_error_m @ 64, swing_error_m @ 72,
        max_joint_speed_ratio @ 80, status @ 88, iterations @ 92, solves @ 96, stance @ 100,
        limit_rows @ 104, safe_mode @ 108,
    });
}

/// The `#[type_name]` that iceoryx2 matches across languages equals `Message::TYPE_NAME`,
/// and the registry lists each type once with its real size.
#[test]
fn type_names_match_registry() {
    macro_rules! check {
        ($t:ty) => {{
            let iox = <$t as Message>::registered_type_name();
            assert_eq!(iox, <$t as Message>::TYPE_NAME);
            assert!(iox.starts_with("ambit::"), "{iox}");
            let info =
                ambit_schemas::registry::find(iox).expect("listed in for_each_message_type!");
            assert_eq!(info.size, size_of::<$t>());
            assert_eq!(info.align, align_of::<$t>());
        }};
    }
    ambit_schemas::for_each_message_type!(check);
    let all = ambit_schemas::registry::all_types();
    let mut names: Vec<_> = all.iter().map(|t| t.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), all.len(), "a type is listed twice");
    assert_eq!(all.len(), 25);
}

/// Every number in a JSON value is 0 and every string empty.
fn all_zero(v: &serde_json::Value) -> bool {
    use serde_json::Value::*;
    match v {
        Null => true,
        Bool(b) => !b,
        Number(n) => n.as_f64() == Some(0.0),
        String(s) => s.is_empty(),
        Array(a) => a.iter().all(all_zero),
        Object(o) => o.values().all(all_zero),
    }
}

/// `Default` is all zero bytes for every message (what a zeroed loan holds on the other
/// side of a language boundary: -0.0 would pass a JSON check, not this one), and the
/// zero message survives its JSON form.
#[test]
fn default_is_all_zero() {
    macro_rules! check {
        ($t:ty) => {{
            let m = <$t>::default();
            assert!(
                ambit_schemas::wire::as_bytes(&m).iter().all(|&b| b == 0),
                "{} default is not all zero bytes",
                stringify!($t)
            );
            let json = serde_json::to_value(&m).unwrap();
            assert!(
                all_zero(&json),
                "{} default is not zero: {json}",
                stringify!($t)
            );
            let back: $t = serde_json::from_value(json).unwrap();
            assert_eq!(back, m);
        }};
    }
    ambit_schemas::for_each_message_type!(check);
    assert!(ContextEvent::default().data.iter().all(|&b| b == 0));
    assert!(Skeleton::default().bodies.iter().all(|b| b.reserved == 0));
}
