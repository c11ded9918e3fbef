//! # ambit-learn: tabular Q-learning and Fuzzy Q-Learning FQL(lambda)
//!
//! With the environments they are tested on. No bus, no clock: the bus binding is
//! `learning.fql` in ambit-actors.
//!
//! - [`env`]: the Gymnasium-style [`Environment`] trait, [`Space`], [`Step`].
//! - [`six_rooms`], [`cartpole`], [`pendulum`]: the paper's toy problem, CartPole-v1 and
//!   Pendulum-v1 (continuous action), ported from Gymnasium.
//! - [`q_learning`]: [`QLearner`] (paper eq. 5) and exact value iteration.
//! - [`partition`]: [`FuzzyPartition`] and [`Firing`], FQL's own strong fuzzy partition
//!   (the fuzzy engine can feed a [`Firing`] instead).
//! - [`fql`]: [`Fql`], FQL(lambda) with epsilon-greedy or directed exploration and
//!   accumulating or replacing traces ([`fql_config`]: its hyper-parameters; `fql/choose.rs`:
//!   the action choice; `fql/update.rs`: the learning step); [`prior`]: expert rules and
//!   demonstrations.
//! - [`trainer`]: episode loops, seeding, the solve criterion; [`recipes`]: tuned set-ups
//!   (CartPole-v1 by FQL).
//! - [`persist`]: versioned, checksummed, atomically written checkpoints;
//!   [`checkpointing`]: periodic checkpoints off the tick thread (`checkpoint_every`).
//! - [`curve`]: learning-curve CSV and SVG; [`svg_chart`]: the frame of an SVG chart per
//!   episode (canvas, ticks, axis labels), shared with the CLI's experiment plots.

pub mod cartpole;
pub mod checkpointing;
pub mod curve;
pub mod env;
pub mod fql;
pub mod fql_config;
pub mod partition;
pub mod pendulum;
pub mod persist;
pub mod prior;
pub mod q_learning;
pub mod recipes;
pub mod six_rooms;
pub mod svg_chart;
pub mod trainer;

pub use cartpole::CartPole;
pub use env::{EnvError, Environment, Space, Step};
pub use fql::{Exploration, Fql, FqlAction, FqlConfig, FqlError, FqlStep, TraceKind, Transition};
pub use partition::{Firing, FuzzyPartition, InputTerms, PartitionError};
pub use pendulum::Pendulum;
pub use q_learning::{QConfig, QError, QLearner, q_value_iteration};
pub use six_rooms::SixRooms;
pub use trainer::{EpisodeStats, TrainError, episodes_to_solve, run_fql_episode, stays_solved};
