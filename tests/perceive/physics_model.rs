//! The least-squares physics inverse model recovers pressure differences that its own model
//! generated (the fit is exact on noise-free data), and refuses data that does not fit the arm.

use perceive::control::PhysicsInverseModel;
use perceive::dataset::Windows;
use perceive::sim::ArmConfig;
use rand::{Rng, SeedableRng};

use super::common::repo_path;

/// Smooth potentiometer windows (b = f = 2) inside each joint's range.
fn windows(config: &ArmConfig, count: usize, seed: u64) -> Windows {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let j = config.joint.len();
    let phases: Vec<(f64, f64)> = (0..j)
        .map(|_| (rng.random_range(0.3..1.5), rng.random_range(0.0..6.0)))
        .collect();
    let (mut inputs, mut centers) = (Vec::new(), Vec::new());
    for c in 0..count {
        for (k, jc) in config.joint.iter().enumerate() {
            for s in 0..5 {
                let t = (c * 7 + s) as f64 * 0.01;
                let (w, p) = phases[k];
                let theta = 0.3 * (w * t + p).sin() + 0.1 * (2.3 * w * t).cos();
                inputs.push(jc.pot_gain * theta + jc.pot_offset);
            }
        }
        centers.push(c);
    }
    Windows {
        before: 2,
        after: 2,
        joints: j,
        inputs,
        targets: vec![0.0; count * j],
        centers,
    }
}

#[test]
fn fit_recovers_its_own_model() {
    let config = ArmConfig::load(&repo_path("robots/pneumatic_arm.toml")).unwrap();
    let names: Vec<String> = config.joint.iter().map(|j| j.name.clone()).collect();
    let mut w = windows(&config, 600, 3);
    let rows: Vec<usize> = (0..w.len()).collect();
    // A model with known coefficients generates the targets.
    let mut truth =
        PhysicsInverseModel::fit(&config.description(), &names, &w, &rows, 0.01).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    truth
        .coefficients
        .iter_mut()
        .for_each(|c| *c = rng.random_range(-0.5..0.5));
    w.targets = truth.predict_rows(&w, &rows).unwrap();
    assert!(w.targets.iter().any(|t| t.abs() > 1e-3));
    let mut fitted =
        PhysicsInverseModel::fit(&config.description(), &names, &w, &rows, 0.01).unwrap();
    // Held-out windows of other motions are predicted as the truth does.
    let test = windows(&config, 100, 4);
    let test_rows: Vec<usize> = (0..test.len()).collect();
    let a = truth.predict_rows(&test, &test_rows).unwrap();
    let b = fitted.predict_rows(&test, &test_rows).unwrap();
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = a
        .iter()
        .zip(&b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(err < 1e-6 * scale.max(1.0), "max error {err} of {scale}");
}

#[test]
fn mismatched_data_is_refused() {
    let config = ArmConfig::load(&repo_path("robots/pneumatic_arm.toml")).unwrap();
    let mut names: Vec<String> = config.joint.iter().map(|j| j.name.clone()).collect();
    let w = windows(&config, 10, 1);
    let rows: Vec<usize> = (0..w.len()).collect();
    assert!(PhysicsInverseModel::fit(&config.description(), &names, &w, &rows, 0.0).is_err());
    names.swap(0, 1);
    let e = PhysicsInverseModel::fit(&config.description(), &names, &w, &rows, 0.01)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("differ"), "{e}");
}
