//! Articulated-body algorithm: forward dynamics `θ̈ = M⁻¹(τ + N(θ, θ̇))` of (A.6) in O(n)
//! (Featherstone 2008, §7.3), with the viscous friction of (A.47). [`forward_dynamics_crba`]
//! gives the same result by CRBA and a Cholesky factorisation, for checking and for small models.

use nalgebra::{DVector, Vector3};

use super::crba::crba;
use super::model::{joint_placements, Data, Model};
use super::rnea::bias_forces;
use super::spatial::ArticulatedInertia;
use super::DynamicsError;

/// Joint accelerations for state `(q, qd)` under joint torques `tau` (written to `data.qdd`).
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    model.check_vector("q", q)?;
    model.check_vector("qd", qd)?;
    model.check_vector("tau", tau)?;
    joint_placements(model, data, q);
    let n = model.dof();
    // Pass 1: velocities, velocity-product accelerations c_i, bias forces p_i.
    for (i, joint) in model.joints.iter().enumerate() {
        let x = data.local[i];
        let (omega_p, vel_p) = match joint.parent {
            Some(p) => (data.omega[p], data.vel[p]),
            None => (Vector3::zeros(), Vector3::zeros()),
        };
        let (w, v) = x.motion_to_child(&omega_p, &vel_p);
        let joint_rate = joint.axis.scaled(qd[i]);
        let omega = w + joint_rate;
        data.omega[i] = omega;
        data.vel[i] = v;
        data.c_ang[i] = omega.cross(&joint_rate);
        data.c_lin[i] = v.cross(&joint_rate);
        let zero = Vector3::zeros();
        let (n_b, f_b) = joint.inertia.newton_euler(&omega, &v, &zero, &zero);
        data.moment[i] = n_b;
        data.force[i] = f_b;
        data.articulated[i] = ArticulatedInertia::from_rigid(&joint.inertia);
    }
    // Pass 2: articulated inertias and bias forces towards the root.
    for i in (0..n).rev() {
        let joint = &model.joints[i];
        let axis = &joint.axis;
        let ia = data.articulated[i];
        // U = I^A S = (A u, Bᵀ u); Bᵀ u is row u of B.
        let u_ang = axis.mul_by(&ia.aa);
        let u_lin = axis.mul_by(&ia.al.transpose());
        let d = axis.dot(&u_ang);
        let d_inv = 1.0 / d;
        let u = tau[i] - joint.damping * qd[i] - axis.dot(&data.moment[i]);
        data.u_ang[i] = u_ang;
        data.u_lin[i] = u_lin;
        data.d_inv[i] = d_inv;
        data.u_scalar[i] = u;
        if let Some(p) = joint.parent {
            let reduced = ArticulatedInertia {
                aa: ia.aa - u_ang * u_ang.transpose() * d_inv,
                al: ia.al - u_ang * u_lin.transpose() * d_inv,
                ll: ia.ll - u_lin * u_lin.transpose() * d_inv,
            };
            let (ic_n, ic_f) = reduced.mul_motion(&data.c_ang[i], &data.c_lin[i]);
            let scale = u * d_inv;
            let pa_n = data.moment[i] + ic_n + u_ang * scale;
            let pa_f = data.force[i] + ic_f + u_lin * scale;
            let x = &data.local[i];
            let up = reduced.to_parent(x);
            data.articulated[p].add_assign(&up);
            let (n_p, f_p) = x.force_to_parent(&pa_n, &pa_f);
            data.moment[p] += n_p;
            data.force[p] += f_p;
        }
    }
    // Pass 3: accelerations from the root out.
    let base_acc = -model.gravity;
    for (i, joint) in model.joints.iter().enumerate() {
        let (alpha_p, acc_p) = match joint.parent {
            Some(p) => (data.alpha[p], data.acc[p]),
            None => (Vector3::zeros(), base_acc),
        };
        let (al, ac) = data.local[i].motion_to_child(&alpha_p, &acc_p);
        let al = al + data.c_ang[i];
        let ac = ac + data.c_lin[i];
        let qdd =
            (data.u_scalar[i] - data.u_ang[i].dot(&al) - data.u_lin[i].dot(&ac)) * data.d_inv[i];
        data.qdd[i] = qdd;
        data.alpha[i] = al + joint.axis.scaled(qdd);
        data.acc[i] = ac;
    }
    Ok(&data.qdd)
}

/// Forward dynamics by `M θ̈ = τ − b(θ, θ̇)` with CRBA and a Cholesky factorisation.
pub fn forward_dynamics_crba(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<DVector<f64>, DynamicsError> {
    model.check_vector("tau", tau)?;
    let bias = bias_forces(model, data, q, qd)?.clone();
    let m = crba(model, data, q)?.clone();
    let rhs = DVector::from_column_slice(tau) - bias;
    let chol = m
        .cholesky()
        .ok_or(DynamicsError::SingularMassMatrix { dof: model.dof() })?;
    Ok(chol.solve(&rhs))
}
