//! The come-to-me task: the seeded episode generator and each episode's reference
//! time and time limit (the [`Referee`](super::referee::Referee) judges by them).

use super::error::{TaskError, check_interval, check_range};
use super::human::{HumanWalk, SimHuman};
use super::optimal::ReferenceMotion;
use super::reward::RewardConfig;
use super::world::WorldConfig;
use ambit_geom::noise::uniform;
use ambit_geom::{Pose2, distance, point_segment_distance};
use ambit_perception::kinect_planar::PlanarKinectConfig;
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Task parameters. Defaults follow the experiment: human 1-4 m away at any bearing; half the
/// episodes with a human walking 0.2-0.4 m/s to a second spot; success = stopped within
/// 0.35 m, facing within 20 deg, no fall, within 1.5x optimal + 2 s, never after 60 s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    /// Seed of the episode generator (placements, walks, world noise seeds).
    pub seed: u64,
    /// Robot-human start distance range, m; the second spot obeys it too.
    pub distance_m: [f64; 2],
    /// Share of episodes with a walking human. Episode `i` walks iff
    /// `floor((i+1) s) > floor(i s)`: with 0.5 every odd episode, so every 20-episode
    /// window holds exactly 10 of each.
    pub moving_share: f64,
    /// Walking speed range, m/s.
    pub human_speed_mps: [f64; 2],
    /// Length of the walk to the second spot, m.
    pub walk_length_m: [f64; 2],
    /// When the human starts walking, s of episode time.
    pub walk_start_s: [f64; 2],
    /// The human's path keeps at least this far from the robot's start, m (so that a
    /// robot standing still is never "reached" by a passer-by).
    pub path_clearance_m: f64,
    /// Placements stay this far inside the Kinect's range limits, m.
    pub view_margin_m: f64,
    /// Placements stay this far inside the Kinect's FOV edges, rad.
    pub view_margin_rad: f64,
    /// Success radius, m.
    pub success_radius_m: f64,
    /// Facing tolerance, rad.
    pub facing_tolerance_rad: f64,
    /// "Stopped": body speed at most this, m/s.
    pub stop_speed_mps: f64,
    /// "Stopped": body yaw rate at most this, rad/s.
    pub stop_yaw_rate_rps: f64,
    /// Time limit factor on the optimal time.
    pub time_factor: f64,
    /// Time limit slack, s.
    pub time_slack_s: f64,
    /// Hard episode timeout, s.
    pub timeout_s: f64,
    /// Reward weights.
    pub reward: RewardConfig,
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            distance_m: [1.0, 4.0],
            moving_share: 0.5,
            human_speed_mps: [0.2, 0.4],
            walk_length_m: [1.0, 2.5],
            walk_start_s: [0.5, 3.0],
            path_clearance_m: 1.0,
            view_margin_m: 0.3,
            view_margin_rad: 3f64.to_radians(),
            success_radius_m: 0.35,
            facing_tolerance_rad: 20f64.to_radians(),
            stop_speed_mps: 0.01,
            stop_yaw_rate_rps: 0.05,
            time_factor: 1.5,
            time_slack_s: 2.0,
            timeout_s: 60.0,
            reward: RewardConfig::default(),
        }
    }
}

impl TaskConfig {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), TaskError> {
        check_interval("task.distance_m", self.distance_m, 0.0, 20.0, "m")?;
        check_range("task.moving_share", self.moving_share, 0.0, 1.0, "")?;
        check_interval(
            "task.human_speed_mps",
            self.human_speed_mps,
            0.0,
            2.0,
            "m/s",
        )?;
        check_interval("task.walk_length_m", self.walk_length_m, 0.0, 20.0, "m")?;
        check_interval("task.walk_start_s", self.walk_start_s, 0.0, 60.0, "s")?;
        check_range(
            "task.path_clearance_m",
            self.path_clearance_m,
            0.0,
            20.0,
            "m",
        )?;
        check_range("task.view_margin_m", self.view_margin_m, 0.0, 2.0, "m")?;
        check_range(
            "task.view_margin_rad",
            self.view_margin_rad,
            0.0,
            0.5,
            "rad",
        )?;
        check_range(
            "task.success_radius_m",
            self.success_radius_m,
            0.01,
            5.0,
            "m",
        )?;
        check_range(
            "task.facing_tolerance_rad",
            self.facing_tolerance_rad,
            0.0,
            PI,
            "rad",
        )?;
        check_range("task.stop_speed_mps", self.stop_speed_mps, 0.0, 1.0, "m/s")?;
        check_range(
            "task.stop_yaw_rate_rps",
            self.stop_yaw_rate_rps,
            0.0,
            3.0,
            "rad/s",
        )?;
        check_range("task.time_factor", self.time_factor, 1.0, 100.0, "")?;
        check_range("task.time_slack_s", self.time_slack_s, 0.0, 600.0, "s")?;
        check_range("task.timeout_s", self.timeout_s, 1.0, 3600.0, "s")?;
        self.reward.validate()
    }
}

/// One episode's set-up: everything random about it is fixed here.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    /// Episode index in the run.
    pub index: u64,
    /// Seed of the world's noise streams (slip, head camera, Kinect).
    pub seed: u64,
    /// The robot's true start pose, map frame.
    pub robot_start: Pose2,
    /// The human (start spot, optional walk).
    pub human: SimHuman,
    /// The reference ("optimal") time, s, see [`super::optimal`].
    pub optimal_s: f64,
    /// The time limit of the success criterion, `min(factor * optimal + slack,
    /// timeout)`, s.
    pub time_limit_s: f64,
}

impl EpisodeSpec {
    /// Whether the human walks in this episode.
    pub fn moving_human(&self) -> bool {
        self.human.walk.is_some()
    }
}

