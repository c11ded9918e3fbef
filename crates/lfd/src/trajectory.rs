//! A time-stamped trajectory in a task space of any dimension, and its resampling by
//! time or by arc length (what path matching, eq. 8, needs before comparing paths).

use super::LfdError;

/// Samples `x(t_i)` of a trajectory in a `dim`-dimensional task space (e.g. m).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    dim: usize,
    times: Vec<f64>,
    points: Vec<f64>,
}

impl Trajectory {
    /// A trajectory from time stamps (s, strictly increasing, finite) and points stored
    /// row-major (`points.len() == times.len() * dim`, finite).
    pub fn new(dim: usize, times: Vec<f64>, points: Vec<f64>) -> Result<Self, LfdError> {
        if dim == 0 {
            return Err(LfdError::ZeroDimension);
        }
        if times.is_empty() {
            return Err(LfdError::Empty { what: "trajectory" });
        }
        if points.len() != times.len() * dim {
            return Err(LfdError::PointCount {
                samples: times.len(),
                dim,
                values: points.len(),
            });
        }
        for (i, t) in times.iter().enumerate() {
            if !t.is_finite() {
                return Err(LfdError::NonFinite {
                    what: "time stamp",
                    index: i,
                });
            }
            if i > 0 && *t <= times[i - 1] {
                return Err(LfdError::TimesNotIncreasing {
                    index: i,
                    previous: times[i - 1],
                    value: *t,
                });
            }
        }
        if let Some(i) = points.iter().position(|v| !v.is_finite()) {
            return Err(LfdError::NonFinite {
                what: "point coordinate",
                index: i / dim,
            });
        }
        Ok(Self { dim, times, points })
    }

    /// A trajectory sampled every `dt` seconds from t = 0 (points row-major).
    pub fn uniform(dim: usize, dt: f64, points: Vec<f64>) -> Result<Self, LfdError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(LfdError::BadParameter {
                name: "dt",
                hint: "the sample period must be a finite positive time (s)",
            });
        }
        let n = points.len().checked_div(dim).unwrap_or(0);
        let times = (0..n).map(|i| i as f64 * dt).collect();
        Self::new(dim, times, points)
    }

    /// Task-space dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }
    /// Always false: a trajectory has at least one sample.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
    /// Time stamps (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }
    /// All points, row-major.
    pub fn points(&self) -> &[f64] {
        &self.points
    }
    /// Sample `i`.
    pub fn point(&self, i: usize) -> &[f64] {
        &self.points[i * self.dim..(i + 1) * self.dim]
    }
    /// Last sample, the end point.
    pub fn end(&self) -> &[f64] {
        self.point(self.len() - 1)
    }
    /// Duration `t_last - t_first` (s).
    pub fn duration(&self) -> f64 {
        self.times[self.len() - 1] - self.times[0]
    }
    /// Length of the polyline through the samples (task-space units).
    pub fn arc_length(&self) -> f64 {
        (1..self.len())
            .map(|i| distance(self.point(i - 1), self.point(i)))
            .sum()
    }

    /// `n >= 2` samples evenly spaced in time over the same span, linear interpolation.
    pub fn resample_time(&self, n: usize) -> Result<Trajectory, LfdError> {
        self.check_resample(n)?;
        let t0 = self.times[0];
        let span = self.duration();
        let targets = (0..n).map(|k| t0 + span * k as f64 / (n - 1) as f64);
        let cumulative = &self.times;
        self.resample_on(cumulative, targets, n)
    }

    /// `n >= 2` samples evenly spaced in arc length (time stamps interpolated alike),
    /// which compares paths regardless of speed. Errors on a path of zero length.
    pub fn resample_arc_length(&self, n: usize) -> Result<Trajectory, LfdError> {
        self.check_resample(n)?;
        let mut s = Vec::with_capacity(self.len());
        s.push(0.0);
        for i in 1..self.len() {
            s.push(s[i - 1] + distance(self.point(i - 1), self.point(i)));
        }
        let total = s[s.len() - 1];
        if total <= 0.0 {
            return Err(LfdError::ZeroLength);
        }
        let targets = (0..n).map(|k| total * k as f64 / (n - 1) as f64);
        self.resample_on(&s, targets, n)
    }

    fn check_resample(&self, n: usize) -> Result<(), LfdError> {
        if n < 2 {
            return Err(LfdError::BadParameter {
                name: "n",
                hint: "resampling needs at least 2 samples",
            });
        }
        if self.len() < 2 {
            return Err(LfdError::TooShort {
                need: 2,
                got: self.len(),
            });
        }
        Ok(())
    }

    /// Interpolate points and times at `targets` of a non-decreasing parameter `param`
    /// (one value per sample). Repeated parameter values (a pause) take the first sample.
    fn resample_on(
        &self,
        param: &[f64],
        targets: impl Iterator<Item = f64>,
        n: usize,
    ) -> Result<Trajectory, LfdError> {
        let mut times = Vec::with_capacity(n);
        let mut points = Vec::with_capacity(n * self.dim);
        let mut i = 0;
        let last = param.len() - 1;
        for target in targets {
            while i + 1 < last && param[i + 1] < target {
                i += 1;
            }
            let (p0, p1) = (param[i], param[i + 1]);
            let w = if p1 > p0 {
                ((target - p0) / (p1 - p0)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            times.push(self.times[i] + w * (self.times[i + 1] - self.times[i]));
            let (a, b) = (self.point(i), self.point(i + 1));
            points.extend(a.iter().zip(b).map(|(a, b)| a + w * (b - a)));
        }
        // Arc-length resampling across a pause can repeat a time stamp; nudge forward
        // so the result stays a valid trajectory.
        for k in 1..times.len() {
            if times[k] <= times[k - 1] {
                times[k] = times[k - 1] + f64::EPSILON * times[k - 1].abs().max(1.0) * 4.0;
            }
        }
        Trajectory::new(self.dim, times, points)
    }
}

/// Euclidean distance of two points.
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    squared_distance(a, b).sqrt()
}

/// Squared Euclidean distance of two points.
pub fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_problem() {
        let e = Trajectory::new(2, vec![0.0, 1.0], vec![0.0; 3]).unwrap_err();
        assert!(e.to_string().contains("3"), "{e}");
        let e = Trajectory::new(1, vec![0.0, 0.0], vec![0.0; 2]).unwrap_err();
        assert!(e.to_string().contains("increasing"), "{e}");
        assert!(Trajectory::new(1, vec![0.0], vec![f64::NAN]).is_err());
    }

    #[test]
    fn arc_length_resampling_is_uniform_in_distance() {
        // An L-shaped path: 3 m along x in 1 s, then 1 m along y in 3 s.
        let t =
            Trajectory::new(2, vec![0.0, 1.0, 4.0], vec![0.0, 0.0, 3.0, 0.0, 3.0, 1.0]).unwrap();
        assert_eq!(t.arc_length(), 4.0);
        let r = t.resample_arc_length(5).unwrap();
        assert_eq!(r.point(1), &[1.0, 0.0]);
        assert_eq!(r.point(3), &[3.0, 0.0]);
        assert_eq!(r.point(4), &[3.0, 1.0]);
        // Time at the corner is 1 s.
        assert!((r.times()[3] - 1.0).abs() < 1e-12);
        // By time instead: at t = 2 s we are a third of the way up the y leg.
        let q = t.resample_time(5).unwrap();
        assert!((q.point(2)[1] - 1.0 / 3.0).abs() < 1e-12);
    }
}
