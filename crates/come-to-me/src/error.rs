//! Configuration errors of the come-to-me world and task.

/// A world or task configuration that cannot be used, naming the field and the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TaskError {
    /// A value outside its allowed range.
    #[error("{field} = {value} {unit} is outside [{min}, {max}] {unit}; set it inside that range")]
    OutOfRange {
        /// Dotted path of the field, e.g. `gait.max_step_x`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
        /// Unit of the value.
        unit: &'static str,
    },
    /// The external Kinect's settings.
    #[error("kinect.{0}")]
    Kinect(ambit_perception::kinect_sim::KinectSimError),
    /// An interval whose lower bound exceeds its upper bound.
    #[error("{field} = [{lo}, {hi}] is empty; give [low, high] with low <= high")]
    EmptyInterval {
        /// Dotted path of the field.
        field: &'static str,
        /// Lower bound given.
        lo: f64,
        /// Upper bound given.
        hi: f64,
    },
    /// The episode generator found no placement inside the external camera's view.
    #[error(
        "episode {index}: no placement of robot and human {distance:.2} m apart fits the Kinect's usable view after {attempts} attempts; widen kinect range/FOV or shrink task.distance_m"
    )]
    NoPlacement {
        /// Episode index.
        index: u64,
        /// The sampled robot-human distance, m.
        distance: f64,
        /// Attempts made.
        attempts: u32,
    },
}

/// Checks `min <= value <= max` (and finiteness) for a named field.
pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    min: f64,
    max: f64,
    unit: &'static str,
) -> Result<(), TaskError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(TaskError::OutOfRange {
            field,
            value,
            min,
            max,
            unit,
        })
    }
}

/// Checks that `[lo, hi]` is a non-empty interval inside `[min, max]`.
pub(crate) fn check_interval(
    field: &'static str,
    iv: [f64; 2],
    min: f64,
    max: f64,
    unit: &'static str,
) -> Result<(), TaskError> {
    check_range(field, iv[0], min, max, unit)?;
    check_range(field, iv[1], min, max, unit)?;
    if iv[0] > iv[1] {
        return Err(TaskError::EmptyInterval {
            field,
            lo: iv[0],
            hi: iv[1],
        });
    }
    Ok(())
}
