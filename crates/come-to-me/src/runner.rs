//! The headless episode runner: a policy drives the world until the task says stop.

use super::episode::ComeToMeTask;
use super::gait::WalkVelocity;
use super::observation::{Condition, Observation, Visibility};
use super::outcome::EpisodeOutcome;
use super::world::ComeToMeWorld;
use ambit_geom::Pose2;
use serde::{Deserialize, Serialize};

/// One step's result for a learner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// The observation after the step.
    pub observation: Observation,
    /// The reward of the step (terminal bonus/penalty included on the last one).
    pub reward: f64,
    /// Set on the last step.
    pub outcome: Option<EpisodeOutcome>,
}

/// An episode in progress: owns nothing, borrows the world and the task. Use
/// [`EpisodeRun::step`] for step-wise learners; [`run_episode`] for a whole episode.
pub struct EpisodeRun<'a> {
    world: &'a mut ComeToMeWorld,
    task: &'a ComeToMeTask,
    condition: Condition,
    return_sum: f64,
    outcome: Option<EpisodeOutcome>,
}

impl<'a> EpisodeRun<'a> {
    /// Starts the episode the world was last reset to (see [`ComeToMeWorld::reset`]).
    /// The world must be at time 0.
    pub fn begin(
        world: &'a mut ComeToMeWorld,
        task: &'a ComeToMeTask,
        condition: Condition,
    ) -> Self {
        Self {
            world,
            task,
            condition,
            return_sum: 0.0,
            outcome: None,
        }
    }

    /// The current observation in this run's condition.
    pub fn observation(&self) -> Observation {
        self.world.observation(self.condition)
    }

    /// The world (read-only).
    pub fn world(&self) -> &ComeToMeWorld {
        self.world
    }

    /// Reports a fall detected outside the world (the bus version's ZMP test); the
    /// next [`EpisodeRun::step`] ends the episode as [`Termination::Fell`](super::outcome::Termination::Fell).
    pub fn fall(&mut self) {
        self.world.fall();
    }

    /// The outcome, once the episode has ended.
    pub fn outcome(&self) -> Option<EpisodeOutcome> {
        self.outcome
    }

    /// Applies `cmd` for one step. After the end it changes nothing and returns the
    /// outcome again with reward 0.
    pub fn step(&mut self, cmd: WalkVelocity) -> Transition {
        if let Some(o) = self.outcome {
            return Transition {
                observation: self.observation(),
                reward: 0.0,
                outcome: Some(o),
            };
        }
        let cfg = self.task.config();
        let prev: Pose2 = self.world.robot_pose();
        self.world.step(cmd);
        let now = self.world.robot_pose();
        let human = self.world.human_position();
        let mut reward = cfg
            .reward
            .step(&prev, &now, human, self.world.config().dt_s);
        let t = self.world.time_s();
        let spec = *self.world.episode();
        let fallen = self.world.fallen();
        let reached = !fallen && self.task.reached(self.world);
        let (termination, end_reward) = self.task.referee(fallen, reached, t, spec.time_limit_s);
        reward += end_reward;
        self.return_sum += reward;
        if let Some(termination) = termination {
            let (d, b) = self.task.true_range_bearing(self.world);
            let odo = self.world.odometry();
            self.outcome = Some(EpisodeOutcome {
                index: spec.index,
                condition: self.condition,
                moving_human: spec.moving_human(),
                termination,
                time_s: t,
                optimal_s: spec.optimal_s,
                time_limit_s: spec.time_limit_s,
                return_sum: self.return_sum,
                steps: self.world.steps(),
                walked_m: self.world.walked_m(),
                final_distance_m: d,
                final_bearing_rad: b,
                odometry_error_m: (now.x - odo.x).hypot(now.y - odo.y),
            });
        }
        Transition {
            observation: self.observation(),
            reward,
            outcome: self.outcome,
        }
    }
}

/// Runs the episode the world was last reset to, with `policy` choosing a walk command
/// from each observation (anything convertible into [`WalkVelocity`], e.g. an
/// `ambit_schemas::WalkCommand`).
pub fn run_episode<C: Into<WalkVelocity>>(
    world: &mut ComeToMeWorld,
    task: &ComeToMeTask,
    condition: Condition,
    policy: &mut impl FnMut(&Observation) -> C,
) -> EpisodeOutcome {
    run_episode_traced(world, task, condition, policy, None)
}

/// [`run_episode`], recording the top-down path into `trace` if given.
pub fn run_episode_traced<C: Into<WalkVelocity>>(
    world: &mut ComeToMeWorld,
    task: &ComeToMeTask,
    condition: Condition,
    policy: &mut impl FnMut(&Observation) -> C,
    mut trace: Option<&mut PathTrace>,
) -> EpisodeOutcome {
    if let Some(t) = trace.as_deref_mut() {
        t.begin(world);
    }
    let mut run = EpisodeRun::begin(world, task, condition);
    loop {
        let cmd = policy(&run.observation()).into();
        let tr = run.step(cmd);
        if let Some(t) = trace.as_deref_mut() {
            t.record(run.world());
        }
        if let Some(o) = tr.outcome {
            return o;
        }
    }
}

/// One sample of the top-down view.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PathSample {
    /// Episode time, s.
    pub t_s: f64,
    /// The robot's true map pose.
    pub robot: Pose2,
    /// The robot's odometry pose (same frame as `robot` at t = 0).
    pub odometry: Pose2,
    /// The human's true map position, m.
    pub human: [f64; 2],
    /// Head-camera visibility (no-context condition's state).
    pub own_visibility: Visibility,
    /// Kinect visibility (context condition's state).
    pub context_visibility: Visibility,
}

/// The top-down path of one episode (robot and human per step), for plots. Reserve the
/// capacity once ([`PathTrace::with_capacity`]); recording never grows it, so the step
/// loop stays allocation-free: samples beyond the capacity are counted, not stored.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PathTrace {
    /// Episode index.
    pub episode: u64,
    /// Samples, one per step (the first at t = 0).
    pub samples: Vec<PathSample>,
    /// Samples that did not fit.
    pub dropped: u64,
}

impl PathTrace {
    /// A trace holding up to `steps` samples (a 60 s episode at 20 ms is 3001).
    pub fn with_capacity(steps: usize) -> Self {
        Self {
            episode: 0,
            samples: Vec::with_capacity(steps),
            dropped: 0,
        }
    }

    /// Clears the trace and records the world's initial state.
    pub fn begin(&mut self, world: &ComeToMeWorld) {
        self.samples.clear();
        self.dropped = 0;
        self.episode = world.episode().index;
        self.record(world);
    }

    /// Records the world's current state if there is room.
    pub fn record(&mut self, world: &ComeToMeWorld) {
        if self.samples.len() == self.samples.capacity() {
            self.dropped += 1;
            return;
        }
        self.samples.push(PathSample {
            t_s: world.time_s(),
            robot: world.robot_pose(),
            odometry: world.odometry(),
            human: world.human_position(),
            own_visibility: world.observation(Condition::NoContext).visibility,
            context_visibility: world.observation(Condition::Context).visibility,
        });
    }
}
