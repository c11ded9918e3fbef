//! ZMP preview control (Kajita 2003): DARE solution, gains and closed-loop tracking,
//! checked against quantities rebuilt here from the model, not read from the code.

use ambit_walk::{AxisState, PreviewConfig, PreviewController};
use nalgebra::{Matrix4, Vector4};

/// Augmented incremental system built independently: x̃ = [e; Δx].
fn augmented(dt: f64, zc: f64, g: f64) -> (Matrix4<f64>, Vector4<f64>) {
    let h = zc / g;
    // C A = [1, dt, dt²/2 - h], C B = dt³/6 - h dt.
    #[rustfmt::skip]
    let a = Matrix4::new(
        1.0, 1.0, dt, dt * dt / 2.0 - h,
        0.0, 1.0, dt, dt * dt / 2.0,
        0.0, 0.0, 1.0, dt,
        0.0, 0.0, 0.0, 1.0,
    );
    let b = Vector4::new(
        dt.powi(3) / 6.0 - h * dt,
        dt.powi(3) / 6.0,
        dt * dt / 2.0,
        dt,
    );
    (a, b)
}

#[test]
fn riccati_solution_satisfies_dare_and_lyapunov_and_gives_the_gains() {
    let cfg = PreviewConfig::default();
    assert_eq!(
        (cfg.dt, cfg.horizon),
        (0.02, 40),
        "NAO: 0.8 s preview at 20 ms"
    );
    let c = PreviewController::new(cfg).unwrap();
    let p = c.riccati();
    let (a, b) = augmented(cfg.dt, cfg.com_height, cfg.gravity);
    let q = Matrix4::from_diagonal(&Vector4::new(cfg.q_error, 0.0, 0.0, 0.0));
    let r = cfg.r_input;
    let s = r + (b.transpose() * p * b)[0];
    let k = (b.transpose() * p * a) / s;
    // DARE: P = Q + AᵀPA - AᵀPB (R + BᵀPB)⁻¹ BᵀPA.
    let dare = q + a.transpose() * p * a - a.transpose() * p * b * k;
    let scale = p.abs().max();
    assert!((dare - p).abs().max() / scale < 1e-10, "DARE residual");
    assert!(c.dare_residual() < 1e-10);
    // Closed-loop Lyapunov form of the same fixed point: P = Q + KᵀRK + AcᵀPAc.
    let ac = a - b * k;
    let lyap = q + k.transpose() * k * r + ac.transpose() * p * ac;
    assert!((lyap - p).abs().max() / scale < 1e-8, "Lyapunov residual");
    // P symmetric positive definite.
    assert!((p - p.transpose()).abs().max() < 1e-9 * scale);
    assert!(p.cholesky().is_some());
    // K = [G_i, G_x].
    assert!((k[0] - c.gain_integral()).abs() < 1e-9 * k[0].abs());
    for (j, gx) in c.gain_state().iter().enumerate() {
        assert!((k[j + 1] - gx).abs() < 1e-9 * gx.abs().max(1.0), "G_x[{j}]");
    }
    // Stable closed loop.
    let rho = ac
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    assert!(rho < 1.0 && (rho - c.closed_loop_spectral_radius()).abs() < 1e-9);
    // Preview gains: G_d(1) = -G_i, then the recursion X_j = Acᵀ X_{j-1}.
    let gd = c.gains_preview();
    assert_eq!(gd.len(), 40);
    assert_eq!(gd[0], -c.gain_integral());
    let mut x = -ac.transpose() * p * Vector4::new(1.0, 0.0, 0.0, 0.0);
    for (j, g) in gd.iter().enumerate().skip(1) {
        let want = (b.transpose() * x)[0] / s;
        assert!(
            (g - want).abs() < 1e-9 * want.abs().max(1.0),
            "G_d({})",
            j + 1
        );
        x = ac.transpose() * x;
    }
    // The tail gain is the sum of the preview gains beyond N (a 3000-sample preview),
    // and G_x[0] + Σ_all G_d = 0 (a held reference needs no integral action).
    let long = PreviewController::new(PreviewConfig {
        horizon: 3000,
        ..cfg
    })
    .unwrap();
    let beyond: f64 = long.gains_preview()[40..].iter().sum();
    assert!(
        (c.gain_tail() - beyond).abs() < 1e-6 * beyond.abs(),
        "{} vs {beyond}",
        c.gain_tail()
    );
    // 0.8 s is long enough: the last gain is below 2% of the largest.
    let peak = gd.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    assert!(gd[39].abs() < 0.02 * peak, "{} vs {}", gd[39], peak);
}

