//! # ambit-come-to-me: the paper's "come to me" experiment as an application
//!
//! A human beckons, the NAO must come to them, learning by Fuzzy Q-Learning with or
//! without the external Kinect's context. The science is at the top (no bus, no clock);
//! the bus actors are in [`actors`], which nothing at the top imports.
//!
//! - Bodies: [`body`] ([`Body`]: what a world steps, 20 ms at a time; the foot slip),
//!   [`kinematic_body`] ([`KinematicBody`]), [`legged_body`] ([`LeggedBody`]: the LIPM
//!   walk; [`LegOdometryBody`]: the walk's leg odometry on the bus); [`gait`]: NAO's
//!   limits (Table I) and [`WalkVelocity`].
//! - The world: [`human`], [`head_camera`], the Kinect (`ambit_perception::kinect_planar`),
//!   [`sensing`] ([`Sensing`]: the [`observation`] of both [`Condition`]s), [`world`]
//!   ([`ComeToMeWorld`], over any body).
//! - The task: [`episode`] ([`ComeToMeTask`]: seeded episodes; [`optimal`]: the reference
//!   time), [`referee`] ([`Referee`]: success, fall, time limit, the [`reward`], the
//!   [`outcome`]), [`runner`] ([`EpisodeRun`], [`run_episode`], [`PathTrace`]),
//!   [`criterion`] ([`CriterionTracker`]); [`error`].
//! - Learning: [`expert`] (the hand-written expert), [`demonstrations`] (its episodes
//!   that initialise q, on either body), [`learn_setup`] (FIS, partition, actions,
//!   [`learn_setup::ComeToMeLearner`]), [`learn`] (the headless trainer); [`belief`]
//!   (the context belief of `task.human_belief`).
//! - On the bus, [`actors`]: `task.come_to_me`, `task.human_belief`, `task.expert`,
//!   `task.fql`, `fusion.sim_robot`; [`registry`].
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

pub mod actors;
pub mod belief;
pub mod body;
pub mod criterion;
pub mod demonstrations;
pub mod episode;
pub mod error;
pub mod expert;
pub mod gait;
pub mod head_camera;
pub mod human;
pub mod kinematic_body;
pub mod learn;
pub mod learn_setup;
pub mod legged_body;
pub mod observation;
pub mod optimal;
pub mod outcome;
pub mod referee;
pub mod reward;
pub mod runner;
pub mod sensing;
pub mod world;

pub use actors::register;
pub use ambit_geom::Pose2;
pub use belief::ContextBelief;
pub use body::Body;
pub use criterion::{CriterionReport, CriterionTracker};
pub use episode::{ComeToMeTask, EpisodeSpec, TaskConfig};
pub use error::TaskError;
pub use expert::{ExpertConfig, ExpertPolicy};
pub use gait::{GaitLimits, VelocityLimits, WalkVelocity};
pub use human::{HumanWalk, SimHuman};
pub use kinematic_body::KinematicBody;
pub use legged_body::{LegInput, LegOdometry, LegOdometryBody, LeggedBody};
pub use observation::{Condition, Observation, Visibility};
pub use outcome::{EpisodeOutcome, Termination};
pub use referee::Referee;
pub use runner::{EpisodeRun, PathSample, PathTrace, Transition, run_episode, run_episode_traced};
pub use sensing::Sensing;
pub use world::{ComeToMeWorld, WorldConfig};

/// Every actor kind a come-to-me run needs: the generic ones and the task's own
/// (`task.come_to_me`, `task.human_belief`, `task.expert`, `task.fql`, `fusion.sim_robot`).
pub fn registry() -> ambit_runtime::Registry {
    let mut r = ambit_actors::registry();
    register(&mut r);
    r
}
