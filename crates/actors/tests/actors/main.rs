//! The integration tests of ambit-actors, one binary (one link step) for all.

mod balance;
mod balance_walk;
mod convert;
mod fql;
mod fuzzy;
mod manifest_fuzz;
mod manifest_paths;
mod perception;
mod pose_fusion;
mod scheduler_sim;
#[cfg(feature = "mujoco")]
mod sim_mujoco;
mod supervision;
mod threads;
mod walk;
mod watchdog;
mod wire_tables;
