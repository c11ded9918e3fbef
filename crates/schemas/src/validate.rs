//! Validation of messages that come from outside the process (sensors, ingress,
//! other-language clients): every float finite, every enum value known, ranges kept.

/// Why a message failed validation, naming the field (`bodies[1].joints[7].position.x`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValidationError {
    /// A float is NaN or infinite.
    #[error("{field} is {value}: send a finite number")]
    NotFinite {
        /// Path of the offending field.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A number lies outside its allowed range.
    #[error("{field} is {value}, outside [{min}, {max}] {unit}")]
    OutOfRange {
        /// Path of the offending field.
        field: String,
        /// The value found.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
        /// Unit of the range (`m`, `rad`, `count`, ...).
        unit: &'static str,
    },
    /// Anything else (an unknown enum value, a non-unit quaternion, bad UTF-8).
    #[error("{field}: {reason}")]
    Invalid {
        /// Path of the offending field.
        field: String,
        /// What is wrong and how to fix it.
        reason: String,
    },
}

/// A message that can check itself after crossing a trust boundary.
pub trait Validate {
    /// `Ok` when every field is finite and in range; otherwise the first problem found.
    fn validate(&self) -> Result<(), ValidationError>;
}

/// `Ok` if `v` is finite. `field` is built lazily so the happy path never allocates.
pub(crate) fn finite(v: f64, field: impl FnOnce() -> String) -> Result<(), ValidationError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ValidationError::NotFinite {
            field: field(),
            value: v,
        })
    }
}

/// `Ok` if every element of `a` is finite.
pub(crate) fn all_finite(a: &[f64], name: &str) -> Result<(), ValidationError> {
    for (i, &v) in a.iter().enumerate() {
        finite(v, || format!("{name}[{i}]"))?;
    }
    Ok(())
}

/// `Ok` if `v` is finite and within `[min, max]`.
pub(crate) fn in_range(
    v: f64,
    min: f64,
    max: f64,
    unit: &'static str,
    field: impl Fn() -> String,
) -> Result<(), ValidationError> {
    finite(v, &field)?;
    if v < min || v > max {
        return Err(ValidationError::OutOfRange {
            field: field(),
            value: v,
            min,
            max,
            unit,
        });
    }
    Ok(())
}

/// `Ok` if the vector is finite.
pub(crate) fn vec3(v: &crate::Vec3, name: &str) -> Result<(), ValidationError> {
    finite(v.x, || format!("{name}.x"))?;
    finite(v.y, || format!("{name}.y"))?;
    finite(v.z, || format!("{name}.z"))
}

/// `Ok` if the quaternion is finite and of unit norm within 1e-3.
pub(crate) fn unit_quat(q: &crate::Quat, name: &str) -> Result<(), ValidationError> {
    finite(q.x, || format!("{name}.x"))?;
    finite(q.y, || format!("{name}.y"))?;
    finite(q.z, || format!("{name}.z"))?;
    finite(q.w, || format!("{name}.w"))?;
    let n = q.norm();
    if (n - 1.0).abs() > 1e-3 {
        return Err(ValidationError::Invalid {
            field: name.to_string(),
            reason: format!(
                "quaternion norm is {n:.6}, expected 1 (normalise it; identity is x=y=z=0, w=1)"
            ),
        });
    }
    Ok(())
}

/// `Ok` if a row-major 6x6 covariance is finite, symmetric (1e-9 relative) and has a
/// non-negative diagonal.
pub(crate) fn covariance6(c: &[f64; 36], name: &str) -> Result<(), ValidationError> {
    all_finite(c, name)?;
    for i in 0..6 {
        if c[i * 6 + i] < 0.0 {
            return Err(ValidationError::Invalid {
                field: format!("{name}[{}]", i * 6 + i),
                reason: format!("variance {} is negative", c[i * 6 + i]),
            });
        }
        for j in (i + 1)..6 {
            let (a, b) = (c[i * 6 + j], c[j * 6 + i]);
            if (a - b).abs() > 1e-9 * (1.0 + a.abs().max(b.abs())) {
                return Err(ValidationError::Invalid {
                    field: format!("{name}[{}]", i * 6 + j),
                    reason: format!(
                        "covariance is not symmetric: ({i},{j}) = {a} but ({j},{i}) = {b}"
                    ),
                });
            }
        }
    }
    Ok(())
}
