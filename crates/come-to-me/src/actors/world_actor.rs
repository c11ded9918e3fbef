//! `task.come_to_me` ([`ComeToMeActor`]): the world and referee of the come-to-me graph.
//!
//! Each tick (50 Hz) it steps a [`ComeToMeWorld`] around a [`LegOdometryBody`] with the
//! walk's leg odometry and fall signal, judges the step with the [`Referee`], and
//! publishes:
//! - `human_truth` (HumanState, map): the human where the task says (for kinect_sim);
//! - `robot_truth` (Pose, map): the robot's true ground pose;
//! - `head_camera` (HumanState, robot frame): the head camera's sighting, `visible` 0/1;
//! - `reward` (LearnerTelemetry): the step's reward, `done = 1` on an episode's last step;
//! - `episode` (TaskEpisode): START when an episode begins (walk, fusion, belief and
//!   kinect_sim restart on it), END with the outcome and the run's progress.
//!
//! It reads `odometry` (Odometry, odom frame: the walk's footsteps), `stability`
//! (Stability: the walk's ZMP margin, a fall when outside) and optionally
//! `balance_stability` (the balancer's CoM margin), `belief` (HumanState: the robot's
//! belief, for the paths' visibility) and `estimate` (Pose, map: fusion's robot pose,
//! for the localisation error). Mark `odometry`, `stability`, `belief` and `estimate`
//! as feedback subscriptions (they close loops through this actor).
//!
//! On a physical body (`sim.mujoco`) subscribe `physics` (BodyTruth, feedback) and leave
//! `stability` out: the robot's true pose is then the simulator's (its movement since the
//! episode's first sample, from the start the task placed it at; the simulator resets to
//! its keyframe on each episode START) and a fall is the simulator's (`fallen`).
//!
//! The run ends (`request_stop`, one tick after the last episode's end) when the
//! episode budget is spent or `stop_after_criterion` episodes after the criterion. `results.come_to_me` is in
//! [`super::world_actor_report`].

use std::time::Instant;

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{
    BodyTruth, Frame, HumanState, LearnerTelemetry, Odometry, Pose, Quat, Stability, TaskEpisode,
    Vec3,
};
use rand::RngCore;
use serde::Deserialize;

use super::world_actor_report::{PathRecorder, RunLog};
use crate::criterion::CriterionTracker;
use crate::episode::{ComeToMeTask, TaskConfig};
use crate::gait::WalkVelocity;
use crate::legged_body::{LegInput, LegOdometry, LegOdometryBody};
use crate::observation::Condition;
use crate::outcome::Termination;
use crate::referee::Referee;
use crate::world::{ComeToMeWorld, WorldConfig};
use ambit_geom::Pose2;

/// The criterion: success rate >= `threshold` over `window` consecutive episodes.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CriterionConfig {
    /// Window, episodes (20).
    pub window: usize,
    /// Success rate, 0..1 (0.9).
    pub threshold: f64,
    /// Window of the final success rate, episodes (50).
    pub final_window: usize,
}

impl Default for CriterionConfig {
    fn default() -> Self {
        Self {
            window: 20,
            threshold: 0.9,
            final_window: 50,
        }
    }
}

fn default_path_every() -> u32 {
    5
}

/// Config of `task.come_to_me`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComeToMeActorConfig {
    /// The condition the learner runs in (labels the outcomes): `"context"` or
    /// `"no_context"`; the belief actor's condition decides what the robot sees.
    pub condition: Condition,
    /// Episode budget (the experiment: 400).
    pub episodes: u64,
    /// End the run this many episodes after the criterion is met; absent: spend the
    /// whole budget.
    #[serde(default)]
    pub stop_after_criterion: Option<u64>,
    /// Seed of the episode generator; absent: drawn from the run's seed, so
    /// `ambit run --seed S` gives both conditions the same placements.
    #[serde(default)]
    pub seed: Option<u64>,
    /// The task (placements, success, time limit, reward); its `seed` must stay 0
    /// (use `seed` above).
    #[serde(default)]
    pub task: TaskConfig,
    /// The world (gait limits, slip, head camera, the Kinect's pose for placements).
    #[serde(default)]
    pub world: WorldConfig,
    /// The learning criterion.
    #[serde(default)]
    pub criterion: CriterionConfig,
    /// A fall is a stability margin below minus this, m (0: the ZMP or CoM leaving the
    /// support polygon at all).
    #[serde(default)]
    pub fall_margin_m: f64,
    /// Path samples every this many ticks (5 = 0.1 s).
    #[serde(default = "default_path_every")]
    pub path_every_ticks: u32,
}

