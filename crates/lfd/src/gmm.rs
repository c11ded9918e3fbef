//! Gaussian mixture fitted by EM, and the probabilistic metric of paper eq. 11: the
//! mean log-likelihood of the robot's samples under a GMM of the demonstrations.
//!
//! Conventions follow scikit-learn's `GaussianMixture`: covariances are maximum
//! likelihood (1/N_k) plus `reg_covar` on the diagonal; EM stops when the mean
//! log-likelihood gains less than `tol`. Initialisation: k-means++ seeded (ChaCha8) or
//! a deterministic farthest-point traversal, followed by Lloyd iterations; the
//! initial covariances and weights come from the hard k-means clusters.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::LfdError;
use super::trajectory::{Trajectory, squared_distance};

/// Covariance structure of the components.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CovarianceType {
    /// One full d×d matrix per component.
    Full,
    /// One diagonal per component.
    Diagonal,
}

/// How to pick the initial means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GmmInit {
    /// k-means++ seeding with a seeded ChaCha8 generator.
    KMeansPlusPlus {
        /// Seed.
        seed: u64,
    },
    /// Farthest-point traversal from the sample nearest the data mean (no randomness).
    Deterministic,
}

/// EM settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GmmConfig {
    /// Number of components, >= 1.
    pub components: usize,
    /// Covariance structure.
    pub covariance: CovarianceType,
    /// Initialisation.
    pub init: GmmInit,
    /// Added to every covariance diagonal (units²), >= 0; keeps them positive definite.
    pub reg_covar: f64,
    /// EM iteration cap.
    pub max_iterations: usize,
    /// Stop when the mean log-likelihood improves by less than this.
    pub tol: f64,
}

impl GmmConfig {
    /// `components` full-covariance components, seeded k-means++ (seed 0), `reg_covar`
    /// 1e-6 (sklearn's), up to 500 iterations, `tol` 1e-8 (tighter than sklearn's 1e-3).
    pub fn new(components: usize) -> Self {
        Self {
            components,
            covariance: CovarianceType::Full,
            init: GmmInit::KMeansPlusPlus { seed: 0 },
            reg_covar: 1e-6,
            max_iterations: 500,
            tol: 1e-8,
        }
    }
}

/// One Gaussian component.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// Mixing weight (sums to 1 over components).
    pub weight: f64,
    /// Mean.
    pub mean: DVector<f64>,
    /// Covariance (diagonal ones stored as a diagonal matrix).
    pub covariance: DMatrix<f64>,
    /// Lower Cholesky factor of the covariance.
    chol: DMatrix<f64>,
    /// `log det Σ`.
    log_det: f64,
}

impl Component {
    fn new(
        weight: f64,
        mean: DVector<f64>,
        covariance: DMatrix<f64>,
        index: usize,
    ) -> Result<Self, LfdError> {
        let chol = covariance
            .clone()
            .cholesky()
            .ok_or(LfdError::SingularCovariance { component: index })?
            .l();
        let log_det = 2.0 * chol.diagonal().iter().map(|v| v.ln()).sum::<f64>();
        Ok(Self {
            weight,
            mean,
            covariance,
            chol,
            log_det,
        })
    }

    /// `log N(x | μ, Σ)`.
    pub fn log_density(&self, x: &DVector<f64>) -> f64 {
        let d = x.len() as f64;
        let diff = x - &self.mean;
        let z = self
            .chol
            .solve_lower_triangular(&diff)
            .unwrap_or_else(|| DVector::from_element(diff.len(), f64::INFINITY));
        -0.5 * (d * (2.0 * std::f64::consts::PI).ln() + self.log_det + z.norm_squared())
    }
}

/// A fitted Gaussian mixture.
#[derive(Debug, Clone, PartialEq)]
pub struct Gmm {
    /// Components.
    pub components: Vec<Component>,
    /// EM iterations done.
    pub iterations: usize,
    /// Whether EM met `tol` before `max_iterations`.
    pub converged: bool,
    /// Mean log-likelihood of the training data after each EM iteration.
    pub history: Vec<f64>,
}

