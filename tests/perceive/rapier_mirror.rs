//! The articulated-body integration of the simulated arm and a rapier3d multibody of the same
//! arm follow the same trajectory for the same joint torques: both are first-order
//! integrators (rapier's in f32), so their difference is a discretisation error that halves
//! when the step halves.

use perceive::dynamics::{load_urdf_file, Model};
use perceive::sim::arm::semi_implicit_euler_step;
use perceive::sim::rapier_arm::{with_minimum_inertia, RapierArm};

use super::common::repo_path;

/// Largest joint-angle difference over 0.5 s of sinusoidal torques at step `h`, and the
/// largest angle reached.
fn largest_difference(model: &Model, h: f64) -> (f64, f64) {
    let n = model.dof();
    let mut rapier = RapierArm::new(model, h).unwrap();
    let mut data = model.data();
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    let amplitude = [1.0, 1.2, 0.8, 0.2, 0.5, 0.05, 0.05, 0.05, 0.005];
    let (mut worst, mut moved) = (0.0f64, 0.0f64);
    for step in 0..(0.5 / h).round() as usize {
        let t = step as f64 * h;
        let tau: Vec<f64> = (0..n)
            .map(|j| amplitude[j] * (2.0 * std::f64::consts::PI * (0.7 + 0.3 * j as f64) * t).sin())
            .collect();
        rapier.step(&tau);
        semi_implicit_euler_step(model, &mut data, &mut q, &mut qd, &tau, h).unwrap();
        let (rq, _) = rapier.joint_state();
        for j in 0..n {
            worst = worst.max((rq[j] - q[j]).abs());
            moved = moved.max(q[j].abs());
        }
    }
    (worst, moved)
}

#[test]
fn rapier_and_articulated_body_paths_agree() {
    let mut model = with_minimum_inertia(
        &load_urdf_file(repo_path("robots/pneumatic_arm.urdf")).unwrap(),
        0.02,
        2e-6,
    );
    for j in &mut model.joints {
        j.damping = 0.0;
    }
    let (coarse, moved) = largest_difference(&model, 1e-3);
    let (fine, _) = largest_difference(&model, 5e-4);
    assert!(
        moved > 1.0,
        "the arm should move a lot: max |q| = {moved} rad"
    );
    assert!(fine < 0.06, "difference {fine} rad at 0.5 ms");
    let ratio = fine / coarse;
    assert!(
        (0.4..0.6).contains(&ratio),
        "difference does not halve with the step: {coarse} → {fine}"
    );
}
