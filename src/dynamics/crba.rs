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
        let ic = &data.composite[i];
        // F = I_c S with S = (u, 0): moment I_o u, force u × h.
        let mut moment = axis.mul_by(&ic.rotational);
        let mut force = axis.cross(&ic.first_moment);
        data.mass_matrix[(i, i)] = axis.dot(&moment);
        let mut j = i;
        while let Some(p) = model.joints[j].parent {
            let (n, f) = force_up(model, data, j, &moment, &force);
            moment = n;
            force = f;
            let value = model.joints[p].axis.dot(&moment);
            data.mass_matrix[(i, p)] = value;
            data.mass_matrix[(p, i)] = value;
            j = p;
        }
        if let Some(p) = joint.parent {
            let up = if aligned(joint) {
                let (s, c) = data.sin_cos[i];
                ic.to_parent_about_axis(&joint.axis, s, c, &joint.parent_from_joint.translation)
            } else {
                ic.to_parent(&data.local[i])
            };
            let parent = &mut data.composite[p];
            parent.mass += up.mass;
            parent.first_moment += up.first_moment;
            parent.rotational += up.rotational;
        }
    }
    // Entries between joints on different branches are zero.
    zero_unrelated(model, &mut data.mass_matrix);
}

/// Whether joint `j`'s placement is `translation ∘ rotation about a coordinate axis`, for which
/// the sparse rotation helpers apply.
#[inline]
fn aligned(joint: &super::model::Joint) -> bool {
    joint.placement_is_translation && !matches!(joint.axis, super::spatial::JointAxis::General(_))
}

/// A force of body `j` in its parent's frame.
#[inline]
fn force_up(
    model: &Model,
    data: &Data,
    j: usize,
    moment: &nalgebra::Vector3<f64>,
    force: &nalgebra::Vector3<f64>,
) -> (nalgebra::Vector3<f64>, nalgebra::Vector3<f64>) {
    let joint = &model.joints[j];
    if aligned(joint) {
        let (s, c) = data.sin_cos[j];
        let f = joint.axis.rotate(s, c, force);
        let n = joint.axis.rotate(s, c, moment) + joint.parent_from_joint.translation.cross(&f);
        (n, f)
    } else {
        data.local[j].force_to_parent(moment, force)
    }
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
