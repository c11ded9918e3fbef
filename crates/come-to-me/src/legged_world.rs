//! The come-to-me world of the bus version: the robot's TRUE ground pose is the walk
//! engine's leg odometry, increment by increment, slipped with the headless body's
//! [`SlipModel`]; the human, the head camera, the reward and the referee are the
//! headless ones ([`ComeToMeTask`], [`RewardConfig`](super::reward::RewardConfig)).
//! Pure: no bus, no clock; the `task.come_to_me` actor steps it once per 20 ms tick.

use super::body::SlipModel;
use super::episode::{ComeToMeTask, EpisodeSpec};
use super::error::TaskError;
use super::gait::WalkVelocity;
use super::head_camera::Sighting;
use super::observation::Condition;
use super::outcome::EpisodeOutcome;
use super::world::{STREAM_BODY, STREAM_HEAD, WorldConfig, stream};
use ambit_geom::Pose2;
use rand_chacha::ChaCha8Rng;

/// One leg-odometry sample of the walk engine: its pose in the odometry frame and its
/// body velocity in the robot frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegOdometry {
    /// Pose in the walk's odometry frame.
    pub pose: Pose2,
    /// Body velocity, robot frame (m/s, rad/s).
    pub velocity: WalkVelocity,
}

/// What one step produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeggedStep {
    /// The step's reward (terminal bonus or penalty included on the last step).
    pub reward: f64,
    /// Set on the episode's last step.
    pub outcome: Option<EpisodeOutcome>,
}

/// The world of one episode at a time, driven by leg odometry.
#[derive(Debug, Clone)]
pub struct LeggedWorld {
    task: ComeToMeTask,
    config: WorldConfig,
    condition: Condition,
    spec: EpisodeSpec,
    slip: SlipModel,
    rng_body: ChaCha8Rng,
    rng_head: ChaCha8Rng,
    truth: Pose2,
    odometry: Pose2,
    last_leg: Option<Pose2>,
    velocity: WalkVelocity,
    human_now: [f64; 2],
    sighting: Option<Sighting>,
    time_s: f64,
    steps: u64,
    walked_m: f64,
    return_sum: f64,
    fallen: bool,
    outcome: Option<EpisodeOutcome>,
}

impl LeggedWorld {
    /// A world at the start of `spec`; `condition` only labels the outcomes.
    pub fn new(
        task: ComeToMeTask,
        config: WorldConfig,
        condition: Condition,
        spec: &EpisodeSpec,
    ) -> Result<Self, TaskError> {
        config.validate()?;
        let mut rng_body = stream(spec.seed, STREAM_BODY);
        let slip = SlipModel::new(config.body.slip, &mut rng_body);
        let mut w = Self {
            task,
            config,
            condition,
            spec: *spec,
            slip,
            rng_body,
            rng_head: stream(spec.seed, STREAM_HEAD),
            truth: spec.robot_start,
            odometry: spec.robot_start,
            last_leg: None,
            velocity: WalkVelocity::STOP,
            human_now: spec.human.start,
            sighting: None,
            time_s: 0.0,
            steps: 0,
            walked_m: 0.0,
            return_sum: 0.0,
            fallen: false,
            outcome: None,
        };
        w.reset(spec);
        Ok(w)
    }

    /// Starts `spec`: the robot stands at its start pose (a person carried it there),
    /// the slip biases are drawn anew. The walk's odometry frame carries on (the next
    /// increment is measured from the last sample), so nothing downstream jumps.
    pub fn reset(&mut self, spec: &EpisodeSpec) {
        self.spec = *spec;
        self.rng_body = stream(spec.seed, STREAM_BODY);
        self.rng_head = stream(spec.seed, STREAM_HEAD);
        self.slip = SlipModel::new(self.config.body.slip, &mut self.rng_body);
        self.truth = spec.robot_start;
        self.odometry = spec.robot_start;
        self.velocity = WalkVelocity::STOP;
        self.human_now = spec.human.start;
        self.time_s = 0.0;
        self.steps = 0;
        self.walked_m = 0.0;
        self.return_sum = 0.0;
        self.fallen = false;
        self.outcome = None;
        self.sense();
    }

    fn sense(&mut self) {
        self.sighting =
            self.config
                .head_camera
                .measure(&self.truth, self.human_now, &mut self.rng_head);
    }

