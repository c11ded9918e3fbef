//! # task: the "come to me" world and task (pure science: no bus, no clock)
//!
//! The paper's experiment: a human beckons, the NAO must come to them. This family
//! simulates the world on the ground plane at 20 ms steps and referees the task.
//!
//! - [`gait`]: NAO gait limits (Table I) -> velocity limits; [`WalkVelocity`].
//! - [`body`]: the simulated body: acceleration limits, slip, odometry drift, and the
//!   fall predicate (a stand-in for the ZMP test of the bus version).
//! - [`human`]: the human, static or walking to a second spot.
//! - [`head_camera`]: the robot's own camera (61 deg FOV, range, noise).
//! - [`kinect`] + [`delay_line`]: the external Kinect v2 (0.5-4.5 m, 70 deg, noise,
//!   50 ms latency, dropouts).
//! - [`observation`]: the learner's [`Observation`] in both [`Condition`]s: Kinect
//!   fusion (context) or head camera with memory (no context), with [`Visibility`].
//! - [`world`]: [`ComeToMeWorld`], stepping all of the above.
//! - [`episode`]: [`ComeToMeTask`]: seeded episodes, success predicate, time limit;
//!   [`optimal`]: the reference time; [`reward`]: the shaped reward.
//! - [`runner`]: [`run_episode`], [`EpisodeRun`] (step-wise), [`PathTrace`] (plots).
//! - [`outcome`]: [`EpisodeOutcome`]; [`criterion`]: [`CriterionTracker`].
//! - [`expert`]: a hand-written expert controller (feasibility proof, demonstrator).
//! - [`learn_setup`]: the learner's FIS (`manifests/fis/come-to-me.fis.toml`), partition,
//!   candidate `[vx, vtheta]` actions, expert demonstrations, [`learn_setup::ComeToMeLearner`];
//!   [`learn`]: the headless trainer ([`learn::train`]: FuzzyEngine + FQL, either condition).
//! - [`belief`]: [`ContextBelief`], the context condition's belief from the fusion.
//! - [`legged_world`]: [`LeggedWorld`], the bus version's world: the true pose from the
//!   walk engine's leg odometry with the body's slip model, the same referee and reward.
//!
//! On the bus: [`world_actor`] (`task.come_to_me`: the world and referee, episodes;
//! [`world_actor_report`]: `results.come_to_me`) and [`belief_actor`]
//! (`task.human_belief`: what the robot knows of the human, with or without context);
//! [`expert_actor`] (`task.expert`: the expert in the learner's place, a baseline).
//!
//! ```
//! use ambit_come_to_me::*;
//! let wc = WorldConfig::default();
//! let task = ComeToMeTask::new(TaskConfig { seed: 1, ..TaskConfig::default() }, &wc)?;
//! let mut world = ComeToMeWorld::new(wc, &task.episode(0)?)?;
//! let mut expert = ExpertPolicy::new(ExpertConfig::default(), world.limits(),
//!                                    world.accel_limits(), wc.dt_s);
//! let mut tracker = CriterionTracker::new(20, 0.9, 50);
//! for i in 0..3 {
//!     world.reset(&task.episode(i)?);
//!     expert.reset();
//!     // Any FnMut(&Observation) -> WalkVelocity (or ambit_schemas::WalkCommand).
//!     let outcome = run_episode(&mut world, &task, Condition::Context, &mut |o| expert.act(o));
//!     tracker.push(outcome);
//! }
//! assert_eq!(tracker.report().successes, 3);
//! # Ok::<(), TaskError>(())
//! ```
//!
//! Step-wise learners use [`EpisodeRun`]: `begin`, then `step(cmd)` returns the next
//! observation, the reward and, at the end, the outcome.

pub mod belief;
pub mod belief_actor;
pub mod body;
pub mod criterion;
pub mod episode;
pub mod error;
pub mod expert;
pub mod expert_actor;
pub mod gait;
pub mod head_camera;
pub mod human;
pub mod kinect;
pub mod learn;
pub mod learn_setup;
pub mod legged_demo;
pub mod legged_world;
pub mod observation;
pub mod optimal;
pub mod outcome;
pub mod prior;
pub mod reward;
pub mod runner;
pub mod sim_robot_actor;
pub mod world;
pub mod world_actor;
pub mod world_actor_report;

pub use ambit_geom::Pose2;
pub use belief::ContextBelief;
pub use criterion::{CriterionReport, CriterionTracker};
pub use episode::{ComeToMeTask, EpisodeSpec, TaskConfig};
pub use error::TaskError;
pub use expert::{ExpertConfig, ExpertPolicy};
pub use gait::{GaitLimits, VelocityLimits, WalkVelocity};
pub use human::{HumanWalk, SimHuman};
pub use legged_world::{LegOdometry, LeggedStep, LeggedWorld};
pub use observation::{Condition, Observation, Visibility};
pub use outcome::{EpisodeOutcome, Termination};
pub use runner::{EpisodeRun, PathSample, PathTrace, Transition, run_episode, run_episode_traced};
pub use world::{ComeToMeWorld, WorldConfig};

/// Every actor kind a come-to-me run needs: the generic ones and the task's own
/// (`task.come_to_me`, `task.human_belief`, `task.expert`, `task.fql`, `fusion.sim_robot`).
pub fn registry() -> ambit_runtime::Registry {
    let mut r = ambit_actors::registry();
    register(&mut r);
    r
}

/// Adds the task's own kinds to `registry`.
pub fn register(registry: &mut ambit_runtime::Registry) {
    registry
        .register::<world_actor::ComeToMeActor>()
        .register::<belief_actor::HumanBeliefActor>()
        .register::<expert_actor::ExpertActor>()
        .register::<prior::ComeToMeLearner>()
        .register::<sim_robot_actor::SimRobotActor>();
}
