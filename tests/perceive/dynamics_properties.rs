//! Property tests of the dynamics identities (STYLE 9): regressor·γ = RNEA, M symmetric
//! positive definite, forward dynamics inverts inverse dynamics, Jacobians match finite
//! differences; on the 7-DoF arm and on random URDF trees with general axes and fixed links.

use nalgebra::{DVector, Vector3};
use perceive::dynamics::{
    aba, base_parameters, bias_forces, crba, forward_dynamics_crba, forward_kinematics,
    frame_jacobian, frame_placement, joint_torque_regressor, rnea, Model, ParameterSplit,
    PARAMETERS_PER_LINK,
};
use proptest::prelude::*;

use super::common::{human_arm, max_abs_diff, state, tree_model, tree_spec};

fn check_regressor(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) {
    let mut data = model.data();
    let tau = rnea(model, &mut data, q, qd, qdd).unwrap().clone();
    let y = joint_torque_regressor(model, &mut data, q, qd, qdd).unwrap();
    let from_regressor = y * model.parameters();
    let scale = 1.0 + tau.amax();
    assert!(
        max_abs_diff(from_regressor.as_slice(), tau.as_slice()) < 1e-10 * scale,
        "regressor·γ {from_regressor} != RNEA {tau}"
    );
}

fn check_mass_matrix(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) {
    let mut data = model.data();
    let m = crba(model, &mut data, q).unwrap().clone();
    assert!((&m - m.transpose()).amax() < 1e-12, "M not symmetric");
    let eig = m.clone().symmetric_eigen().eigenvalues;
    assert!(eig.min() > 0.0, "M not positive definite: {eig}");
    // M q̈ + b(q, q̇) = RNEA(q, q̇, q̈)
    let b = bias_forces(model, &mut data, q, qd).unwrap().clone();
    let tau = rnea(model, &mut data, q, qd, qdd).unwrap().clone();
    let lhs = &m * DVector::from_column_slice(qdd) + b;
    assert!(max_abs_diff(lhs.as_slice(), tau.as_slice()) < 1e-10 * (1.0 + tau.amax()));
}

fn check_forward_inverse(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) {
    let mut data = model.data();
    let tau = rnea(model, &mut data, q, qd, qdd).unwrap().clone();
    // Forward dynamics loses digits in proportion to the mass matrix's condition number (large
    // near singular poses, e.g. the shoulder at −90°), so the tolerance scales with it.
    let m = crba(model, &mut data, q).unwrap().clone();
    let eig = m.symmetric_eigenvalues();
    let cond = eig.amax() / eig.iter().fold(f64::INFINITY, |a, &b| a.min(b.abs()));
    let tol = 1e-8f64.max(1e-14 * cond) * (1.0 + tau.amax());
    let back = aba(model, &mut data, q, qd, tau.as_slice())
        .unwrap()
        .clone();
    assert!(
        max_abs_diff(back.as_slice(), qdd) < tol,
        "ABA(RNEA(qdd)) = {back} != {qdd:?} (cond {cond:.3e})"
    );
    let by_crba = forward_dynamics_crba(model, &mut data, q, qd, tau.as_slice()).unwrap();
    assert!(
        max_abs_diff(by_crba.as_slice(), back.as_slice()) < tol,
        "CRBA {by_crba} vs ABA {back} (cond {cond:.3e})"
    );
}

/// Rotation vector of a small rotation `r` (the skew part; exact to O(θ³), better
/// conditioned than an arccos-based log map for the 1e-6 steps used here).
fn log_rotation(r: &nalgebra::Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5
}