    /// Advances one `dt`: the leg odometry's increment since the previous sample (none
    /// on the first) moves the true pose through the slip model; `fell` is the
    /// external fall detector (the walk's ZMP test). Then the human, the head camera,
    /// the reward and the referee, exactly as the headless
    /// [`EpisodeRun::step`](super::EpisodeRun::step). After the end it changes nothing.
    pub fn step(&mut self, leg: Option<LegOdometry>, fell: bool) -> LeggedStep {
        if let Some(o) = self.outcome {
            return LeggedStep {
                reward: 0.0,
                outcome: Some(o),
            };
        }
        let prev = self.truth;
        if let Some(leg) = leg {
            if let Some(last) = self.last_leg {
                let inc = last.between(&leg.pose);
                // `between` gives the translation in the previous frame; the slip model
                // takes it along the turn's midpoint heading (its arc form).
                let (s, c) = (-0.5 * inc.theta).sin_cos();
                let (dx, dy) = (c * inc.x - s * inc.y, s * inc.x + c * inc.y);
                self.truth =
                    self.truth
                        .compose(&self.slip.apply(dx, dy, inc.theta, &mut self.rng_body));
                self.odometry = self.odometry.compose(&inc);
                self.walked_m += inc.x.hypot(inc.y);
            }
            self.last_leg = Some(leg.pose);
            self.velocity = leg.velocity;
        }
        self.fallen |= fell;
        let dt = self.config.dt_s;
        self.steps += 1;
        self.time_s = self.steps as f64 * dt;
        self.human_now = self.spec.human.position_at(self.time_s);
        self.sense();

        let cfg = *self.task.config();
        let mut reward = cfg.reward.step(&prev, &self.truth, self.human_now, dt);
        let t = self.time_s;
        let reached = !self.fallen
            && self
                .task
                .reached_state(&self.truth, self.human_now, self.velocity, false);
        let (termination, end_reward) =
            self.task
                .referee(self.fallen, reached, t, self.spec.time_limit_s);
        reward += end_reward;
        self.return_sum += reward;
        if let Some(termination) = termination {
            let (d, b) = self.truth.range_bearing(self.human_now);
            self.outcome = Some(EpisodeOutcome {
                index: self.spec.index,
                condition: self.condition,
                moving_human: self.spec.moving_human(),
                termination,
                time_s: t,
                optimal_s: self.spec.optimal_s,
                time_limit_s: self.spec.time_limit_s,
                return_sum: self.return_sum,
                steps: self.steps,
                walked_m: self.walked_m,
                final_distance_m: d,
                final_bearing_rad: b,
                odometry_error_m: self.odometry_error_m(),
            });
        }
        LeggedStep {
            reward,
            outcome: self.outcome,
        }
    }

