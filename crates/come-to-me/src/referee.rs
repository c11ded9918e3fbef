//! The referee: judges each step of an episode on the TRUE state (the success
//! predicate, the fall, the time limit and timeout, the shaped reward) and writes the
//! [`EpisodeOutcome`] at the end. One type for every world, headless or on the bus.

use super::body::Body;
use super::episode::TaskConfig;
use super::gait::WalkVelocity;
use super::observation::Condition;
use super::outcome::{EpisodeOutcome, Termination};
use super::world::ComeToMeWorld;
use ambit_geom::Pose2;

/// Judges the steps of one episode at a time: the return so far and, once it has
/// ended, the outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Referee {
    config: TaskConfig,
    condition: Condition,
    return_sum: f64,
    outcome: Option<EpisodeOutcome>,
}

impl Referee {
    /// A referee of the task `config`; `condition` only labels the outcomes.
    pub fn new(config: TaskConfig, condition: Condition) -> Self {
        Self {
            config,
            condition,
            return_sum: 0.0,
            outcome: None,
        }
    }

    /// Starts a new episode.
    pub fn reset(&mut self) {
        self.return_sum = 0.0;
        self.outcome = None;
    }

    /// The task settings it judges by.
    pub fn config(&self) -> &TaskConfig {
        &self.config
    }
    /// The condition the outcomes are labelled with.
    pub fn condition(&self) -> Condition {
        self.condition
    }
    /// The sum of the rewards so far this episode.
    pub fn return_sum(&self) -> f64 {
        self.return_sum
    }
    /// The outcome, once the episode has ended.
    pub fn outcome(&self) -> Option<EpisodeOutcome> {
        self.outcome
    }

    /// The success predicate: the robot (true map pose) has come to the human (true
    /// map position, m): within the success radius, facing within the tolerance,
    /// stopped (body speed and yaw rate, robot frame, under the thresholds) and not
    /// fallen.
    pub fn reached(
        &self,
        robot: &Pose2,
        human: [f64; 2],
        velocity: WalkVelocity,
        fallen: bool,
    ) -> bool {
        let c = &self.config;
        let (d, b) = robot.range_bearing(human);
        !fallen
            && d <= c.success_radius_m
            && b.abs() <= c.facing_tolerance_rad
            && velocity.vx.hypot(velocity.vy) <= c.stop_speed_mps
            && velocity.vtheta.abs() <= c.stop_yaw_rate_rps
    }

    /// How an episode with `time_limit_s` ends at episode time `t_s` (`None`: it goes
    /// on), from whether the robot fell and whether it has come to the human, and the
    /// reward added to the step's shaping reward (fall and timeout penalties, success
    /// or late bonus).
    pub fn termination(
        &self,
        fallen: bool,
        reached: bool,
        t_s: f64,
        time_limit_s: f64,
    ) -> (Option<Termination>, f64) {
        let r = &self.config.reward;
        if fallen {
            (Some(Termination::Fell), -r.fall_penalty)
        } else if reached {
            let bonus = if t_s <= time_limit_s + 1e-9 {
                r.success_bonus
            } else {
                r.late_bonus
            };
            (Some(Termination::Reached), bonus)
        } else if t_s >= self.config.timeout_s - 1e-9 {
            (Some(Termination::Timeout), -r.timeout_penalty)
        } else {
            (None, 0.0)
        }
    }

    /// Steps `world` under `cmd` and judges the step: its reward (the terminal bonus
    /// or penalty included on the last step) and, on the last step, the outcome. After
    /// the end it steps nothing and returns the outcome again with reward 0.
    pub fn step<B: Body>(
        &mut self,
        world: &mut ComeToMeWorld<B>,
        cmd: B::Command,
    ) -> Result<(f64, Option<EpisodeOutcome>), B::Error> {
        if let Some(o) = self.outcome {
            return Ok((0.0, Some(o)));
        }
        let prev = world.robot_pose();
        world.try_step(cmd)?;
        Ok(self.judge(&prev, world))
    }

    /// Judges the step that has just taken `world`'s robot from the true map pose
    /// `prev`: the step's reward and, on the last step, the outcome.
    pub fn judge<B: Body>(
        &mut self,
        prev: &Pose2,
        world: &ComeToMeWorld<B>,
    ) -> (f64, Option<EpisodeOutcome>) {
        let spec = world.episode();
        let now = world.robot_pose();
        let human = world.human_position();
        let mut reward = self
            .config
            .reward
            .step(prev, &now, human, world.config().dt_s);
        let t = world.time_s();
        let fallen = world.fallen();
        let reached = !fallen && self.reached(&now, human, world.body_velocity(), fallen);
        let (termination, end_reward) = self.termination(fallen, reached, t, spec.time_limit_s);
        reward += end_reward;
        self.return_sum += reward;
        if let Some(termination) = termination {
            let (d, b) = now.range_bearing(human);
            let odo = world.odometry();
            self.outcome = Some(EpisodeOutcome {
                index: spec.index,
                condition: self.condition,
                moving_human: spec.moving_human(),
                termination,
                time_s: t,
                optimal_s: spec.optimal_s,
                time_limit_s: spec.time_limit_s,
                return_sum: self.return_sum,
                steps: world.steps(),
                walked_m: world.walked_m(),
                final_distance_m: d,
                final_bearing_rad: b,
                odometry_error_m: (now.x - odo.x).hypot(now.y - odo.y),
            });
        }
        (reward, self.outcome)
    }
}