fn check_jacobians(model: &Model, q: &[f64]) {
    let mut data = model.data();
    let h = 1e-6;
    for frame in 0..model.frames.len() {
        let jac = frame_jacobian(model, &mut data, q, frame).unwrap().clone();
        forward_kinematics(model, &mut data, q).unwrap();
        for k in 0..model.dof() {
            let mut qp = q.to_vec();
            let mut qm = q.to_vec();
            qp[k] += h;
            qm[k] -= h;
            forward_kinematics(model, &mut data, &qp).unwrap();
            let xp = frame_placement(model, &data, frame);
            forward_kinematics(model, &mut data, &qm).unwrap();
            let xm = frame_placement(model, &data, frame);
            let lin = (xp.translation - xm.translation) / (2.0 * h);
            // world-frame angular velocity: log(R(q+h) R(q-h)ᵀ) / 2h
            let ang = log_rotation(&(xp.rotation * xm.rotation.transpose())) / (2.0 * h);
            let col = jac.column(k);
            for r in 0..3 {
                assert!(
                    (col[r] - lin[r]).abs() < 1e-6,
                    "frame {frame} joint {k} linear row {r}"
                );
                assert!(
                    (col[3 + r] - ang[r]).abs() < 1e-6,
                    "frame {frame} joint {k} angular row {r}"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn regressor_times_parameters_equals_rnea((q, qd, qdd) in state(7)) {
        check_regressor(&human_arm(), &q, &qd, &qdd);
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite((q, qd, qdd) in state(7)) {
        check_mass_matrix(&human_arm(), &q, &qd, &qdd);
    }

    #[test]
    fn forward_dynamics_inverts_inverse_dynamics((q, qd, qdd) in state(7)) {
        check_forward_inverse(&human_arm(), &q, &qd, &qdd);
    }

    #[test]
    fn jacobians_match_finite_differences((q, _qd, _qdd) in state(7)) {
        check_jacobians(&human_arm(), &q);
    }

    #[test]
    fn identities_hold_on_random_trees(
        (spec, (q, qd, qdd)) in tree_spec().prop_flat_map(|s| {
            let n = s.joints.len();
            (Just(s), state(n))
        })
    ) {
        let model = tree_model(&spec);
        check_regressor(&model, &q, &qd, &qdd);
        check_mass_matrix(&model, &q, &qd, &qdd);
        check_forward_inverse(&model, &q, &qd, &qdd);
        check_jacobians(&model, &q);
    }
}

#[test]
fn base_parameters_reproduce_the_full_regressor() {
    let model = human_arm();
    let base = base_parameters(&model, 60, 7).unwrap();
    assert!(base.count() < model.dof() * PARAMETERS_PER_LINK);
    assert!(
        base.count() > model.dof(),
        "at least the friction terms are identifiable"
    );
    let beta = base.from_full(&model.parameters());
    let mut data = model.data();
    // States not used to find the base: W γ = W_b β.
    for s in 0..10 {
        let t = s as f64 * 0.37;
        let q: Vec<f64> = (0..7).map(|j| (t + j as f64).sin() * 0.8 - 0.3).collect();
        let qd: Vec<f64> = (0..7).map(|j| (2.0 * t + j as f64).cos()).collect();
        let qdd: Vec<f64> = (0..7).map(|j| (3.0 * t - j as f64).sin() * 3.0).collect();
        let w = joint_torque_regressor(&model, &mut data, &q, &qd, &qdd)
            .unwrap()
            .clone();
        let full = &w * model.parameters();
        let reduced = base.reduce_regressor(&w) * &beta;
        assert!(max_abs_diff(full.as_slice(), reduced.as_slice()) < 1e-9);
    }
    // The first joint's axis is horizontal (y) on a fixed base: the first link's mass never
    // acts (it sits on the axis frame origin, which does not move), so it is dependent.
    assert!(base.dependent.contains(&0));
}

#[test]
fn known_unknown_split_isolates_a_link() {
    // (B.1)-(B.2): with every link but the hand known, τ − c^k γ^k = c^u γ^u.
    let model = human_arm();
    let hand = model.joint_index("wrist_deviation").unwrap();
    let split = ParameterSplit::unknown_links(&model, &[hand]);
    let (q, qd, qdd) = (vec![0.2; 7], vec![-0.4; 7], vec![1.1; 7]);
    let mut data = model.data();
    let tau = rnea(&model, &mut data, &q, &qd, &qdd).unwrap().clone();
    let y = joint_torque_regressor(&model, &mut data, &q, &qd, &qdd)
        .unwrap()
        .clone();
    let gamma = model.parameters();
    let (cu, rhs) = split.reduce(&y, &tau, &gamma);
    assert_eq!(cu.ncols(), PARAMETERS_PER_LINK);
    let gu = gamma.select_rows(split.unknown.iter());
    assert!(max_abs_diff((cu * gu).as_slice(), rhs.as_slice()) < 1e-10);
}

#[test]
fn seed_grouped_order_is_a_permutation_in_a51_layout() {
    let model = human_arm();
    let perm = model.seed_grouped_order();
    let mut sorted = perm.clone();
    sorted.sort();
    assert_eq!(sorted, (0..77).collect::<Vec<_>>());
    // First the seven masses, then m·b of link 0, ...
    assert_eq!(&perm[..7], &[0, 11, 22, 33, 44, 55, 66]);
    assert_eq!(&perm[7..10], &[1, 2, 3]);
    assert_eq!(&perm[70..], &[10, 21, 32, 43, 54, 65, 76]);
}

#[test]
fn dimension_and_nan_errors_name_the_argument() {
    let model = human_arm();
    let mut data = model.data();
    let err = rnea(&model, &mut data, &[0.0; 6], &[0.0; 7], &[0.0; 7]).unwrap_err();
    assert!(
        err.to_string().contains("q has 6 entries, expected 7"),
        "{err}"
    );
    let mut qd = vec![0.0; 7];
    qd[3] = f64::NAN;
    let err = aba(&model, &mut data, &[0.0; 7], &qd, &[0.0; 7]).unwrap_err();
    assert!(err.to_string().contains("qd[3] = NaN"), "{err}");
}

#[test]
fn energy_balance_without_friction() {
    // d/dt (½ q̇ᵀ M q̇) + d/dt V = q̇ᵀ τ along a free motion with τ = 0 and η = 0: total energy
    // is conserved by an accurate integration of ABA (RK4, 0.1 ms).
    let mut model = human_arm();
    for j in &mut model.joints {
        j.damping = 0.0;
    }
    let mut data = model.data();
    let energy = |data: &mut perceive::dynamics::Data, q: &[f64], qd: &[f64]| {
        let m = crba(&model, data, q).unwrap().clone();
        let v = DVector::from_column_slice(qd);
        let kinetic = 0.5 * v.dot(&(&m * &v));
        // potential: work against gravity of each body's centre of mass
        forward_kinematics(&model, data, q).unwrap();
        let potential: f64 = (0..model.dof())
            .map(|i| {
                let w = data.body_placement(i);
                let c = w.transform_point(&model.joints[i].inertia.com());
                -model.joints[i].inertia.mass * model.gravity.dot(&c)
            })
            .sum();
        kinetic + potential
    };
    let mut q = vec![0.3, 0.4, -0.2, -0.9, 0.5, 0.2, -0.1];
    let mut qd = vec![0.5, -0.3, 0.8, 0.2, -0.6, 0.4, 0.3];
    let e0 = energy(&mut data, &q, &qd);
    let dt = 1e-4;
    let zero = vec![0.0; 7];
    let f = |q: &[f64], qd: &[f64]| {
        aba(&model, &mut model.data(), q, qd, &zero)
            .unwrap()
            .clone()
    };
    for _ in 0..5000 {
        let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
            a.iter().zip(b).map(|(x, y)| x + s * y).collect()
        };
        let k1v = f(&q, &qd);
        let k1q = qd.clone();
        let k2q = add(&qd, k1v.as_slice(), dt / 2.0);
        let k2v = f(&add(&q, &k1q, dt / 2.0), &k2q);
        let k3q = add(&qd, k2v.as_slice(), dt / 2.0);
        let k3v = f(&add(&q, &k2q, dt / 2.0), &k3q);
        let k4q = add(&qd, k3v.as_slice(), dt);
        let k4v = f(&add(&q, &k3q, dt), &k4q);
        for j in 0..7 {
            q[j] += dt / 6.0 * (k1q[j] + 2.0 * k2q[j] + 2.0 * k3q[j] + k4q[j]);
            qd[j] += dt / 6.0 * (k1v[j] + 2.0 * k2v[j] + 2.0 * k3v[j] + k4v[j]);
        }
    }
    let e1 = energy(&mut data, &q, &qd);
    assert!(
        (e1 - e0).abs() < 1e-7 * (1.0 + e0.abs()),
        "energy {e0} -> {e1}"
    );
}
