//! Every come-to-me placement is one the simulated Kinect really tracks: for the
//! manifests' own task, world and `perception.kinect_sim` configs, each episode's robot
//! start (NAO's torso) and every point of the human's path (the skeleton) is in the 3D
//! camera's view. The task places episodes with a planar model of the Kinect; before its
//! near limit was a depth fitted to kinect_sim's vertical field of view, some humans
//! were never tracked and some robots never localised, so the context condition lost
//! both for whole episodes. The control case shows the check can fail: the planar
//! model's plain 0.5 m near limit places episodes the camera cannot see.

use ambit_come_to_me::actors::world_actor::ComeToMeActorConfig;
use ambit_come_to_me::{ComeToMeTask, EpisodeSpec, TaskConfig};
use ambit_geom::Pose2;
use ambit_perception::body_frame::BodyFrame;
use ambit_perception::kinect_sim::{KinectSim, KinectSimConfig};
use ambit_perception::robot_observation::RobotObservation;
use ambit_runtime::Manifest;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const MANIFESTS: [(&str, &str); 2] = [
    (
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../manifests/come-to-me.toml"
        ),
        include_str!("../../../../manifests/come-to-me.toml"),
    ),
    (
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../manifests/come-to-me-no-context.toml"
        ),
        include_str!("../../../../manifests/come-to-me-no-context.toml"),
    ),
];

fn configs(name: &str, text: &str) -> (ComeToMeActorConfig, KinectSimConfig) {
    let m = Manifest::parse(name, text).unwrap();
    let config = |kind: &str| {
        m.actors
            .iter()
            .find(|a| a.kind == kind)
            .unwrap_or_else(|| panic!("{name} has a {kind} actor"))
            .config
            .clone()
    };
    (
        config("task.come_to_me").try_into().unwrap(),
        config("perception.kinect_sim").try_into().unwrap(),
    )
}

/// Placements of `episodes` episodes of seed `seed` that the camera does not track, as
/// `(episode, what)`.
fn untracked(
    task: &ComeToMeActorConfig,
    kinect: &KinectSimConfig,
    seed: u64,
    episodes: u64,
) -> Vec<(u64, String)> {
    let generator = ComeToMeTask::new(TaskConfig { seed, ..task.task }, &task.world).unwrap();
    let mut sim = KinectSim::new(kinect).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut pose, mut skeleton) = (RobotObservation::default(), BodyFrame::default());
    let mut missed = Vec::new();
    for i in 0..episodes {
        let spec: EpisodeSpec = generator.episode(i).unwrap();
        let r = spec.robot_start;
        let robot = Pose2 {
            x: r.x,
            y: r.y,
            theta: r.theta,
        };
        if !sim.observe_robot(robot, &mut rng, &mut pose) {
            missed.push((i, format!("robot at ({:.2}, {:.2})", r.x, r.y)));
        }
        // The path is a segment: its start, goal and points in between.
        let end = spec.human.walk.map_or(0.0, |w| {
            w.start_s
                + (w.goal[0] - spec.human.start[0]).hypot(w.goal[1] - spec.human.start[1]) / w.speed
        });
        for k in 0..=4 {
            let p = spec.human.position_at(end * k as f64 / 4.0);
            // Facing the robot's start, as a beckoning human would.
            let heading = (r.y - p[1]).atan2(r.x - p[0]);
            assert!(sim.place_human(0, p, heading));
            sim.frame(0.0, None, &mut rng, &mut skeleton);
            if !skeleton.bodies[0].tracked {
                missed.push((i, format!("human at ({:.2}, {:.2})", p[0], p[1])));
            }
        }
    }
    missed
}

#[test]
fn every_placement_of_the_manifests_is_tracked_by_the_simulated_kinect() {
    for (name, text) in MANIFESTS {
        let (task, kinect) = configs(name, text);
        for seed in 1..=3 {
            let missed = untracked(&task, &kinect, seed, 400);
            assert!(
                missed.is_empty(),
                "{name} seed {seed}: {} placements out of the Kinect's view, first {:?}",
                missed.len(),
                &missed[..missed.len().min(5)]
            );
        }
    }
}

#[test]
fn a_planar_near_limit_alone_places_episodes_the_camera_cannot_see() {
    let (mut task, kinect) = configs(MANIFESTS[0].0, MANIFESTS[0].1);
    task.world.kinect.limits.near = 0.5;
    let missed = untracked(&task, &kinect, 1, 400);
    assert!(missed.len() >= 10, "{missed:?}");
}

#[test]
fn the_worlds_planar_kinect_is_the_simulated_kinect_where_their_configs_overlap() {
    for (name, text) in MANIFESTS {
        let (task, sim) = configs(name, text);
        let planar = task.world.kinect;
        assert_eq!(planar.camera, sim.camera, "{name}: where the camera stands");
        assert_eq!(planar.frame_rate_hz, sim.frame_rate_hz.unwrap(), "{name}");
        assert_eq!(planar.latency_s, sim.latency_s, "{name}");
        assert_eq!(planar.dropout_start_prob, sim.dropout_start_prob, "{name}");
        assert_eq!(planar.dropout_end_prob, sim.dropout_end_prob, "{name}");
        let (p, s) = (planar.limits, sim.limits);
        assert_eq!(
            (p.far, p.fov_h),
            (s.far, s.fov_h),
            "{name}: range and field of view"
        );
        // The planar near limit is deeper: the 3-D camera's vertical field of view.
        assert!(p.near > s.near, "{name}");
    }
}
