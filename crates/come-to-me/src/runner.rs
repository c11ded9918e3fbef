//! The episode runner: a policy drives a world until the [`Referee`] says stop.

use super::body::Body;
use super::episode::ComeToMeTask;
use super::gait::WalkVelocity;
use super::kinematic_body::KinematicBody;
use super::observation::{Condition, Observation, Visibility};
use super::outcome::EpisodeOutcome;
use super::referee::Referee;
use super::world::ComeToMeWorld;
use ambit_geom::Pose2;
use serde::{Deserialize, Serialize};
use std::convert::Infallible;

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

/// An episode in progress: borrows the world (of any body), judges it with its own
/// [`Referee`]. Use [`EpisodeRun::step`] (or [`EpisodeRun::try_step`] for a body that
/// can fail) for step-wise learners; [`run_episode`] for a whole episode.
pub struct EpisodeRun<'a, B: Body = KinematicBody> {
    world: &'a mut ComeToMeWorld<B>,
    referee: Referee,
}

impl<'a, B: Body<Error = Infallible>> EpisodeRun<'a, B> {
    /// [`EpisodeRun::try_step`] for a body that cannot fail.
    pub fn step(&mut self, cmd: B::Command) -> Transition {
        let Ok(t) = self.try_step(cmd);
        t
    }
}

impl<'a, B: Body> EpisodeRun<'a, B> {
    /// Starts the episode the world was last reset to (see [`ComeToMeWorld::reset`]).
    /// The world must be at time 0.
    pub fn begin(
        world: &'a mut ComeToMeWorld<B>,
        task: &'a ComeToMeTask,
        condition: Condition,
    ) -> Self {
        Self {
            world,
            referee: Referee::new(*task.config(), condition),
        }
    }

    /// The current observation in this run's condition.
    pub fn observation(&self) -> Observation {
        self.world.observation(self.referee.condition())
    }

    /// The world (read-only).
    pub fn world(&self) -> &ComeToMeWorld<B> {
        self.world
    }

    /// Reports a fall detected outside the world (the bus version's ZMP test); the
    /// next [`EpisodeRun::step`] ends the episode as [`Termination::Fell`](super::outcome::Termination::Fell).
    pub fn fall(&mut self) {
        self.world.fall();
    }

    /// The outcome, once the episode has ended.
    pub fn outcome(&self) -> Option<EpisodeOutcome> {
        self.referee.outcome()
    }

    /// Applies `cmd` for one step. After the end it changes nothing and returns the
    /// outcome again with reward 0.
    pub fn try_step(&mut self, cmd: B::Command) -> Result<Transition, B::Error> {
        let (reward, outcome) = self.referee.step(self.world, cmd)?;
        Ok(Transition {
            observation: self.observation(),
            reward,
            outcome,
        })
    }
}

/// Runs the episode the world was last reset to, with `policy` choosing a walk command
/// from each observation (anything convertible into [`WalkVelocity`], e.g. an
/// `ambit_schemas::WalkCommand`).
pub fn run_episode<B, C>(
    world: &mut ComeToMeWorld<B>,
    task: &ComeToMeTask,
    condition: Condition,
    policy: &mut impl FnMut(&Observation) -> C,
) -> EpisodeOutcome
where
    B: Body<Command = WalkVelocity, Error = Infallible>,
    C: Into<WalkVelocity>,
{
    run_episode_traced(world, task, condition, policy, None)
}

/// [`run_episode`], recording the top-down path into `trace` if given.
pub fn run_episode_traced<B, C>(
    world: &mut ComeToMeWorld<B>,
    task: &ComeToMeTask,
    condition: Condition,
    policy: &mut impl FnMut(&Observation) -> C,
    mut trace: Option<&mut PathTrace>,
) -> EpisodeOutcome
where
    B: Body<Command = WalkVelocity, Error = Infallible>,
    C: Into<WalkVelocity>,
{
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
    pub fn begin<B: Body>(&mut self, world: &ComeToMeWorld<B>) {
        self.samples.clear();
        self.dropped = 0;
        self.episode = world.episode().index;
        self.record(world);
    }

    /// Records the world's current state if there is room.
    pub fn record<B: Body>(&mut self, world: &ComeToMeWorld<B>) {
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