impl Gmm {
    /// Dimension of the data.
    pub fn dim(&self) -> usize {
        self.components[0].mean.len()
    }

    /// `log p(x) = log Σ_k w_k N(x | μ_k, Σ_k)` (log-sum-exp).
    pub fn log_likelihood(&self, x: &[f64]) -> Result<f64, LfdError> {
        if x.len() != self.dim() {
            return Err(LfdError::DimensionMismatch {
                what: "GMM query point",
                expected: self.dim(),
                got: x.len(),
            });
        }
        let v = DVector::from_column_slice(x);
        Ok(log_sum_exp(
            self.components
                .iter()
                .map(|c| c.weight.ln() + c.log_density(&v)),
        ))
    }

    /// Mean log-likelihood of points stored row-major.
    pub fn mean_log_likelihood(&self, points: &[f64]) -> Result<f64, LfdError> {
        let d = self.dim();
        if points.is_empty() || !points.len().is_multiple_of(d) {
            return Err(LfdError::PointCount {
                samples: points.len() / d,
                dim: d,
                values: points.len(),
            });
        }
        let mut s = 0.0;
        for p in points.chunks_exact(d) {
            s += self.log_likelihood(p)?;
        }
        Ok(s / (points.len() / d) as f64)
    }

    /// Fit by EM to `points` (row-major, `dim` values each).
    pub fn fit(points: &[f64], dim: usize, config: &GmmConfig) -> Result<Gmm, LfdError> {
        validate(points, dim, config)?;
        let n = points.len() / dim;
        let data: Vec<DVector<f64>> = points
            .chunks_exact(dim)
            .map(DVector::from_column_slice)
            .collect();
        let k = config.components;
        let labels = kmeans(&data, k, config.init);
        let mut resp = DMatrix::zeros(n, k);
        for (i, l) in labels.iter().enumerate() {
            resp[(i, *l)] = 1.0;
        }
        let mut components = m_step(&data, &resp, config)?;
        let mut history = Vec::new();
        let mut converged = false;
        let mut previous = f64::NEG_INFINITY;
        let mut iterations = 0;
        while iterations < config.max_iterations {
            let ll = e_step(&data, &components, &mut resp);
            components = m_step(&data, &resp, config)?;
            iterations += 1;
            history.push(ll);
            if (ll - previous).abs() < config.tol {
                converged = true;
                break;
            }
            previous = ll;
        }
        // History holds the likelihood of the parameters before each M step; record the
        // final parameters' likelihood too.
        let last = e_step(&data, &components, &mut resp);
        history.push(last);
        Ok(Gmm {
            components,
            iterations,
            converged,
            history,
        })
    }
}

fn validate(points: &[f64], dim: usize, c: &GmmConfig) -> Result<(), LfdError> {
    if dim == 0 {
        return Err(LfdError::ZeroDimension);
    }
    if !points.len().is_multiple_of(dim) {
        return Err(LfdError::PointCount {
            samples: points.len() / dim,
            dim,
            values: points.len(),
        });
    }
    if let Some(i) = points.iter().position(|v| !v.is_finite()) {
        return Err(LfdError::NonFinite {
            what: "GMM sample",
            index: i / dim,
        });
    }
    if c.components == 0 {
        return Err(LfdError::BadParameter {
            name: "components",
            hint: "a mixture needs at least one component",
        });
    }
    if points.len() / dim < c.components {
        return Err(LfdError::TooFewSamples {
            samples: points.len() / dim,
            components: c.components,
        });
    }
    if !(c.reg_covar.is_finite() && c.reg_covar >= 0.0) {
        return Err(LfdError::BadParameter {
            name: "reg_covar",
            hint: "must be finite and >= 0 (sklearn's default is 1e-6)",
        });
    }
    if !(c.tol.is_finite() && c.tol >= 0.0) {
        return Err(LfdError::BadParameter {
            name: "tol",
            hint: "must be finite and >= 0",
        });
    }
    Ok(())
}

