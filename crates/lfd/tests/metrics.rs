//! LfD metrics (paper eq. 7-11) on hand-computable cases: GMM by EM against closed
//! forms and known clusters, and the metrics together on a small demonstration set.

use ambit_lfd::{
    CovarianceType, Feature, Gmm, GmmConfig, GmmInit, Resampling, Trajectory, dtw, end_point_mse,
    path_matching, path_similarity, probabilistic_metric, reward_metric,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Standard normal by Box-Muller (rand 0.9 core has no Normal distribution).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[test]
fn single_gaussian_matches_the_closed_form() {
    // (±1, 0), (0, ±2): mean 0, ML covariance diag(0.5, 2), det 1.
    let pts = [1.0, 0.0, -1.0, 0.0, 0.0, 2.0, 0.0, -2.0];
    for cov in [CovarianceType::Full, CovarianceType::Diagonal] {
        let cfg = GmmConfig {
            covariance: cov,
            reg_covar: 0.0,
            ..GmmConfig::new(1)
        };
        let g = Gmm::fit(&pts, 2, &cfg).unwrap();
        let c = &g.components[0];
        assert!(c.mean.norm() < 1e-12);
        assert!((c.covariance[(0, 0)] - 0.5).abs() < 1e-12);
        assert!((c.covariance[(1, 1)] - 2.0).abs() < 1e-12);
        assert!(c.covariance[(0, 1)].abs() < 1e-12);
        // log N(0) = -log(2π) - 1/2 log det = -1.8378770664093453.
        let ll0 = g.log_likelihood(&[0.0, 0.0]).unwrap();
        assert!((ll0 + (std::f64::consts::TAU).ln()).abs() < 1e-12, "{ll0}");
        // At (1, 2): Mahalanobis² = 1/0.5 + 4/2 = 4 -> log N = -log 2π - 2.
        let ll = g.log_likelihood(&[1.0, 2.0]).unwrap();
        assert!(
            (ll + std::f64::consts::TAU.ln() + 2.0).abs() < 1e-12,
            "{ll}"
        );
        // Mean over the training points: Mahalanobis² = 2 each -> -log 2π - 1.
        let m = g.mean_log_likelihood(&pts).unwrap();
        assert!((m + std::f64::consts::TAU.ln() + 1.0).abs() < 1e-12);
    }
}

#[test]
fn reg_covar_is_added_to_the_diagonal() {
    let pts = [1.0, 0.0, -1.0, 0.0, 0.0, 2.0, 0.0, -2.0];
    let cfg = GmmConfig {
        reg_covar: 0.25,
        ..GmmConfig::new(1)
    };
    let g = Gmm::fit(&pts, 2, &cfg).unwrap();
    assert!((g.components[0].covariance[(0, 0)] - 0.75).abs() < 1e-12);
    // Collinear data is singular without regularisation and fine with it.
    let line = [0.0, 0.0, 1.0, 1.0, 2.0, 2.0];
    let strict = GmmConfig {
        reg_covar: 0.0,
        ..GmmConfig::new(1)
    };
    let e = Gmm::fit(&line, 2, &strict).unwrap_err().to_string();
    assert!(e.contains("reg_covar"), "{e}");
    assert!(Gmm::fit(&line, 2, &GmmConfig::new(1)).is_ok());
}

fn two_clusters(seed: u64, n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pts = Vec::new();
    for i in 0..n {
        let (cx, cy) = if i % 3 == 0 { (10.0, -5.0) } else { (0.0, 0.0) };
        pts.push(cx + 0.5 * normal(&mut rng));
        pts.push(cy + 0.3 * normal(&mut rng));
    }
    pts
}

#[test]
fn two_separated_clusters_are_recovered_by_every_init() {
    let pts = two_clusters(1, 600);
    for init in [
        GmmInit::KMeansPlusPlus { seed: 3 },
        GmmInit::KMeansPlusPlus { seed: 4 },
        GmmInit::Deterministic,
    ] {
        for cov in [CovarianceType::Full, CovarianceType::Diagonal] {
            let cfg = GmmConfig {
                init,
                covariance: cov,
                ..GmmConfig::new(2)
            };
            let g = Gmm::fit(&pts, 2, &cfg).unwrap();
            assert!(g.converged, "{init:?} {cov:?}");
            let mut comps: Vec<_> = g.components.iter().collect();
            comps.sort_by(|a, b| a.mean[0].total_cmp(&b.mean[0]));
            let (a, b) = (comps[0], comps[1]);
            assert!(a.mean[0].abs() < 0.1 && a.mean[1].abs() < 0.1, "{}", a.mean);
            assert!((b.mean[0] - 10.0).abs() < 0.1 && (b.mean[1] + 5.0).abs() < 0.1);
            // 1 in 3 samples is in the far cluster.
            assert!((b.weight - 1.0 / 3.0).abs() < 1e-3, "{}", b.weight);
            assert!((a.covariance[(0, 0)].sqrt() - 0.5).abs() < 0.05);
            assert!((a.covariance[(1, 1)].sqrt() - 0.3).abs() < 0.03);
            // EM never decreases the likelihood.
            for w in g.history.windows(2) {
                assert!(w[1] >= w[0] - 1e-9, "{:?}", g.history);
            }
        }
    }
    // Seeded: the same seed gives the same fit.
    let cfg = GmmConfig::new(2);
    assert_eq!(
        Gmm::fit(&pts, 2, &cfg).unwrap(),
        Gmm::fit(&pts, 2, &cfg).unwrap()
    );
}

#[test]
fn full_covariance_beats_diagonal_on_correlated_data() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let pts: Vec<f64> = (0..400)
        .flat_map(|_| {
            let a = normal(&mut rng);
            let b = 0.1 * normal(&mut rng);
            [a + b, a - b]
        })
        .collect();
    let full = Gmm::fit(&pts, 2, &GmmConfig::new(1)).unwrap();
    let diag = Gmm::fit(
        &pts,
        2,
        &GmmConfig {
            covariance: CovarianceType::Diagonal,
            ..GmmConfig::new(1)
        },
    )
    .unwrap();
    let (lf, ld) = (
        full.mean_log_likelihood(&pts).unwrap(),
        diag.mean_log_likelihood(&pts).unwrap(),
    );
    assert!(lf > ld + 1.0, "full {lf} diag {ld}");
}

