//! Recursive Newton-Euler inverse dynamics: `τ = M(θ) θ̈ + C(θ, θ̇) θ̇ − τ^g + η θ̇`, the
//! equation of motion (A.7) with viscous friction (A.47) solved for the joint torques.
//! Gravity enters as an upward acceleration of the base (Featherstone 2008, §5.3).

use nalgebra::{DVector, Vector3};

use super::model::{joint_placements, Data, Model};
use super::DynamicsError;

/// Joint torques for state `(q, qd)` and accelerations `qdd` (written to `data.tau`).
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    model.check_vector("q", q)?;
    model.check_vector("qd", qd)?;
    model.check_vector("qdd", qdd)?;
    joint_placements(model, data, q);
    forward_pass(model, data, qd, qdd, true);
    backward_pass(model, data, qd);
    Ok(&data.tau)
}

/// Gravity, Coriolis, centrifugal and friction torques `RNEA(q, qd, 0)` (the bias forces, the
/// negated `N(θ, θ̇)` of A.6).
pub fn bias_forces<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    let zeros = vec![0.0; model.dof()];
    rnea(model, data, q, qd, &zeros)
}

/// Gravity torques alone, `−τ^g` of (A.41).
pub fn gravity_torques<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    let zeros = vec![0.0; model.dof()];
    rnea(model, data, q, &zeros, &zeros)
}

/// Velocities and accelerations of every body in its own frame, with gravity folded into the
/// base acceleration when `with_gravity`. Expects `data.local` to be set.
#[inline]
pub(crate) fn forward_pass(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
    with_gravity: bool,
) {
    let base_acc = if with_gravity {
        -model.gravity
    } else {
        Vector3::zeros()
    };
    for (i, joint) in model.joints.iter().enumerate() {
        let x = data.local[i];
        let (omega_p, vel_p, alpha_p, acc_p) = match joint.parent {
            Some(p) => (data.omega[p], data.vel[p], data.alpha[p], data.acc[p]),
            None => (
                Vector3::zeros(),
                Vector3::zeros(),
                Vector3::zeros(),
                base_acc,
            ),
        };
        let (w, v) = x.motion_to_child(&omega_p, &vel_p);
        let (al, ac) = x.motion_to_child(&alpha_p, &acc_p);
        let joint_rate = joint.axis.scaled(qd[i]);
        let omega = w + joint_rate;
        data.omega[i] = omega;
        data.vel[i] = v;
        // a_i = X a_p + S θ̈ + v_i × S θ̇ (spatial acceleration; S θ̇ has no linear part).
        data.alpha[i] = al + joint.axis.scaled(qdd[i]) + omega.cross(&joint_rate);
        data.acc[i] = ac + v.cross(&joint_rate);
    }
}

/// Body forces, accumulated towards the root, projected on the joint axes (plus friction η θ̇).
#[inline]
pub(crate) fn backward_pass(model: &Model, data: &mut Data, qd: &[f64]) {
    for (i, joint) in model.joints.iter().enumerate() {
        let (n, f) =
            joint
                .inertia
                .newton_euler(&data.omega[i], &data.vel[i], &data.alpha[i], &data.acc[i]);
        data.moment[i] = n;
        data.force[i] = f;
    }
    for i in (0..model.dof()).rev() {
        let joint = &model.joints[i];
        data.tau[i] = joint.axis.dot(&data.moment[i]) + joint.damping * qd[i];
        if let Some(p) = joint.parent {
            let (n, f) = data.local[i].force_to_parent(&data.moment[i], &data.force[i]);
            data.moment[p] += n;
            data.force[p] += f;
        }
    }
}
