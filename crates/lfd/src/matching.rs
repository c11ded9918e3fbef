//! End-point matching (paper eq. 7) and path matching after resampling (eq. 8).

use super::LfdError;
use super::trajectory::{Trajectory, squared_distance};

/// How to bring two trajectories to the same number of samples before eq. 8.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Resampling {
    /// `n` samples evenly spaced in time (compares timing as well as shape).
    Time(usize),
    /// `n` samples evenly spaced in arc length (compares the path's shape only).
    ArcLength(usize),
}

impl Resampling {
    /// Apply to one trajectory.
    pub fn apply(&self, t: &Trajectory) -> Result<Trajectory, LfdError> {
        match *self {
            Resampling::Time(n) => t.resample_time(n),
            Resampling::ArcLength(n) => t.resample_arc_length(n),
        }
    }
}

fn check_dims(trajs: &[Trajectory], what: &'static str, dim: usize) -> Result<(), LfdError> {
    for t in trajs {
        if t.dim() != dim {
            return Err(LfdError::DimensionMismatch {
                what,
                expected: dim,
                got: t.dim(),
            });
        }
    }
    Ok(())
}

/// Mean end point of a set of trajectories (the target of eq. 7).
pub fn mean_end_point(trajs: &[Trajectory]) -> Result<Vec<f64>, LfdError> {
    let first = trajs.first().ok_or(LfdError::Empty {
        what: "demonstration set",
    })?;
    check_dims(trajs, "demonstration", first.dim())?;
    let mut mean = vec![0.0; first.dim()];
    for t in trajs {
        for (m, v) in mean.iter_mut().zip(t.end()) {
            *m += v;
        }
    }
    let n = trajs.len() as f64;
    mean.iter_mut().for_each(|m| *m /= n);
    Ok(mean)
}

/// Eq. 7's mean squared error: `1/N_x Σ_n ||x_end^n - mean_m y_end^m||²` (units²).
/// The metric M of eq. 7 is its negative.
pub fn end_point_mse(robot: &[Trajectory], demos: &[Trajectory]) -> Result<f64, LfdError> {
    let target = mean_end_point(demos)?;
    if robot.is_empty() {
        return Err(LfdError::Empty {
            what: "robot trajectory set",
        });
    }
    check_dims(robot, "robot trajectory", target.len())?;
    let sum: f64 = robot
        .iter()
        .map(|t| squared_distance(t.end(), &target))
        .sum();
    Ok(sum / robot.len() as f64)
}

/// Squared error summed over the samples of two trajectories after resampling both:
/// `Σ_t ||x_t - y_t||²` (units²), the inner sum of eq. 8.
pub fn path_sse(a: &Trajectory, b: &Trajectory, how: Resampling) -> Result<f64, LfdError> {
    if a.dim() != b.dim() {
        return Err(LfdError::DimensionMismatch {
            what: "paired trajectory",
            expected: a.dim(),
            got: b.dim(),
        });
    }
    let (ra, rb) = (how.apply(a)?, how.apply(b)?);
    Ok((0..ra.len())
        .map(|i| squared_distance(ra.point(i), rb.point(i)))
        .sum())
}

/// Eq. 8: `M = -Σ_n Σ_t ||x_t^n - y_t^n||²` over paired trajectories (robot trial n
/// against demonstration n) after resampling. Needs `N_x = N_y`.
pub fn path_matching(
    robot: &[Trajectory],
    demos: &[Trajectory],
    how: Resampling,
) -> Result<f64, LfdError> {
    negative_pair_sum(robot, demos, |x, y| path_sse(x, y, how))
}

/// `-sum(cost(robot n, demonstration n))` over the paired trajectories: the paper's
/// matching score for any per-pair cost. Fails if the counts differ or are zero.
pub(crate) fn negative_pair_sum(
    robot: &[Trajectory],
    demos: &[Trajectory],
    mut cost: impl FnMut(&Trajectory, &Trajectory) -> Result<f64, LfdError>,
) -> Result<f64, LfdError> {
    if robot.len() != demos.len() || robot.is_empty() {
        return Err(LfdError::CountMismatch {
            robot: robot.len(),
            demos: demos.len(),
        });
    }
    let mut sum = 0.0;
    for (x, y) in robot.iter().zip(demos) {
        sum += cost(x, y)?;
    }
    Ok(-sum)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(from: [f64; 2], to: [f64; 2], n: usize, dt: f64) -> Trajectory {
        let pts = (0..n)
            .flat_map(|i| {
                let s = i as f64 / (n - 1) as f64;
                [
                    from[0] + s * (to[0] - from[0]),
                    from[1] + s * (to[1] - from[1]),
                ]
            })
            .collect();
        Trajectory::uniform(2, dt, pts).unwrap()
    }

    #[test]
    fn end_point_mse_by_hand() {
        // Demo ends (1, 0) and (3, 0): target (2, 0). Robot ends (2, 1) and (2, -3):
        // errors 1 and 9, MSE 5.
        let demos = [
            line([0.0, 0.0], [1.0, 0.0], 3, 0.1),
            line([0.0, 0.0], [3.0, 0.0], 5, 0.1),
        ];
        let robot = [
            line([0.0, 0.0], [2.0, 1.0], 4, 0.1),
            line([0.0, 0.0], [2.0, -3.0], 2, 0.1),
        ];
        assert!((end_point_mse(&robot, &demos).unwrap() - 5.0).abs() < 1e-12);
    }

    #[test]
    fn path_matching_by_hand() {
        // Same straight path, the second offset by 0.5 in y: 5 resampled points, each
        // 0.25 apart squared -> 1.25. Different speeds do not matter by arc length.
        let a = line([0.0, 0.0], [4.0, 0.0], 9, 0.1);
        let b = line([0.0, 0.5], [4.0, 0.5], 3, 0.7);
        let m = path_matching(
            std::slice::from_ref(&a),
            std::slice::from_ref(&b),
            Resampling::ArcLength(5),
        )
        .unwrap();
        assert!((m + 1.25).abs() < 1e-12);
        let m = path_matching(std::slice::from_ref(&a), &[b], Resampling::Time(5)).unwrap();
        assert!((m + 1.25).abs() < 1e-12);
        let e = path_matching(&[a.clone(), a.clone()], &[a], Resampling::Time(5)).unwrap_err();
        assert!(e.to_string().contains("N_x = N_y"), "{e}");
    }
}
