//! # ambit-lfd: learning-from-demonstration metrics (paper eq. 7-11, pure science)
//!
//! The five ways of scoring a robot's trajectories `X` against demonstrations `Y` that
//! the paper takes from Billard et al.: end point, path, path features, reward and
//! likelihood. Plain functions on [`Trajectory`] values; no bus, no clock.
//!
//! Where things are:
//! - [`trajectory`]: [`Trajectory`] (time-stamped points, any dimension), resampling
//!   by time or arc length.
//! - [`matching`]: eq. 7 [`end_point_mse`]; eq. 8 [`path_matching`] after
//!   [`Resampling`].
//! - [`mod@dtw`]: eq. 8 by dynamic time warping with a Sakoe-Chiba band, [`dtw()`],
//!   [`path_matching_dtw`].
//! - [`features`]: eq. 9 [`path_similarity`] on a [`Feature`]: [`jerk_cost`],
//!   duration, [`peak_speed`], arc length.
//! - [`reward`]: eq. 10 [`discounted_return`], [`reward_metric`].
//! - [`gmm`]: eq. 11 [`Gmm`] fitted by EM, [`probabilistic_metric`].

pub mod dtw;
pub mod features;
pub mod gmm;
pub mod matching;
pub mod reward;
pub mod trajectory;

pub use dtw::{DtwAlignment, dtw, path_matching_dtw};
pub use features::{Feature, PathSimilarity, jerk_cost, path_similarity, peak_speed};
pub use gmm::{CovarianceType, Gmm, GmmConfig, GmmInit, probabilistic_metric};
pub use matching::{Resampling, end_point_mse, mean_end_point, path_matching, path_sse};
pub use reward::{discounted_return, reward_metric};
pub use trajectory::Trajectory;

/// Errors of the LfD metrics; each says what was wrong and what to do.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LfdError {
    /// A trajectory or set with nothing in it.
    #[error("empty {what}: give at least one")]
    Empty {
        /// What was empty.
        what: &'static str,
    },
    /// A zero-dimensional task space.
    #[error("the task-space dimension must be at least 1")]
    ZeroDimension,
    /// Point values that do not fill whole samples.
    #[error(
        "{values} values do not make {samples} samples of dimension {dim}; give samples x dim values, row-major"
    )]
    PointCount {
        /// Samples expected.
        samples: usize,
        /// Dimension.
        dim: usize,
        /// Values given.
        values: usize,
    },
    /// Time stamps that do not increase.
    #[error("time stamps must be strictly increasing: t[{index}] = {value} after {previous}")]
    TimesNotIncreasing {
        /// Offending sample.
        index: usize,
        /// Previous time (s).
        previous: f64,
        /// Offending time (s).
        value: f64,
    },
    /// NaN or infinity in the input.
    #[error("non-finite {what} at sample {index}")]
    NonFinite {
        /// What was not finite.
        what: &'static str,
        /// Sample index.
        index: usize,
    },
    /// Different task-space dimensions.
    #[error("{what} has dimension {got}, expected {expected}: map both to the same task space")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// Expected dimension.
        expected: usize,
        /// Given dimension.
        got: usize,
    },
    /// Eq. 8 with unpaired trajectories.
    #[error(
        "path matching (eq. 8) pairs trajectories: {robot} robot trials vs {demos} demonstrations; it needs N_x = N_y >= 1"
    )]
    CountMismatch {
        /// Robot trajectories.
        robot: usize,
        /// Demonstrations.
        demos: usize,
    },
    /// Too few samples for the operation.
    #[error("trajectory has {got} samples, this needs at least {need}")]
    TooShort {
        /// Needed.
        need: usize,
        /// Given.
        got: usize,
    },
    /// Arc-length resampling of a path that does not move.
    #[error("path has zero length: resample by time instead")]
    ZeroLength,
    /// Finite differences on non-uniform sampling.
    #[error(
        "sample period {period} s at sample {index} differs from the mean {expected} s: resample with Trajectory::resample_time first"
    )]
    NotUniform {
        /// Offending sample.
        index: usize,
        /// Its period (s).
        period: f64,
        /// Mean period (s).
        expected: f64,
    },
    /// A DTW band that cannot connect the ends.
    #[error("Sakoe-Chiba band {band} cannot align sequences of {n} and {m} samples: widen it")]
    BandTooNarrow {
        /// Band half-width.
        band: usize,
        /// First length.
        n: usize,
        /// Second length.
        m: usize,
    },
    /// A bad setting.
    #[error("bad `{name}`: {hint}")]
    BadParameter {
        /// Setting.
        name: &'static str,
        /// What to do.
        hint: &'static str,
    },
    /// Fewer samples than components.
    #[error("{samples} samples cannot fit {components} GMM components: use fewer components")]
    TooFewSamples {
        /// Samples.
        samples: usize,
        /// Components.
        components: usize,
    },
    /// A covariance that is not positive definite.
    #[error("GMM component {component} has a singular covariance: raise reg_covar (e.g. 1e-6)")]
    SingularCovariance {
        /// Component index.
        component: usize,
    },
}