/// The run's episodes: the task, the world around the legs the walk reports, and its
/// referee.
struct Run {
    task: ComeToMeTask,
    world: ComeToMeWorld<LegOdometryBody>,
    referee: Referee,
}

/// The `task.come_to_me` actor.
pub struct ComeToMeActor {
    config: ComeToMeActorConfig,
    run: Option<Run>,
    tracker: CriterionTracker,
    log: RunLog,
    paths: PathRecorder,
    odometry: Sub<Odometry>,
    stability: Sub<Stability>,
    balance_stability: Sub<Stability>,
    physics: Sub<BodyTruth>,
    belief: Sub<HumanState>,
    estimate: Sub<Pose>,
    human_truth: Pub<HumanState>,
    robot_truth: Pub<Pose>,
    head_camera: Pub<HumanState>,
    reward: Pub<LearnerTelemetry>,
    episode: Pub<TaskEpisode>,
    step_in_episode: u64,
    stop_at: Option<u64>,
    done: bool,
    wall_start: Option<Instant>,
    wall_s: f64,
    sim_s: f64,
}

impl ComeToMeActor {
    fn make_run(c: &ComeToMeActorConfig, seed: u64) -> Result<Run, ActorError> {
        let cfg = |e: crate::TaskError| ActorError::Config(format!("task.come_to_me: {e}"));
        let task = ComeToMeTask::new(TaskConfig { seed, ..c.task }, &c.world).map_err(cfg)?;
        let first = task.episode(0).map_err(cfg)?;
        let body = LegOdometryBody::new(c.world.body.slip);
        // The graph's perception.kinect_sim and fusion.pose are the context: the world
        // only referees and reports the head camera.
        let world = ComeToMeWorld::with_body(c.world, &first, body)
            .map_err(cfg)?
            .own_camera_only();
        Ok(Run {
            referee: Referee::new(*task.config(), c.condition),
            task,
            world,
        })
    }

    fn publish_episode(&mut self, phase: u32) -> Result<(), ActorError> {
        let r = self.run.as_ref().expect("built in start");
        let spec = *r.world.episode();
        let outcome = r.referee.outcome().filter(|_| phase == TaskEpisode::END);
        let (budget, to_crit) = (
            self.config.episodes,
            self.tracker.episodes_to_criterion().unwrap_or(0),
        );
        let rate = self.tracker.window_success_rate();
        self.episode.publish_with(|m| {
            m.episode = spec.index;
            m.budget = budget;
            m.episodes_to_criterion = to_crit;
            m.phase = phase;
            m.moving_human = u32::from(spec.moving_human());
            m.optimal_s = spec.optimal_s;
            m.time_limit_s = spec.time_limit_s;
            m.window_success_rate = rate;
            m.start_x = spec.robot_start.x;
            m.start_y = spec.robot_start.y;
            m.start_yaw = spec.robot_start.theta;
            if let Some(o) = outcome {
                m.termination = match o.termination {
                    Termination::Reached => TaskEpisode::REACHED,
                    Termination::Fell => TaskEpisode::FELL,
                    Termination::Timeout => TaskEpisode::TIMEOUT,
                };
                m.success = u32::from(o.success());
                m.time_s = o.time_s;
                m.episode_return = o.return_sum;
            }
        })
    }

    fn publish_world(&mut self) -> Result<(), ActorError> {
        let w = &self.run.as_ref().expect("built in start").world;
        let robot = w.robot_pose();
        let human = w.human_position();
        let (d, b) = robot.range_bearing(human);
        self.robot_truth.publish_with(|m| {
            m.position = Vec3::new(robot.x, robot.y, 0.0);
            m.orientation = Quat::from_yaw(robot.theta);
            m.covariance = [0.0; 36];
        })?;
        // The beckoning human faces the robot.
        let facing = (robot.y - human[1]).atan2(robot.x - human[0]);
        self.human_truth.publish_with(|m| {
            m.tracking_id = 1;
            m.position = Vec3::new(human[0], human[1], 0.0);
            m.heading = facing;
            m.distance = d;
            m.bearing = b;
            m.visible = 1;
        })?;
        let sighting = w.sighting();
        self.head_camera.publish_with(|m| {
            m.tracking_id = 1;
            match sighting {
                Some(s) => {
                    let (sb, cb) = s.bearing.sin_cos();
                    m.position = Vec3::new(s.distance * cb, s.distance * sb, 0.0);
                    m.distance = s.distance;
                    m.bearing = s.bearing;
                    m.visible = 1;
                }
                None => {
                    m.position = Vec3::default();
                    m.distance = 0.0;
                    m.bearing = 0.0;
                    m.visible = 0;
                }
            }
        })
    }
}

