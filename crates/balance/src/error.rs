//! Errors of the balance family: bad robot descriptions, bad inputs, solver setup.

use thiserror::Error;

/// Everything that can go wrong loading a robot or setting up / feeding the balancer.
#[derive(Debug, Error)]
pub enum BalanceError {
    /// The URDF text could not be read or parsed.
    #[error("{path}: cannot read URDF: {message}")]
    UrdfParse {
        /// File (or `<string>`) being parsed.
        path: String,
        /// Parser message.
        message: String,
    },
    /// The URDF parsed but describes something the model cannot represent.
    #[error("{path}:{line}:{column}: {message} (hint: {hint})")]
    UrdfInvalid {
        /// File (or `<string>`).
        path: String,
        /// 1-based line of the offending element (0 when unknown).
        line: usize,
        /// 1-based column of the offending element (0 when unknown).
        column: usize,
        /// What is wrong.
        message: String,
        /// How to fix it.
        hint: String,
    },
    /// A frame (link) name that the model does not have.
    #[error("unknown frame `{0}` (hint: use a link name of the URDF, e.g. `l_sole`)")]
    UnknownFrame(String),
    /// A joint name that the model does not have.
    #[error("unknown joint `{0}` (hint: use an independent joint of the URDF, e.g. `LHipPitch`)")]
    UnknownJoint(String),
    /// A vector has the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    Dimension {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A numeric input is NaN or infinite.
    #[error("{0} is not finite (hint: check the upstream estimator / interpolator)")]
    NonFinite(&'static str),
    /// A configuration value is out of range.
    #[error("balance config: {0}")]
    Config(String),
    /// clarabel refused the problem at setup.
    #[error("QP setup: {0}")]
    Solver(String),
}