    /// The task (episode generator, referee).
    pub fn task(&self) -> &ComeToMeTask {
        &self.task
    }
    /// The world configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }
    /// The episode being simulated.
    pub fn episode(&self) -> &EpisodeSpec {
        &self.spec
    }
    /// The robot's true map pose.
    pub fn robot_pose(&self) -> Pose2 {
        self.truth
    }
    /// Dead reckoning from the episode's start pose (what the legs believe), map frame.
    pub fn odometry(&self) -> Pose2 {
        self.odometry
    }
    /// Position drift of the dead reckoning, m.
    pub fn odometry_error_m(&self) -> f64 {
        (self.truth.x - self.odometry.x).hypot(self.truth.y - self.odometry.y)
    }
    /// The body velocity of the last leg-odometry sample, robot frame.
    pub fn body_velocity(&self) -> WalkVelocity {
        self.velocity
    }
    /// The human's true map position, m.
    pub fn human_position(&self) -> [f64; 2] {
        self.human_now
    }
    /// The head camera's sighting this step, if any.
    pub fn sighting(&self) -> Option<Sighting> {
        self.sighting
    }
    /// Episode time, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }
    /// Whether the robot has fallen this episode.
    pub fn fallen(&self) -> bool {
        self.fallen
    }
    /// The outcome once the episode has ended.
    pub fn outcome(&self) -> Option<EpisodeOutcome> {
        self.outcome
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::SlipConfig;
    use crate::human::SimHuman;
    use crate::outcome::Termination;
    use crate::{TaskConfig, WorldConfig};

    fn quiet() -> WorldConfig {
        let mut w = WorldConfig::default();
        w.body.slip = SlipConfig {
            scale_bias_sd: 0.0,
            yaw_bias_sd_per_m: 0.0,
            turn_scale_bias_sd: 0.0,
            position_rw: 0.0,
            yaw_rw: 0.0,
        };
        w
    }

    fn world(wc: WorldConfig) -> LeggedWorld {
        let task = ComeToMeTask::new(TaskConfig::default(), &wc).unwrap();
        // Human 1 m straight ahead of a robot at (1, 0) facing +x.
        let spec = task.custom_episode(
            0,
            7,
            Pose2::new(1.0, 0.0, 0.0),
            SimHuman {
                start: [2.0, 0.0],
                walk: None,
            },
        );
        LeggedWorld::new(task, wc, Condition::Context, &spec).unwrap()
    }

    fn leg(x: f64, y: f64, th: f64, vx: f64) -> Option<LegOdometry> {
        Some(LegOdometry {
            pose: Pose2::new(x, y, th),
            velocity: WalkVelocity::new(vx, 0.0, 0.0),
        })
    }

    #[test]
    fn without_slip_the_truth_follows_the_odometry_increments_from_the_start_pose() {
        let mut w = world(quiet());
        // The odometry frame is anywhere: only increments count.
        w.step(leg(5.0, 5.0, 1.0, 0.1), false);
        assert_eq!(w.robot_pose(), Pose2::new(1.0, 0.0, 0.0));
        // 0.1 m forward in the odometry frame's heading 1 rad, then a 0.2 rad turn.
        let (s, c) = 1f64.sin_cos();
        w.step(leg(5.0 + 0.1 * c, 5.0 + 0.1 * s, 1.2, 0.1), false);
        let p = w.robot_pose();
        assert!((p.x - 1.1).abs() < 1e-12 && p.y.abs() < 1e-12, "{p:?}");
        assert!((p.theta - 0.2).abs() < 1e-12);
        assert_eq!(w.odometry_error_m(), 0.0);
        // Reward, hand-computed: 0.1 m toward a human straight ahead, 20 ms:
        // 10 * 0.1 - 0.5 * 0.02 = 0.99.
        let mut w2 = world(quiet());
        w2.step(leg(0.0, 0.0, 0.0, 0.0), false);
        let r = w2.step(leg(0.1, 0.0, 0.0, 0.1), false).reward;
        assert!((r - (10.0 * 0.1 - 0.5 * 0.02)).abs() < 1e-12, "{r}");
    }

    #[test]
    fn slip_makes_the_truth_drift_from_the_odometry() {
        let mut w = world(WorldConfig::default());
        w.step(leg(0.0, 0.0, 0.0, 0.0), false);
        for k in 1..=100 {
            w.step(leg(0.005 * k as f64, 0.0, 0.0, 0.25), false);
        }
        // 0.5 m walked: drift of the order of 5 % scale bias + 1 cm/sqrt(m) noise.
        assert!(w.odometry_error_m() > 1e-4, "{}", w.odometry_error_m());
        assert!(w.odometry_error_m() < 0.1, "{}", w.odometry_error_m());
    }

    #[test]
    fn reaching_stopped_and_facing_ends_in_success_and_a_fall_ends_in_fell() {
        let mut w = world(quiet());
        w.step(leg(0.0, 0.0, 0.0, 0.0), false);
        // Walk 0.7 m (to 0.3 m from the human) while moving, then stop.
        let mut last = None;
        for k in 1..=70 {
            last = w.step(leg(0.01 * k as f64, 0.0, 0.0, 0.5), false).outcome;
            assert!(last.is_none(), "moving: not reached");
        }
        let out = w.step(leg(0.7, 0.0, 0.0, 0.0), false).outcome;
        let o = out.expect("stopped within 0.35 m, facing");
        assert_eq!(o.termination, Termination::Reached);
        assert!(o.success() && last.is_none());
        assert!((o.final_distance_m - 0.3).abs() < 1e-9);

        let mut w = world(quiet());
        let o = w.step(None, true).outcome.unwrap();
        assert_eq!(o.termination, Termination::Fell);
        assert!(!o.success());
    }
}