/// Run the controller on a reference function of time; returns (x, p) per tick.
fn run(c: &PreviewController, reference: impl Fn(f64) -> f64, ticks: usize) -> Vec<(f64, f64)> {
    let dt = c.config().dt;
    let n = c.gains_preview().len();
    let mut s = AxisState::at(reference(0.0));
    let mut window = vec![0.0; n + 1];
    let mut out = Vec::with_capacity(ticks);
    for k in 0..ticks {
        for (j, w) in window.iter_mut().enumerate() {
            *w = reference((k + j) as f64 * dt);
        }
        c.step(&mut s, &window).unwrap();
        out.push((s.x[0], c.zmp(&s)));
    }
    out
}

#[test]
fn step_reference_is_anticipated_and_tracked() {
    let c = PreviewController::new(PreviewConfig::default()).unwrap();
    let step = |t: f64| if t >= 1.0 { 0.05 } else { 0.0 };
    let out = run(&c, step, 200);
    // The CoM starts moving before the ZMP reference steps (preview), ...
    let before = out[45].0; // t = 0.92 s
    assert!(before > 0.002, "CoM at 0.92 s: {before}");
    // ... and the ZMP settles on the new value with no steady error.
    let (x, p) = out[199];
    assert!(
        (p - 0.05).abs() < 1e-5 && (x - 0.05).abs() < 1e-4,
        "x {x} p {p}"
    );
}

#[test]
fn cart_table_relation_holds_on_the_trajectory() {
    // p = x - (z_c/g) x'': check with a central second difference of the CoM positions.
    let cfg = PreviewConfig::default();
    let c = PreviewController::new(cfg).unwrap();
    let dt = cfg.dt;
    let sine = |t: f64| 0.03 * (std::f64::consts::TAU * 0.5 * t).sin();
    let out = run(&c, sine, 300);
    let h = cfg.com_height / cfg.gravity;
    let mut worst = 0.0f64;
    for k in 100..299 {
        let acc = (out[k + 1].0 - 2.0 * out[k].0 + out[k - 1].0) / (dt * dt);
        // out[k] is the state after step k; p from the finite difference:
        worst = worst.max((out[k].0 - h * acc - out[k].1).abs());
    }
    assert!(worst < 5e-4, "cart-table mismatch {worst} m");
    // And the ZMP follows the 0.5 Hz sine within 1 mm.
    let err = (100..300)
        .map(|k| (out[k].1 - sine((k + 1) as f64 * dt)).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-3, "tracking error {err}");
}

#[test]
fn law_is_translation_invariant() {
    // At rest far from the origin under a held reference, the jerk is zero.
    let c = PreviewController::new(PreviewConfig::default()).unwrap();
    let mut s = AxisState::at(3.0);
    let u = c.step(&mut s, &[3.0; 41]).unwrap();
    assert!(u.abs() < 1e-9, "jerk {u}");
}

#[test]
fn bad_settings_are_rejected_with_the_field_name() {
    for (cfg, field) in [
        (
            PreviewConfig {
                horizon: 0,
                ..Default::default()
            },
            "horizon",
        ),
        (
            PreviewConfig {
                com_height: -0.2,
                ..Default::default()
            },
            "com_height",
        ),
        (
            PreviewConfig {
                r_input: 0.0,
                ..Default::default()
            },
            "r_input",
        ),
        (
            PreviewConfig {
                dt: f64::NAN,
                ..Default::default()
            },
            "dt",
        ),
    ] {
        let e = PreviewController::new(cfg).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
    let c = PreviewController::new(PreviewConfig::default()).unwrap();
    let e = c
        .step(&mut AxisState::default(), &[0.0; 10])
        .unwrap_err()
        .to_string();
    assert!(e.contains("41"), "{e}");
}