#[test]
fn gmm_input_errors_are_clear() {
    let e = Gmm::fit(&[0.0, 1.0], 1, &GmmConfig::new(3))
        .unwrap_err()
        .to_string();
    assert!(e.contains("fewer components"), "{e}");
    assert!(Gmm::fit(&[0.0, f64::NAN], 1, &GmmConfig::new(1)).is_err());
    let g = Gmm::fit(&[0.0, 1.0, 2.0], 1, &GmmConfig::new(1)).unwrap();
    assert!(g.log_likelihood(&[0.0, 0.0]).is_err());
}

/// A planar path toward (2, 1) with a lateral offset `dy`, `n` samples over `t` s.
fn approach(dy: f64, n: usize, t: f64) -> Trajectory {
    let pts = (0..n)
        .flat_map(|i| {
            let s = i as f64 / (n - 1) as f64;
            // Minimum-jerk progress along the segment.
            let p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
            [2.0 * p, p + dy * (std::f64::consts::PI * s).sin()]
        })
        .collect();
    Trajectory::uniform(2, t / (n - 1) as f64, pts).unwrap()
}

#[test]
fn metrics_rank_a_close_imitation_above_a_poor_one() {
    let demos = [approach(0.05, 41, 4.0), approach(-0.05, 41, 4.0)];
    let good = [approach(0.0, 61, 4.5), approach(0.02, 61, 4.5)];
    let poor = [approach(0.6, 21, 9.0), approach(-0.6, 21, 9.0)];
    // Eq. 7: all end at (2, 1).
    assert!(end_point_mse(&good, &demos).unwrap() < 1e-20);
    // Eq. 8, by arc length and by DTW.
    let how = Resampling::ArcLength(50);
    let (mg, mp) = (
        path_matching(&good, &demos, how).unwrap(),
        path_matching(&poor, &demos, how).unwrap(),
    );
    assert!(mg > mp, "good {mg} poor {mp}");
    let d = |a: &Trajectory, b: &Trajectory| dtw(a.points(), b.points(), 2, Some(10)).unwrap().cost;
    assert!(d(&good[0], &demos[0]) < d(&poor[0], &demos[0]));
    // Eq. 9 on duration: 4.5 vs 4 s -> -0.5; 9 vs 4 -> -5.
    let sg = path_similarity(&good, &demos, Feature::Duration).unwrap();
    assert!((sg.metric + 0.5).abs() < 1e-12);
    let sp = path_similarity(&poor, &demos, Feature::Duration).unwrap();
    assert!((sp.metric + 5.0).abs() < 1e-12);
    // Eq. 10: reward -1 per 0.1 s until the goal: the slower path earns less.
    // 45 ticks: -(1 - 0.99^45) / 0.01 = -36.38...; 90 ticks: -59.53...
    let ticks = |t: &Trajectory| vec![-1.0; (t.duration() / 0.1).round() as usize];
    let (rg, rp) = (ticks(&good[0]), ticks(&poor[0]));
    let (mg, mp) = (
        reward_metric(&[&rg], 0.99).unwrap(),
        reward_metric(&[&rp], 0.99).unwrap(),
    );
    assert!((mg + (1.0 - 0.99f64.powi(45)) / 0.01).abs() < 1e-9, "{mg}");
    assert!((mp + (1.0 - 0.99f64.powi(90)) / 0.01).abs() < 1e-9, "{mp}");
    // Eq. 11: a GMM over (x, y, phase) of the demos likes the good paths better.
    let cfg = GmmConfig {
        init: GmmInit::Deterministic,
        ..GmmConfig::new(4)
    };
    let (lg, _) = probabilistic_metric(&good, &demos, &cfg, true).unwrap();
    let (lp, gmm) = probabilistic_metric(&poor, &demos, &cfg, true).unwrap();
    assert_eq!(gmm.dim(), 3);
    assert!(lg > lp + 1.0, "good {lg} poor {lp}");
}

#[test]
fn duplicate_data_leaves_no_component_undefined() {
    // Three distinct values, four components: one starts or ends empty and must still
    // be a proper Gaussian with a finite likelihood.
    let pts = [0.0, 0.0, 0.0, 0.0, 5.0, 5.0, 5.0, 9.0];
    for init in [GmmInit::Deterministic, GmmInit::KMeansPlusPlus { seed: 1 }] {
        let cfg = GmmConfig {
            init,
            ..GmmConfig::new(4)
        };
        let g = Gmm::fit(&pts, 1, &cfg).unwrap();
        let w: f64 = g.components.iter().map(|c| c.weight).sum();
        assert!((w - 1.0).abs() < 1e-12);
        for c in &g.components {
            assert!(c.mean[0].is_finite() && c.covariance[(0, 0)] > 0.0);
        }
        assert!(g.mean_log_likelihood(&pts).unwrap().is_finite());
    }
}