/// The task: generates episodes.
#[derive(Debug, Clone)]
pub struct ComeToMeTask {
    config: TaskConfig,
    kinect: PlanarKinectConfig,
    reference: ReferenceMotion,
    dt_s: f64,
}

impl ComeToMeTask {
    /// The task for a world configuration (its Kinect bounds placements, its gait and
    /// acceleration limits give the reference motion).
    pub fn new(config: TaskConfig, world: &WorldConfig) -> Result<Self, TaskError> {
        config.validate()?;
        world.validate()?;
        let l = world.gait.velocity_limits();
        let a = world.body.accel_limits(l);
        Ok(Self {
            config,
            kinect: world.kinect,
            reference: ReferenceMotion {
                speed: l.vx_max,
                accel: a[0],
                yaw_rate: l.vtheta_max,
                yaw_accel: a[2],
                stop_radius: config.success_radius_m,
            },
            dt_s: world.dt_s,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &TaskConfig {
        &self.config
    }
    /// The reference motion of the optimal time.
    pub fn reference(&self) -> &ReferenceMotion {
        &self.reference
    }

    fn usable(&self, p: [f64; 2]) -> bool {
        let c = &self.config;
        self.kinect
            .in_view_with_margin(p, c.view_margin_m, c.view_margin_rad)
    }

    /// A point area-uniform in the usable view, `None` when the draw falls outside it
    /// (the near limit is on depth, so the annular sector drawn from is a bit wider).
    fn sample_in_view(&self, rng: &mut ChaCha8Rng) -> Option<[f64; 2]> {
        let k = &self.kinect;
        let r1 = k.limits.near + self.config.view_margin_m;
        let r2 = k.limits.far - self.config.view_margin_m;
        let half = 0.5 * k.limits.fov_h - self.config.view_margin_rad;
        let r = uniform(rng, r1 * r1, r2 * r2).sqrt();
        let a = uniform(rng, -half, half);
        let p = k.ground_pose().to_parent([r * a.cos(), r * a.sin()]);
        self.usable(p).then_some(p)
    }

    /// Whether episode `index` has a walking human.
    pub fn is_moving(&self, index: u64) -> bool {
        let s = self.config.moving_share;
        ((index + 1) as f64 * s).floor() > (index as f64 * s).floor()
    }

    /// Episode `index` (a pure function of the seed and the index). Robot and human (and
    /// the human's second spot and path) are placed inside the Kinect's usable view, so
    /// the context condition can see both; the bearing of the human from the robot is
    /// uniform over the full circle and the distance uniform in `distance_m`.
    pub fn episode(&self, index: u64) -> Result<EpisodeSpec, TaskError> {
        let c = &self.config;
        let mut rng = ChaCha8Rng::seed_from_u64(c.seed);
        rng.set_stream(index);
        let seed = rng.next_u64();
        let moving = self.is_moving(index);
        const OUTER: u32 = 50;
        const INNER: u32 = 4000;
        let mut d = 0.0;
        for _ in 0..OUTER {
            d = uniform(&mut rng, c.distance_m[0], c.distance_m[1]);
            let bearing = uniform(&mut rng, -PI, PI);
            for _ in 0..INNER {
                let Some(robot) = self.sample_in_view(&mut rng) else {
                    continue;
                };
                let phi = uniform(&mut rng, -PI, PI);
                let human = [robot[0] + d * phi.cos(), robot[1] + d * phi.sin()];
                if !self.usable(human) {
                    continue;
                }
                let walk = if moving {
                    match self.sample_walk(&mut rng, robot, human) {
                        Some(w) => Some(w),
                        None => continue,
                    }
                } else {
                    None
                };
                let robot_start = Pose2::new(robot[0], robot[1], phi - bearing);
                let human = SimHuman { start: human, walk };
                return Ok(self.custom_episode(index, seed, robot_start, human));
            }
        }
        Err(TaskError::NoPlacement {
            index,
            distance: d,
            attempts: OUTER * INNER,
        })
    }

    /// A hand-placed episode (tests, demonstrations): computes the reference time and
    /// the time limit. A reference time beyond the timeout is reported as the timeout.
    pub fn custom_episode(
        &self,
        index: u64,
        seed: u64,
        robot_start: Pose2,
        human: SimHuman,
    ) -> EpisodeSpec {
        let c = &self.config;
        let optimal_s = self
            .reference
            .meeting_time(&robot_start, &human, self.dt_s, c.timeout_s)
            .unwrap_or(c.timeout_s);
        EpisodeSpec {
            index,
            seed,
            robot_start,
            human,
            optimal_s,
            time_limit_s: (c.time_factor * optimal_s + c.time_slack_s).min(c.timeout_s),
        }
    }

    fn sample_walk(
        &self,
        rng: &mut ChaCha8Rng,
        robot: [f64; 2],
        human: [f64; 2],
    ) -> Option<HumanWalk> {
        let c = &self.config;
        for _ in 0..20 {
            let len = uniform(rng, c.walk_length_m[0], c.walk_length_m[1]);
            let psi = uniform(rng, -PI, PI);
            let goal = [human[0] + len * psi.cos(), human[1] + len * psi.sin()];
            let dg = distance(robot, goal);
            if self.usable(goal)
                && dg >= c.distance_m[0]
                && dg <= c.distance_m[1]
                && point_segment_distance(robot, human, goal) >= c.path_clearance_m
            {
                return Some(HumanWalk {
                    goal,
                    speed: uniform(rng, c.human_speed_mps[0], c.human_speed_mps[1]),
                    start_s: uniform(rng, c.walk_start_s[0], c.walk_start_s[1]),
                });
            }
        }
        None
    }
}