/// E step: responsibilities in place; returns the mean log-likelihood.
fn e_step(data: &[DVector<f64>], comps: &[Component], resp: &mut DMatrix<f64>) -> f64 {
    let mut total = 0.0;
    let mut logs = vec![0.0; comps.len()];
    for (i, x) in data.iter().enumerate() {
        for (l, c) in logs.iter_mut().zip(comps) {
            *l = c.weight.ln() + c.log_density(x);
        }
        let lse = log_sum_exp(logs.iter().copied());
        total += lse;
        for (k, l) in logs.iter().enumerate() {
            resp[(i, k)] = (l - lse).exp();
        }
    }
    total / data.len() as f64
}

/// M step from responsibilities.
fn m_step(
    data: &[DVector<f64>],
    resp: &DMatrix<f64>,
    c: &GmmConfig,
) -> Result<Vec<Component>, LfdError> {
    let n = data.len();
    let d = data[0].len();
    let mut out = Vec::with_capacity(resp.ncols());
    for k in 0..resp.ncols() {
        // An empty component (duplicate seeds, or starved by EM) keeps a tiny weight
        // and takes the mean and covariance of all the data, so it stays well defined.
        let nk_raw: f64 = resp.column(k).sum();
        let empty = nk_raw < 1e-10;
        let r = |i: usize| if empty { 1.0 } else { resp[(i, k)] };
        let total = if empty { n as f64 } else { nk_raw };
        let mut mean = DVector::zeros(d);
        for (i, x) in data.iter().enumerate() {
            mean += x * r(i);
        }
        mean /= total;
        let mut cov = DMatrix::zeros(d, d);
        for (i, x) in data.iter().enumerate() {
            let diff = x - &mean;
            match c.covariance {
                CovarianceType::Full => cov += &diff * diff.transpose() * r(i),
                CovarianceType::Diagonal => {
                    for j in 0..d {
                        cov[(j, j)] += diff[j] * diff[j] * r(i);
                    }
                }
            }
        }
        cov /= total;
        for j in 0..d {
            cov[(j, j)] += c.reg_covar;
        }
        let nk = nk_raw.max(1e-10);
        out.push(Component::new(nk / n as f64, mean, cov, k)?);
    }
    // Renormalise weights (the empty-component floor adds a little).
    let s: f64 = out.iter().map(|c| c.weight).sum();
    out.iter_mut().for_each(|c| c.weight /= s);
    Ok(out)
}

