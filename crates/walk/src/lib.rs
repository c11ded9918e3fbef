//! # ambit-walk: 3D-LIPM / ZMP preview walk within NAO's gait limits (pure science)
//!
//! A velocity command (vx, vy, vθ, step frequency) becomes footsteps clamped to the
//! gait limits of the paper's Table I, a CoM trajectory from ZMP preview control on the
//! cart-table model (Kajita 2003), and swing-foot trajectories with StepHeight. No bus,
//! no clock: the caller ticks [`WalkEngine`] every 20 ms.
//!
//! Where things are:
//! - [`gait`]: [`GaitParams`] (Table I, range-checked setters) and its serde form.
//! - [`footstep`]: [`VelocityCommand`], [`Footstep`], [`FootstepPlanner`].
//! - [`preview`]: [`PreviewController`] (DARE by iteration, preview gains).
//! - [`support`]: [`Foot`], NAO's sole box, [`SupportPolygon`], the fall predicate
//!   [`zmp_outside`]; poses are [`ambit_geom::Pose2`].
//! - [`swing`]: [`SwingTrajectory`] and [`FootPose`].
//! - [`odometry`]: [`WalkOdometry`], leg odometry that carries on across engine resets.
//! - `timeline`: the stand / step / settle segments and their ZMP reference.
//! - [`engine`]: [`WalkEngine`], one tick per period; [`walk_state`]: what a tick
//!   produces, [`WalkState`] (CoM, ZMP, feet, [`SupportPhase`], [`TorsoPose`]).

pub mod engine;
pub mod footstep;
pub mod gait;
pub mod odometry;
pub mod preview;
pub mod support;
pub mod swing;
mod timeline;
pub mod walk_state;

pub use engine::{TimingConfig, WalkConfig, WalkEngine};
pub use footstep::{Footstep, FootstepPlanner, VelocityCommand};
pub use gait::{GaitConfig, GaitParams};
pub use odometry::{OdometrySample, WalkOdometry};
pub use preview::{AxisState, PreviewConfig, PreviewController};
pub use support::{Foot, SupportPolygon, zmp_outside};
pub use swing::{FootPose, SwingTrajectory};
pub use walk_state::{SupportPhase, TorsoPose, WalkState};

/// Errors of the walk family; each names the offending setting and the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WalkError {
    /// A gait parameter outside its Table I range.
    #[error(
        "gait parameter {name} = {value} {unit} is outside its range [{min}, {max}] {unit} \
         (paper Table I); choose a value within that range"
    )]
    GaitOutOfRange {
        /// NAOqi name.
        name: &'static str,
        /// Rejected value.
        value: f64,
        /// Allowed minimum.
        min: f64,
        /// Allowed maximum.
        max: f64,
        /// Unit.
        unit: &'static str,
    },
    /// A walk command field that cannot be used.
    #[error("walk command field `{field}` = {value}: {hint}")]
    BadCommand {
        /// Field name.
        field: &'static str,
        /// Rejected value.
        value: f64,
        /// What to do.
        hint: &'static str,
    },
    /// A preview controller setting that cannot be used.
    #[error("walk preview setting `preview.{field}` = {value}: {hint}")]
    BadPreview {
        /// Field name.
        field: &'static str,
        /// Rejected value.
        value: f64,
        /// What to do.
        hint: &'static str,
    },
    /// A walk engine setting that cannot be used.
    #[error("walk setting `{field}` = {value}: {hint}")]
    BadWalkConfig {
        /// Field name.
        field: &'static str,
        /// Rejected value.
        value: f64,
        /// What to do.
        hint: &'static str,
    },
    /// The Riccati iteration did not converge.
    #[error(
        "ZMP preview DARE did not converge after {iterations} iterations (relative change \
         {residual:e}); raise preview.dare_max_iterations or preview.r_input"
    )]
    DareDiverged {
        /// Iterations done.
        iterations: usize,
        /// Last relative change.
        residual: f64,
    },
    /// A preview window of the wrong length.
    #[error("preview window has {got} samples, the controller needs {want} (N + 1)")]
    PreviewLength {
        /// Samples given.
        got: usize,
        /// Samples needed.
        want: usize,
    },
}
