//! An independent reference: Pinocchio's values on the same URDF (fixture and its generator in
//! tests/fixtures/pinocchio/). RNEA, CRBA, ABA, the regressor mapped to Pinocchio's
//! 10-parameter convention, and the grasp frame's placement and Jacobian all match to 1e-9.

use perceive::dynamics::{
    aba, crba, forward_kinematics, frame_jacobian, frame_placement, joint_torque_regressor, rnea,
    PARAMETERS_PER_LINK,
};
use serde::Deserialize;

use super::common::{human_arm, max_abs_diff, repo_path};

#[derive(Deserialize)]
struct Golden {
    gravity: f64,
    joint_names: Vec<String>,
    dynamic_parameters: Vec<Vec<f64>>,
    damping: Vec<f64>,
    states: Vec<GoldenState>,
}

#[derive(Deserialize)]
struct GoldenState {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    tau_in: Vec<f64>,
    rnea: Vec<f64>,
    mass_matrix: Vec<Vec<f64>>,
    aba: Vec<f64>,
    regressor: Vec<Vec<f64>>,
    grasp_translation: Vec<f64>,
    grasp_rotation: Vec<Vec<f64>>,
    grasp_jacobian: Vec<Vec<f64>>,
}

/// Column `k` of our per-link block → Pinocchio's column: ours is
/// `[m, h, Ixx, Ixy, Ixz, Iyy, Iyz, Izz, η]`, Pinocchio's `[m, h, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`.
const TO_PINOCCHIO: [usize; 10] = [0, 1, 2, 3, 4, 5, 7, 6, 8, 9];

fn golden() -> Golden {
    let path = repo_path("tests/fixtures/pinocchio/human_arm_7dof.json");
    let text = std::fs::read_to_string(&path).expect("fixture present");
    serde_json::from_str(&text).expect("fixture parses")
}

const TOL: f64 = 1e-9;

#[test]
fn model_matches_pinocchio_parse() {
    let g = golden();
    let model = human_arm();
    assert_eq!(g.gravity, -model.gravity.z);
    let names: Vec<_> = model.joints.iter().map(|j| j.name.clone()).collect();
    assert_eq!(names, g.joint_names);
    for (i, (pin, joint)) in g.dynamic_parameters.iter().zip(&model.joints).enumerate() {
        let ours = joint.inertia.to_parameters();
        for k in 0..10 {
            assert!(
                (ours[k] - pin[TO_PINOCCHIO[k]]).abs() < 1e-12,
                "body {i} parameter {k}: {} vs {}",
                ours[k],
                pin[TO_PINOCCHIO[k]]
            );
        }
        assert_eq!(joint.damping, g.damping[i]);
    }
}

#[test]
fn dynamics_match_pinocchio() {
    let g = golden();
    let model = human_arm();
    let mut data = model.data();
    let grasp = model.frame_index("grasp").unwrap();
    let n = model.dof();
    assert!(g.states.len() >= 16);
    for (s, st) in g.states.iter().enumerate() {
        let tau = rnea(&model, &mut data, &st.q, &st.v, &st.a).unwrap();
        assert!(
            max_abs_diff(tau.as_slice(), &st.rnea) < TOL,
            "state {s}: rnea"
        );

        let m = crba(&model, &mut data, &st.q).unwrap();
        for r in 0..n {
            for c in 0..n {
                assert!(
                    (m[(r, c)] - st.mass_matrix[r][c]).abs() < TOL,
                    "state {s}: M[{r},{c}]"
                );
            }
        }

        let qdd = aba(&model, &mut data, &st.q, &st.v, &st.tau_in).unwrap();
        assert!(
            max_abs_diff(qdd.as_slice(), &st.aba) < TOL,
            "state {s}: aba"
        );

        let y = joint_torque_regressor(&model, &mut data, &st.q, &st.v, &st.a).unwrap();
        for r in 0..n {
            for body in 0..n {
                for k in 0..10 {
                    let ours = y[(r, body * PARAMETERS_PER_LINK + k)];
                    let theirs = st.regressor[r][body * 10 + TO_PINOCCHIO[k]];
                    assert!(
                        (ours - theirs).abs() < TOL,
                        "state {s}: regressor row {r} body {body} parameter {k}: {ours} vs {theirs}"
                    );
                }
            }
        }

        forward_kinematics(&model, &mut data, &st.q).unwrap();
        let x = frame_placement(&model, &data, grasp);
        for r in 0..3 {
            assert!((x.translation[r] - st.grasp_translation[r]).abs() < TOL);
            for c in 0..3 {
                assert!((x.rotation[(r, c)] - st.grasp_rotation[r][c]).abs() < TOL);
            }
        }
        let jac = frame_jacobian(&model, &mut data, &st.q, grasp).unwrap();
        for r in 0..6 {
            for c in 0..n {
                assert!(
                    (jac[(r, c)] - st.grasp_jacobian[r][c]).abs() < TOL,
                    "state {s}: J[{r},{c}]"
                );
            }
        }
    }
}