/// Initial hard labels: seeding then Lloyd iterations (at most 100).
fn kmeans(data: &[DVector<f64>], k: usize, init: GmmInit) -> Vec<usize> {
    let d2 = |a: &DVector<f64>, b: &DVector<f64>| squared_distance(a.as_slice(), b.as_slice());
    let mut centres: Vec<DVector<f64>> = Vec::with_capacity(k);
    match init {
        GmmInit::KMeansPlusPlus { seed } => {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            centres.push(data[rng.random_range(0..data.len())].clone());
            while centres.len() < k {
                let w: Vec<f64> = data
                    .iter()
                    .map(|x| {
                        centres
                            .iter()
                            .map(|c| d2(x, c))
                            .fold(f64::INFINITY, f64::min)
                    })
                    .collect();
                let total: f64 = w.iter().sum();
                let pick = if total > 0.0 {
                    let mut r = rng.random_range(0.0..total);
                    let mut idx = w.len() - 1;
                    for (i, wi) in w.iter().enumerate() {
                        if r < *wi {
                            idx = i;
                            break;
                        }
                        r -= wi;
                    }
                    idx
                } else {
                    rng.random_range(0..data.len())
                };
                centres.push(data[pick].clone());
            }
        }
        GmmInit::Deterministic => {
            let mean = data
                .iter()
                .fold(DVector::zeros(data[0].len()), |a, x| a + x)
                / data.len() as f64;
            let first = argmin(data.iter().map(|x| d2(x, &mean)));
            centres.push(data[first].clone());
            while centres.len() < k {
                let far = argmax(data.iter().map(|x| {
                    centres
                        .iter()
                        .map(|c| d2(x, c))
                        .fold(f64::INFINITY, f64::min)
                }));
                centres.push(data[far].clone());
            }
        }
    }
    let mut labels = vec![0usize; data.len()];
    for _ in 0..100 {
        let mut changed = false;
        for (i, x) in data.iter().enumerate() {
            let l = argmin(centres.iter().map(|c| d2(x, c)));
            if l != labels[i] {
                labels[i] = l;
                changed = true;
            }
        }
        for (j, c) in centres.iter_mut().enumerate() {
            let members: Vec<&DVector<f64>> = data
                .iter()
                .zip(&labels)
                .filter(|(_, l)| **l == j)
                .map(|(x, _)| x)
                .collect();
            if !members.is_empty() {
                let dim = data[0].len();
                *c = members.iter().fold(DVector::zeros(dim), |a, x| a + *x) / members.len() as f64;
            }
        }
        if !changed {
            break;
        }
    }
    labels
}

fn argmin(it: impl Iterator<Item = f64>) -> usize {
    it.enumerate()
        .fold(
            (0, f64::INFINITY),
            |(bi, bv), (i, v)| if v < bv { (i, v) } else { (bi, bv) },
        )
        .0
}

fn argmax(it: impl Iterator<Item = f64>) -> usize {
    it.enumerate()
        .fold((0, f64::NEG_INFINITY), |(bi, bv), (i, v)| {
            if v > bv { (i, v) } else { (bi, bv) }
        })
        .0
}

fn log_sum_exp(it: impl Iterator<Item = f64> + Clone) -> f64 {
    let m = it.clone().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    m + it.map(|v| (v - m).exp()).sum::<f64>().ln()
}

/// Eq. 11: fit a GMM to every sample of the demonstrations and return it with the
/// mean log-likelihood of every robot sample under it. With `with_phase`, each sample
/// gets its normalised time `(t - t_0) / T` in [0, 1] as an extra last coordinate, so
/// the model is of where the demonstrator was *when*.
pub fn probabilistic_metric(
    robot: &[Trajectory],
    demos: &[Trajectory],
    config: &GmmConfig,
    with_phase: bool,
) -> Result<(f64, Gmm), LfdError> {
    let stack = |set: &[Trajectory], what: &'static str| -> Result<(Vec<f64>, usize), LfdError> {
        let first = set.first().ok_or(LfdError::Empty { what })?;
        let dim = first.dim() + usize::from(with_phase);
        let mut out = Vec::new();
        for t in set {
            if t.dim() != first.dim() {
                return Err(LfdError::DimensionMismatch {
                    what,
                    expected: first.dim(),
                    got: t.dim(),
                });
            }
            let span = t.duration();
            for i in 0..t.len() {
                out.extend_from_slice(t.point(i));
                if with_phase {
                    let phase = if span > 0.0 {
                        (t.times()[i] - t.times()[0]) / span
                    } else {
                        0.0
                    };
                    out.push(phase);
                }
            }
        }
        Ok((out, dim))
    };
    let (demo_pts, dim) = stack(demos, "demonstration set")?;
    let (robot_pts, rdim) = stack(robot, "robot trajectory set")?;
    if rdim != dim {
        return Err(LfdError::DimensionMismatch {
            what: "robot trajectory",
            expected: dim,
            got: rdim,
        });
    }
    let gmm = Gmm::fit(&demo_pts, dim, config)?;
    let ll = gmm.mean_log_likelihood(&robot_pts)?;
    Ok((ll, gmm))
}
