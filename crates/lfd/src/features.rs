//! Path similarity on features (paper eq. 9): jerk cost, duration, peak speed, length.

use super::LfdError;
use super::trajectory::{Trajectory, distance};

/// A scalar feature of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Feature {
    /// `1/2 ∫ ||x'''||² dt` (units²/s⁵), see [`jerk_cost`].
    JerkCost,
    /// `t_last - t_first` (s).
    Duration,
    /// Largest speed between consecutive samples (units/s).
    PeakSpeed,
    /// Polyline length (units).
    ArcLength,
}

impl Feature {
    /// Evaluate on one trajectory.
    pub fn of(&self, t: &Trajectory) -> Result<f64, LfdError> {
        match self {
            Feature::JerkCost => jerk_cost(t),
            Feature::Duration => Ok(t.duration()),
            Feature::PeakSpeed => peak_speed(t),
            Feature::ArcLength => Ok(t.arc_length()),
        }
    }
}

/// Relative tolerance on equal sample periods for finite differences.
const UNIFORM_TOLERANCE: f64 = 1e-6;

/// Jerk cost `1/2 ∫ ||x'''(t)||² dt` by third finite differences on a uniformly sampled
/// trajectory: `x'''_i = (x_{i+3} - 3x_{i+2} + 3x_{i+1} - x_i) / dt³`, summed times dt
/// over the `len - 3` differences (exact for a cubic). Needs >= 4 samples at a constant
/// period; resample with [`Trajectory::resample_time`] otherwise.
pub fn jerk_cost(t: &Trajectory) -> Result<f64, LfdError> {
    if t.len() < 4 {
        return Err(LfdError::TooShort {
            need: 4,
            got: t.len(),
        });
    }
    let times = t.times();
    let dt = (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64;
    for (i, w) in times.windows(2).enumerate() {
        let h = w[1] - w[0];
        if (h - dt).abs() > UNIFORM_TOLERANCE * dt {
            return Err(LfdError::NotUniform {
                index: i + 1,
                period: h,
                expected: dt,
            });
        }
    }
    let dt3 = dt * dt * dt;
    let mut sum = 0.0;
    for i in 0..t.len() - 3 {
        let (a, b, c, d) = (t.point(i), t.point(i + 1), t.point(i + 2), t.point(i + 3));
        for k in 0..t.dim() {
            let j = (d[k] - 3.0 * c[k] + 3.0 * b[k] - a[k]) / dt3;
            sum += j * j;
        }
    }
    Ok(0.5 * sum * dt)
}

/// Peak speed `max_i ||x_{i+1} - x_i|| / (t_{i+1} - t_i)` (units/s); >= 2 samples.
pub fn peak_speed(t: &Trajectory) -> Result<f64, LfdError> {
    if t.len() < 2 {
        return Err(LfdError::TooShort {
            need: 2,
            got: t.len(),
        });
    }
    let times = t.times();
    Ok((1..t.len())
        .map(|i| distance(t.point(i - 1), t.point(i)) / (times[i] - times[i - 1]))
        .fold(0.0, f64::max))
}

/// Result of eq. 9 for one feature.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PathSimilarity {
    /// Mean feature over the robot's trajectories.
    pub robot_mean: f64,
    /// Mean feature over the demonstrations.
    pub demo_mean: f64,
    /// Eq. 9 as written: `-(robot_mean - demo_mean)`.
    pub metric: f64,
}

/// Eq. 9: `M = -(1/N_x Σ f(x^n) - 1/N_y Σ f(y^n))`.
pub fn path_similarity(
    robot: &[Trajectory],
    demos: &[Trajectory],
    feature: Feature,
) -> Result<PathSimilarity, LfdError> {
    let mean = |set: &[Trajectory], what: &'static str| -> Result<f64, LfdError> {
        if set.is_empty() {
            return Err(LfdError::Empty { what });
        }
        let mut s = 0.0;
        for t in set {
            s += feature.of(t)?;
        }
        Ok(s / set.len() as f64)
    };
    let robot_mean = mean(robot, "robot trajectory set")?;
    let demo_mean = mean(demos, "demonstration set")?;
    Ok(PathSimilarity {
        robot_mean,
        demo_mean,
        metric: -(robot_mean - demo_mean),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jerk_of_a_cubic_is_exact() {
        // x = 2 t³, y = -t³ + t: x''' = 12, y''' = -6; ||j||² = 180.
        // 11 samples at 0.1 s: 8 differences -> 1/2 · 180 · 8 · 0.1 = 72.
        let pts: Vec<f64> = (0..11)
            .flat_map(|i| {
                let t = i as f64 * 0.1;
                [2.0 * t * t * t, -t * t * t + t]
            })
            .collect();
        let t = Trajectory::uniform(2, 0.1, pts).unwrap();
        assert!((jerk_cost(&t).unwrap() - 72.0).abs() < 1e-8);
        // A quadratic has zero jerk.
        let q = Trajectory::uniform(1, 0.1, (0..6).map(|i| (i * i) as f64).collect()).unwrap();
        assert!(jerk_cost(&q).unwrap().abs() < 1e-9);
    }

    #[test]
    fn non_uniform_sampling_is_an_error() {
        let t = Trajectory::new(1, vec![0.0, 0.1, 0.2, 0.4], vec![0.0; 4]).unwrap();
        let e = jerk_cost(&t).unwrap_err().to_string();
        assert!(e.contains("resample_time"), "{e}");
    }

    #[test]
    fn similarity_by_hand() {
        // Robot: 1 m in 2 s and 3 m in 2 s (peak speeds 0.5, 1.5); demo: 2 m in 1 s (2).
        let r1 = Trajectory::uniform(1, 2.0, vec![0.0, 1.0]).unwrap();
        let r2 = Trajectory::uniform(1, 1.0, vec![0.0, 1.5, 3.0]).unwrap();
        let d = Trajectory::uniform(1, 1.0, vec![0.0, 2.0]).unwrap();
        let s = path_similarity(
            &[r1.clone(), r2.clone()],
            std::slice::from_ref(&d),
            Feature::PeakSpeed,
        )
        .unwrap();
        assert_eq!((s.robot_mean, s.demo_mean, s.metric), (1.0, 2.0, 1.0));
        let s = path_similarity(&[r1, r2], &[d], Feature::Duration).unwrap();
        assert_eq!(s.metric, -1.0);
    }
}