fn leg_odometry(o: &Odometry) -> Option<LegOdometry> {
    let ok = [
        o.position.x,
        o.position.y,
        o.linear_velocity.x,
        o.linear_velocity.y,
        o.angular_velocity.z,
    ]
    .iter()
    .all(|v| v.is_finite())
        && o.orientation.w.is_finite();
    ok.then(|| LegOdometry {
        pose: Pose2::new(o.position.x, o.position.y, o.orientation.yaw()),
        velocity: WalkVelocity::new(
            o.linear_velocity.x,
            o.linear_velocity.y,
            o.angular_velocity.z,
        ),
    })
}

impl Actor for ComeToMeActor {
    const KIND: &'static str = "task.come_to_me";
    type Config = ComeToMeActorConfig;

    fn new(c: ComeToMeActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        if c.episodes == 0 {
            return Err(ActorError::Config(
                "task.come_to_me: episodes = 0; give the episode budget (the experiment uses 400)"
                    .into(),
            ));
        }
        if c.task.seed != 0 {
            return Err(ActorError::Config(format!(
                "task.come_to_me: task.seed = {} is not used; set `seed` (or none: the run's seed)",
                c.task.seed
            )));
        }
        if !(c.fall_margin_m.is_finite() && (0.0..=0.1).contains(&c.fall_margin_m)) {
            return Err(ActorError::Config(format!(
                "task.come_to_me: fall_margin_m = {} must be within [0, 0.1] m",
                c.fall_margin_m
            )));
        }
        let cr = c.criterion;
        if cr.window == 0 || cr.final_window == 0 || !(cr.threshold > 0.0 && cr.threshold <= 1.0) {
            return Err(ActorError::Config(format!(
                "task.come_to_me: criterion {{ window = {}, threshold = {}, final_window = {} }}: windows >= 1 episode, threshold in (0, 1]",
                cr.window, cr.threshold, cr.final_window
            )));
        }
        if c.path_every_ticks == 0 {
            return Err(ActorError::Config(
                "task.come_to_me: path_every_ticks = 0; give >= 1 tick".into(),
            ));
        }
        // Validates task and world (and that episode 0 can be placed).
        Self::make_run(&c, 1)?;
        let mut human_truth = ports.publish("human_truth")?;
        human_truth.set_frame(Frame::Map);
        let mut robot_truth = ports.publish("robot_truth")?;
        robot_truth.set_frame(Frame::Map);
        let mut head_camera = ports.publish("head_camera")?;
        head_camera.set_frame(Frame::Robot);
        let mut episode = ports.publish("episode")?;
        episode.set_frame(Frame::Map);
        let max_steps = (c.task.timeout_s / c.world.dt_s).ceil() as usize + 2;
        Ok(Self {
            tracker: CriterionTracker::new(cr.window, cr.threshold, cr.final_window)
                .with_episodes(c.episodes as usize),
            log: RunLog::with_capacity(c.episodes as usize),
            paths: PathRecorder::new(
                max_steps / c.path_every_ticks as usize + 2,
                c.path_every_ticks,
            ),
            run: None,
            odometry: ports.subscribe("odometry")?,
            stability: ports.subscribe("stability")?,
            balance_stability: ports.subscribe("balance_stability")?,
            physics: ports.subscribe_if_wired("physics")?,
            belief: ports.subscribe("belief")?,
            estimate: ports.subscribe("estimate")?,
            human_truth,
            robot_truth,
            head_camera,
            reward: ports.publish("reward")?,
            episode,
            step_in_episode: 0,
            stop_at: None,
            done: false,
            wall_start: None,
            wall_s: 0.0,
            sim_s: 0.0,
            config: c,
        })
    }

