//! Errors of the MuJoCo family: a URDF the generator cannot map, a model MuJoCo refuses,
//! the library missing or of the wrong version, bad inputs to the body.

use thiserror::Error;

/// Everything that can go wrong generating, loading or stepping the MuJoCo NAO.
#[derive(Debug, Error)]
pub enum MujocoError {
    /// The URDF could not be parsed or has something the MJCF generator cannot map.
    #[error("{path}: {message} (hint: {hint})")]
    Urdf {
        /// File the URDF came from.
        path: String,
        /// What is wrong.
        message: String,
        /// How to fix it.
        hint: String,
    },
    /// The kinematic model (ambit-balance) refused the URDF or a posture.
    #[error("kinematic model: {0}")]
    Balance(#[from] ambit_balance::BalanceError),
    /// MuJoCo refused to compile the model: its own message, and the file.
    #[error("{path}: MuJoCo cannot compile the model: {message}")]
    Compile {
        /// File (or generator) the MJCF came from.
        path: String,
        /// MuJoCo's message.
        message: String,
    },
    /// The linked MuJoCo is not the version the bindings were generated for.
    #[error(
        "linked MuJoCo is {found}, expected {expected} (hint: run `python3 \
         crates/mujoco/lib/fetch_mujoco.py`, which puts PyPI's mujoco=={expected} library in \
         target/mujoco-{expected}/lib, and unset MUJOCO_DYNAMIC_LINK_DIR / LD_LIBRARY_PATH \
         entries that point at another MuJoCo)"
    )]
    Version {
        /// Version of the library the process loaded.
        found: String,
        /// Version mujoco-rs was built for.
        expected: &'static str,
    },
    /// The model lacks a named element the body needs.
    #[error("the MuJoCo model has no {kind} `{name}` (hint: use the MJCF nao-mjcf generates)")]
    Missing {
        /// Element kind (`joint`, `site`, `sensor`, `body`, `key`).
        kind: &'static str,
        /// Its name.
        name: String,
    },
    /// An input of the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    Dimension {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A configuration value out of range.
    #[error("{0}")]
    Config(String),
    /// The simulation diverged (MuJoCo's state became non-finite).
    #[error("the simulation diverged at t = {time_s} s (non-finite state)")]
    Diverged {
        /// Simulated time, s.
        time_s: f64,
    },
}
