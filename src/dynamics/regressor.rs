//! The joint-torque regressor of (A.49)-(A.51): `τ = c_t γ`, linear in the inertial
//! parameters `γ` (11 per link: `m, m·b, Vec6[I], η`), and the known/unknown split of
//! appendix B, (B.1)-(B.2).
//!
//! The seed derives `c_t` term by term from centre-of-mass Jacobians (A.19-A.45). Here the same
//! matrix is computed the way Atkeson, An & Hollerbach (1986) do: each body's Newton-Euler force
//! is linear in its ten parameters, `f_i = Y_i(v_i, a_i) π_i`, and joint `j` feels the forces
//! of every body in its subtree, so column block `i` of row `j` is `S_jᵀ X_{j←i}ᵀ Y_i`.
//! Columns are per link, `[m, h_x, h_y, h_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz, η]` with
//! `h = m·b` and `I` about the link frame origin (the form in which A.19 is linear);
//! [`Model::seed_grouped_order`] reorders them into the grouped layout of (A.51).

use nalgebra::{DMatrix, DVector, Vector3};

use super::kinematics::update_world_placements;
use super::model::{joint_placements, Data, Model, PARAMETERS_PER_LINK};
use super::rnea::forward_pass;
use super::DynamicsError;

/// `c_t` of (A.50) at state `(q, qd, qdd)` (n × 11n, written to `data.regressor`).
pub fn joint_torque_regressor<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    model.check_vector("q", q)?;
    model.check_vector("qd", qd)?;
    model.check_vector("qdd", qdd)?;
    joint_placements(model, data, q);
    forward_pass(model, data, qd, qdd, true);
    update_world_placements(model, data);
    data.regressor.as_mut_slice().fill(0.0);
    let n = model.dof();
    let rows = n;
    // Joint axes in world coordinates, once per joint.
    for j in 0..n {
        let w = &data.world[j];
        data.axis_world[j] = model.joints[j].axis.mul_by(&w.rotation);
    }
    let out = data.regressor.as_mut_slice();
    for i in 0..n {
        let wi = &data.world[i];
        let (omega, alpha) = (&data.omega[i], &data.alpha[i]);
        // Classical linear acceleration of the body origin (the mass column's force).
        let lin_acc = data.acc[i] + omega.cross(&data.vel[i]);
        let omega_sq = omega.norm_squared();
        let base = i * PARAMETERS_PER_LINK;
        let mut j = Some(i);
        while let Some(jj) = j {
            // Joint jj's axis z and a point on it r, in body i's frame, so that
            // τ_jj = z · (n − r × f) = z · n + (r × z) · f for a body force (n, f) about the
            // body origin.
            let (z, r) = if jj == i {
                (model.joints[i].axis.vector(), Vector3::zeros())
            } else {
                (
                    wi.rotation.tr_mul(&data.axis_world[jj]),
                    wi.rotation
                        .tr_mul(&(data.world[jj].translation - wi.translation)),
                )
            };
            let e = r.cross(&z);
            let mut put = |k: usize, v: f64| out[(base + k) * rows + jj] = v;
            // m: n = 0, f = a + ω × v.
            put(0, e.dot(&lin_acc));
            // h_k: n = e_k × lin_acc, f = α × e_k + ω × (ω × e_k)
            //   z · (e_k × L) = (L × z)_k;  e · (α × e_k) = (e × α)_k;
            //   e · (ω (ω·e_k) − e_k |ω|²) = (e·ω) ω_k − e_k |ω|².
            let lz = lin_acc.cross(&z);
            let ea = e.cross(alpha);
            let ew = e.dot(omega);
            for k in 0..3 {
                put(1 + k, lz[k] + ea[k] + ew * omega[k] - e[k] * omega_sq);
            }
            // Vec6[I]: n = I α + ω × (I ω), f = 0:  z·(I α) + (z × ω)·(I ω).
            let u = z.cross(omega);
            let (a, w) = (alpha, omega);
            put(4, z.x * a.x + u.x * w.x);
            put(5, z.x * a.y + z.y * a.x + u.x * w.y + u.y * w.x);
            put(6, z.x * a.z + z.z * a.x + u.x * w.z + u.z * w.x);
            put(7, z.y * a.y + u.y * w.y);
            put(8, z.y * a.z + z.z * a.y + u.y * w.z + u.z * w.y);
            put(9, z.z * a.z + u.z * w.z);
            j = model.joints[jj].parent;
        }
        // Viscous friction (A.47): diag[θ̇].
        out[(base + 10) * rows + i] = qd[i];
    }
    Ok(&data.regressor)
}

/// Which links' parameters are known (B.1): their torque `τ^k = c^k γ^k` is subtracted and
/// only the unknown columns remain, `τ − τ^k = c^u γ^u` (B.2).
#[derive(Debug, Clone)]
pub struct ParameterSplit {
    /// Column indices (per-link layout) of the unknown parameters.
    pub unknown: Vec<usize>,
    /// Column indices of the known parameters.
    pub known: Vec<usize>,
}

impl ParameterSplit {
    /// Unknown = every parameter of the listed links (joint indices); known = the rest.
    pub fn unknown_links(model: &Model, links: &[usize]) -> Self {
        let mut unknown = Vec::new();
        let mut known = Vec::new();
        for i in 0..model.dof() {
            let cols = i * PARAMETERS_PER_LINK..(i + 1) * PARAMETERS_PER_LINK;
            if links.contains(&i) {
                unknown.extend(cols);
            } else {
                known.extend(cols);
            }
        }
        Self { unknown, known }
    }

    /// `(c^u, τ − c^k γ^k)` of (B.2) for one regressor `c_t`, torques `τ` and full parameters
    /// `γ` (only the known entries of `γ` are read).
    pub fn reduce(
        &self,
        regressor: &DMatrix<f64>,
        tau: &DVector<f64>,
        gamma: &DVector<f64>,
    ) -> (DMatrix<f64>, DVector<f64>) {
        let unknown = regressor.select_columns(self.unknown.iter());
        let mut rhs = tau.clone();
        for &k in &self.known {
            rhs.axpy(-gamma[k], &regressor.column(k), 1.0);
        }
        (unknown, rhs)
    }
}