    fn start(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let period = ctx.period_s();
        if (period - self.config.world.dt_s).abs() > 1e-9 {
            return Err(ActorError::Config(format!(
                "task.come_to_me: world.dt_s = {} s but the actor ticks every {period} s: set rate_hz = {}",
                self.config.world.dt_s,
                1.0 / self.config.world.dt_s
            )));
        }
        let seed = match self.config.seed {
            Some(s) => s,
            None => ctx.rng().next_u64(),
        };
        self.run = Some(Self::make_run(&self.config, seed)?);
        self.wall_start = Some(Instant::now());
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        if self.run.is_none() {
            // Dry runs skip `start`.
            self.start(ctx)?;
        }
        self.sim_s = ctx.now_ns() as f64 * 1e-9 + ctx.period_s();
        let leg = self.odometry.latest()?.and_then(leg_odometry);
        let tol = self.config.fall_margin_m;
        let mut fell = false;
        for sub in [&mut self.stability, &mut self.balance_stability] {
            sub.drain(|s| fell |= s.margin_m.is_finite() && s.margin_m < -tol)?;
        }
        let physics = self.physics.latest()?.map(|t| {
            fell |= t.fallen != 0;
            let p = t.base_position;
            Pose2::new(p.x, p.y, t.base_orientation.yaw())
        });
        let belief_vis = self.belief.latest()?.map(|b| b.visible);
        let estimate = self
            .estimate
            .latest()?
            .map(|p| (p.position.x, p.position.y));
        if self.done {
            // Stopping one tick after the last episode's end lets every actor
            // downstream (the learner's terminal update) see it.
            ctx.request_stop();
            return Ok(());
        }
        if ctx.tick_index() == 0 {
            self.publish_episode(TaskEpisode::START)?;
            let r = self.run.as_ref().expect("built in start");
            self.paths.begin(&r.world, belief_vis);
            return self.publish_world();
        }
        let r = self.run.as_mut().expect("built in start");
        let input = LegInput {
            odometry: leg,
            fell,
            physics,
        };
        let Ok((reward, outcome)) = r.referee.step(&mut r.world, input);
        let (episode, step_i) = (r.world.episode().index, self.step_in_episode);
        self.step_in_episode += 1;
        let done = outcome.is_some();
        self.reward.publish_with(|m| {
            m.episode = episode;
            m.step = step_i;
            m.reward = reward;
            m.done = u32::from(done);
        })?;
        let r = self.run.as_ref().expect("built in start");
        let radius = r.task.config().success_radius_m;
        self.log.sample(&r.world, radius, estimate);
        self.paths.record(&r.world, done, belief_vis);
        if let Some(outcome) = outcome {
            let had = self.tracker.episodes_to_criterion().is_some();
            self.tracker.push(outcome);
            let met_now = !had && self.tracker.episodes_to_criterion().is_some();
            self.log.end_episode(&outcome);
            let last_budget = outcome.index + 1 >= self.config.episodes;
            if met_now && let Some(k) = self.config.stop_after_criterion {
                self.stop_at = Some(outcome.index + 1 + k);
            }
            let last = last_budget || self.stop_at.is_some_and(|s| outcome.index + 1 >= s);
            self.paths.end_episode(outcome.index, met_now, last);
            self.publish_episode(TaskEpisode::END)?;
            if last {
                self.done = true;
                return Ok(());
            }
            let r = self.run.as_mut().expect("built in start");
            let next = r
                .task
                .episode(outcome.index + 1)
                .map_err(|e| ActorError::other(format!("task.come_to_me: {e}")))?;
            r.world.reset(&next);
            r.referee.reset();
            self.step_in_episode = 0;
            self.publish_episode(TaskEpisode::START)?;
            let r = self.run.as_ref().expect("built in start");
            self.paths.begin(&r.world, belief_vis);
        }
        self.publish_world()
    }

    fn stop(&mut self, _ctx: &mut Context) {
        if let Some(t) = self.wall_start {
            self.wall_s = t.elapsed().as_secs_f64();
        }
    }

    fn results(&self) -> Option<serde_json::Value> {
        let wall = if self.wall_s > 0.0 {
            self.wall_s
        } else {
            self.wall_start.map_or(0.0, |t| t.elapsed().as_secs_f64())
        };
        Some(serde_json::json!({
            "come_to_me": super::world_actor_report::results(
                &self.config, &self.tracker, &self.log, &self.paths, self.sim_s, wall,
            )
        }))
    }
}
