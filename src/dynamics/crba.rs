//! Composite-rigid-body algorithm: the joint-space mass matrix `M(θ)` of (A.6), `M = Σ M_i`
//! with `M_i = m_i J_i'J_i + (rotational part)` (A.8), computed from composite inertias
//! (Featherstone 2008, §6.2) in O(n·depth).

use nalgebra::DMatrix;

use super::model::{joint_placements, Data, Model};
use super::DynamicsError;

/// The full symmetric mass matrix at configuration `q` (written to `data.mass_matrix`).
pub fn crba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    model.check_vector("q", q)?;
    joint_placements(model, data, q);
    composite_rigid_body(model, data);
    Ok(&data.mass_matrix)
}

/// The mass matrix and the bias torques `b(q, q̇)` of one configuration, sharing the joint
/// placements (what a semi-implicit integrator needs each step).
pub fn mass_matrix_and_bias<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<(&'d DMatrix<f64>, &'d nalgebra::DVector<f64>), DynamicsError> {
    model.check_vector("q", q)?;
    model.check_vector("qd", qd)?;
    joint_placements(model, data, q);
    let zeros = [0.0; 64];
    let heap;
    let qdd: &[f64] = if model.dof() <= 64 {
        &zeros[..model.dof()]
    } else {
        heap = vec![0.0; model.dof()];
        &heap
    };
    super::rnea::forward_pass(model, data, qd, qdd, true);
    super::rnea::backward_pass(model, data, qd);
    composite_rigid_body(model, data);
    Ok((&data.mass_matrix, &data.tau))
}

/// CRBA proper, from the placements in `data`.
fn composite_rigid_body(model: &Model, data: &mut Data) {
    for (i, joint) in model.joints.iter().enumerate() {
        data.composite[i] = joint.inertia;
    }
    for i in (0..model.dof()).rev() {
        let joint = &model.joints[i];
        let axis = &joint.axis;
        let ic = data.composite[i];
        // F = I_c S with S = (u, 0): moment I_o u, force u × h.
        let mut moment = axis.mul_by(&ic.rotational);
        let mut force = axis.cross(&ic.first_moment);
        data.mass_matrix[(i, i)] = axis.dot(&moment);
        let mut j = i;
        while let Some(p) = model.joints[j].parent {
            let (n, f) = data.local[j].force_to_parent(&moment, &force);
            moment = n;
            force = f;
            let value = model.joints[p].axis.dot(&moment);
            data.mass_matrix[(i, p)] = value;
            data.mass_matrix[(p, i)] = value;
            j = p;
        }
        if let Some(p) = joint.parent {
            let up = ic.to_parent(&data.local[i]);
            data.composite[p] = data.composite[p].add(&up);
        }
    }
    // Entries between joints on different branches are zero.
    zero_unrelated(model, &mut data.mass_matrix);
}

fn zero_unrelated(model: &Model, m: &mut DMatrix<f64>) {
    let n = model.dof();
    // A chain (every parent is i-1) has no unrelated pairs; skip the check then.
    if model
        .joints
        .iter()
        .enumerate()
        .all(|(i, j)| j.parent == i.checked_sub(1))
    {
        return;
    }
    for i in 0..n {
        for k in 0..i {
            if !model.ancestors(i).any(|a| a == k) {
                m[(i, k)] = 0.0;
                m[(k, i)] = 0.0;
            }
        }
    }
}
