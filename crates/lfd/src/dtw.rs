//! Dynamic time warping with a Sakoe-Chiba band: path matching (eq. 8) when the robot
//! and the demonstrator move at different speeds.
//!
//! The cost of an alignment is the sum of squared Euclidean distances of the aligned
//! samples (the DTW form of eq. 8's inner sum); steps (i-1, j), (i, j-1), (i-1, j-1).
//! tslearn's `dtw` reports the square root of this cost.

use super::LfdError;
use super::trajectory::{Trajectory, squared_distance};

/// Result of a DTW alignment.
#[derive(Debug, Clone, PartialEq)]
pub struct DtwAlignment {
    /// Minimal accumulated squared distance (units²).
    pub cost: f64,
    /// Warping path from (0, 0) to (n-1, m-1), pairs of sample indices.
    pub path: Vec<(usize, usize)>,
}

/// Align two sequences of points (row-major, `dim` values each). `band`: Sakoe-Chiba
/// half-width in samples around the (length-scaled) diagonal, `None` for no band.
/// Errors when the band is too narrow to connect the ends.
pub fn dtw(
    a: &[f64],
    b: &[f64],
    dim: usize,
    band: Option<usize>,
) -> Result<DtwAlignment, LfdError> {
    if dim == 0 {
        return Err(LfdError::ZeroDimension);
    }
    if a.is_empty() || b.is_empty() {
        return Err(LfdError::Empty {
            what: "DTW sequence",
        });
    }
    if !a.len().is_multiple_of(dim) || !b.len().is_multiple_of(dim) {
        return Err(LfdError::PointCount {
            samples: a.len().max(b.len()) / dim,
            dim,
            values: if !a.len().is_multiple_of(dim) {
                a.len()
            } else {
                b.len()
            },
        });
    }
    let (n, m) = (a.len() / dim, b.len() / dim);
    let inside = |i: usize, j: usize| match band {
        None => true,
        Some(w) => {
            // Distance of j from the diagonal scaled to the lengths.
            let diag = if n > 1 {
                i as f64 * (m - 1) as f64 / (n - 1) as f64
            } else {
                0.0
            };
            (j as f64 - diag).abs() <= w as f64 + 1e-9
        }
    };
    let mut acc = vec![f64::INFINITY; n * m];
    for i in 0..n {
        for j in 0..m {
            if !inside(i, j) {
                continue;
            }
            let d = squared_distance(&a[i * dim..(i + 1) * dim], &b[j * dim..(j + 1) * dim]);
            let best = if i == 0 && j == 0 {
                0.0
            } else {
                let mut best = f64::INFINITY;
                if i > 0 {
                    best = best.min(acc[(i - 1) * m + j]);
                }
                if j > 0 {
                    best = best.min(acc[i * m + j - 1]);
                }
                if i > 0 && j > 0 {
                    best = best.min(acc[(i - 1) * m + j - 1]);
                }
                best
            };
            acc[i * m + j] = d + best;
        }
    }
    let cost = acc[n * m - 1];
    if !cost.is_finite() {
        return Err(LfdError::BandTooNarrow {
            band: band.unwrap_or(0),
            n,
            m,
        });
    }
    // Backtrack, preferring the diagonal on ties.
    let mut path = vec![(n - 1, m - 1)];
    let (mut i, mut j) = (n - 1, m - 1);
    while i > 0 || j > 0 {
        let diag = if i > 0 && j > 0 {
            acc[(i - 1) * m + j - 1]
        } else {
            f64::INFINITY
        };
        let up = if i > 0 {
            acc[(i - 1) * m + j]
        } else {
            f64::INFINITY
        };
        let left = if j > 0 {
            acc[i * m + j - 1]
        } else {
            f64::INFINITY
        };
        if diag <= up && diag <= left {
            i -= 1;
            j -= 1;
        } else if up <= left {
            i -= 1;
        } else {
            j -= 1;
        }
        path.push((i, j));
    }
    path.reverse();
    Ok(DtwAlignment { cost, path })
}

/// Eq. 8 with time warping instead of resampling: `M = -Σ_n DTW(x^n, y^n)` over paired
/// trajectories (robot trial n against demonstration n), each aligned within `band`.
pub fn path_matching_dtw(
    robot: &[Trajectory],
    demos: &[Trajectory],
    band: Option<usize>,
) -> Result<f64, LfdError> {
    crate::matching::negative_pair_sum(robot, demos, |x, y| {
        if x.dim() != y.dim() {
            return Err(LfdError::DimensionMismatch {
                what: "paired trajectory",
                expected: y.dim(),
                got: x.dim(),
            });
        }
        Ok(dtw(x.points(), y.points(), x.dim(), band)?.cost)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_matching_dtw_sums_pair_costs() {
        let a = Trajectory::uniform(1, 0.1, vec![0.0, 2.0]).unwrap();
        let b = Trajectory::uniform(1, 0.1, vec![1.0, 1.0, 3.0]).unwrap();
        let m = path_matching_dtw(&[a.clone(), a.clone()], &[b.clone(), b], None).unwrap();
        assert_eq!(m, -6.0);
        assert!(path_matching_dtw(std::slice::from_ref(&a), &[], None).is_err());
    }

    #[test]
    fn repeated_samples_cost_nothing() {
        let a = [0.0, 1.0, 2.0, 3.0];
        let b = [0.0, 0.0, 1.0, 2.0, 2.0, 3.0];
        let r = dtw(&a, &b, 1, None).unwrap();
        assert_eq!(r.cost, 0.0);
        assert_eq!(r.path.first(), Some(&(0, 0)));
        assert_eq!(r.path.last(), Some(&(3, 5)));
    }

    #[test]
    fn known_cost_by_hand() {
        // a = [0, 2], b = [1, 1, 3]: best alignment (0,1),(0,1)... by hand:
        // (0,0):1, (0,1):1, (1,2):1 -> 3; or (0,0):1, (1,1):1, (1,2):1 -> 3.
        let r = dtw(&[0.0, 2.0], &[1.0, 1.0, 3.0], 1, None).unwrap();
        assert_eq!(r.cost, 3.0);
        assert_eq!(r.path.len(), 3);
    }

    #[test]
    fn band_constrains_the_warp() {
        // b is a shifted by 3 samples; unconstrained DTW absorbs the shift, a band of 1
        // cannot, and costs more.
        let a: Vec<f64> = (0..20).map(|i| if i >= 5 { 1.0 } else { 0.0 }).collect();
        let b: Vec<f64> = (0..20).map(|i| if i >= 8 { 1.0 } else { 0.0 }).collect();
        let free = dtw(&a, &b, 1, None).unwrap().cost;
        let banded = dtw(&a, &b, 1, Some(1)).unwrap().cost;
        let wide = dtw(&a, &b, 1, Some(3)).unwrap().cost;
        assert_eq!(free, 0.0);
        assert_eq!(wide, 0.0);
        // Band 1: the warp can take up one sample of the shift, 2 samples stay off.
        assert_eq!(banded, 2.0);
        // Band 0 on equal lengths is the plain squared Euclidean distance: 3.
        assert_eq!(dtw(&a, &b, 1, Some(0)).unwrap().cost, 3.0);
    }
}
