//! Density estimation (4.19 / C.13): recovery of the true densities of a two-material object
//! from simulated torques, calibration of the posterior, shrinking covariance, and the density
//! map γ = H A δ (C.10) against a direct sum over the ellipsoids.

use nalgebra::{DVector, Vector3};
use perceive::dynamics::density::{simulate_holding_trial, ExcitationTrajectory};
use perceive::dynamics::{CompositeObject, DensityBelief, Part, Transform};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::common::human_arm;

const TRUTH: [f64; 2] = [650.0, 7850.0];

fn object() -> CompositeObject {
    let grasp = Transform {
        rotation: nalgebra::Matrix3::identity(),
        translation: Vector3::new(0.0, 0.0, -0.0945),
    };
    CompositeObject::new(
        vec![
            Part::ellipsoid(
                Vector3::new(0.0, 0.0, -0.07),
                Vector3::new(0.02, 0.02, 0.09),
                0,
            ),
            Part {
                center: Vector3::new(0.01, 0.0, -0.17),
                rotation: perceive::dynamics::spatial::rotation_from_rpy(0.0, 0.3, 0.2),
                shape: perceive::dynamics::Shape::Ellipsoid {
                    semi_axes: Vector3::new(0.05, 0.02, 0.025),
                },
                material: 1,
            },
        ],
        2,
    )
    .unwrap()
    .placed(&grasp)
}

fn run_trials(seed: u64, trials: usize, noise: f64) -> Vec<DensityBelief> {
    let model = human_arm();
    let hand = model.joint_index("wrist_deviation").unwrap();
    let obj = object();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut belief = DensityBelief::independent(&[1000.0, 1000.0], &[4000.0, 4000.0]).unwrap();
    let mut out = vec![belief.clone()];
    let eta = if noise > 0.0 {
        1.0 / (noise * noise)
    } else {
        1e12
    };
    for _ in 0..trials {
        let traj = ExcitationTrajectory::random(&model, 0.5, &mut rng);
        let trial = simulate_holding_trial(
            &model, hand, &obj, &TRUTH, &traj, 1.0, 100.0, noise, &mut rng,
        )
        .unwrap();
        belief
            .update(&trial.design, &trial.object_torques, eta)
            .unwrap();
        out.push(belief.clone());
    }
    out
}

#[test]
fn density_map_equals_direct_sum() {
    let obj = object();
    let gamma = obj.density_map() * DVector::from_column_slice(&TRUTH);
    let direct = obj.inertia(&TRUTH).unwrap().to_parameters();
    for k in 0..10 {
        assert!(
            (gamma[k] - direct[k]).abs() < 1e-12 * (1.0 + direct[k].abs()),
            "parameter {k}"
        );
    }
    // Mass is Σ ρ_i v_i.
    let mass: f64 = obj
        .parts
        .iter()
        .map(|p| TRUTH[p.material] * p.volume())
        .sum();
    assert!((gamma[0] - mass).abs() < 1e-12);
}

#[test]
fn cylinder_inertia_matches_the_textbook_formula() {
    // Rod 3 of Table 5.3: r = 2.5 cm, L = 23 cm, 550 g.
    let rod = Part::cylinder(Vector3::zeros(), 0.025, 0.23, 0);
    let density = 0.55 / rod.volume();
    let i = rod.inertia(density).inertia_about_com();
    let (m, r, l) = (0.55, 0.025, 0.23);
    assert!((i[(0, 0)] - m * (3.0 * r * r + l * l) / 12.0).abs() < 1e-15);
    assert!((i[(2, 2)] - m * r * r / 2.0).abs() < 1e-15);
}

#[test]
fn noise_free_torques_recover_densities_within_one_percent() {
    let beliefs = run_trials(3, 1, 0.0);
    let last = beliefs.last().unwrap();
    for (k, truth) in TRUTH.iter().enumerate() {
        let rel = (last.mean[k] - truth).abs() / truth;
        assert!(rel < 0.01, "material {k}: {} vs {truth}", last.mean[k]);
    }
}

#[test]
fn noisy_estimates_hold_the_truth_within_two_sigma_and_shrink() {
    let mut covered = 0;
    let runs = 40;
    for seed in 0..runs {
        let beliefs = run_trials(100 + seed, 4, 0.3);
        for pair in beliefs.windows(2) {
            // Each trial adds information: prior − posterior is positive semi-definite and
            // every marginal variance falls.
            let diff = &pair[0].covariance - &pair[1].covariance;
            assert!(diff.symmetric_eigen().eigenvalues.min() > -1e-9);
            for k in 0..2 {
                assert!(pair[1].covariance[(k, k)] < pair[0].covariance[(k, k)]);
            }
        }
        let last = beliefs.last().unwrap();
        let sd = last.std_devs();
        if (0..2).all(|k| (last.mean[k] - TRUTH[k]).abs() <= 2.0 * sd[k]) {
            covered += 1;
        }
    }
    // Both marginals inside 2σ: about 0.95² ≈ 90 % for a calibrated posterior.
    assert!(
        covered >= 32,
        "truth within 2σ in only {covered} of {runs} runs"
    );
}

#[test]
fn same_seed_same_belief() {
    let a = run_trials(9, 3, 0.2);
    let b = run_trials(9, 3, 0.2);
    assert_eq!(a, b);
    let c = run_trials(10, 3, 0.2);
    assert_ne!(a.last().unwrap().mean, c.last().unwrap().mean);
}

#[test]
fn bad_updates_are_refused() {
    let mut belief = DensityBelief::independent(&[1.0, 2.0], &[1.0, 1.0]).unwrap();
    let design = nalgebra::DMatrix::from_element(3, 2, 1.0);
    assert!(belief.update(&design, &DVector::zeros(2), 1.0).is_err());
    assert!(belief.update(&design, &DVector::zeros(3), -1.0).is_err());
    let mut nan = DVector::zeros(3);
    nan[1] = f64::NAN;
    let before = belief.clone();
    assert!(belief.update(&design, &nan, 1.0).is_err());
    assert_eq!(belief, before, "a refused update leaves the belief alone");
    assert!(DensityBelief::independent(&[1.0], &[0.0]).is_err());
}
