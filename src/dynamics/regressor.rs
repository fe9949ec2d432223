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
    data.regressor.fill(0.0);
    let n = model.dof();
    // World-frame joint screws S_j = (z_j, o_j × z_j), so that τ_j = S_j · (n₀, f₀) for a
    // force given at the world origin.
    let mut screw_ang = [Vector3::zeros(); 64];
    let mut screw_lin = [Vector3::zeros(); 64];
    let mut heap_ang = Vec::new();
    let mut heap_lin = Vec::new();
    let (s_ang, s_lin): (&mut [Vector3<f64>], &mut [Vector3<f64>]) = if n <= 64 {
        (&mut screw_ang[..n], &mut screw_lin[..n])
    } else {
        heap_ang.resize(n, Vector3::zeros());
        heap_lin.resize(n, Vector3::zeros());
        (&mut heap_ang[..], &mut heap_lin[..])
    };
    for j in 0..n {
        let w = &data.world[j];
        let z = w.rotation * model.joints[j].axis.vector();
        s_ang[j] = z;
        s_lin[j] = w.translation.cross(&z);
    }
    for i in 0..n {
        let columns = body_regressor(&data.omega[i], &data.vel[i], &data.alpha[i], &data.acc[i]);
        let w = data.world[i];
        let base = i * PARAMETERS_PER_LINK;
        for (k, (moment, force)) in columns.iter().enumerate() {
            let f0 = w.rotation * force;
            let n0 = w.rotation * moment + w.translation.cross(&f0);
            let mut j = Some(i);
            while let Some(jj) = j {
                data.regressor[(jj, base + k)] = s_ang[jj].dot(&n0) + s_lin[jj].dot(&f0);
                j = model.joints[jj].parent;
            }
        }
        // Viscous friction (A.47): diag[θ̇].
        data.regressor[(i, base + 10)] = qd[i];
    }
    Ok(&data.regressor)
}

/// `Y_i`: the body force `(moment, force)` produced by each of the ten parameters at unit value,
/// for body velocity `(ω, v)` and spatial acceleration `(α, a)`, all in the body frame.
#[inline]
fn body_regressor(
    omega: &Vector3<f64>,
    vel: &Vector3<f64>,
    alpha: &Vector3<f64>,
    acc: &Vector3<f64>,
) -> [(Vector3<f64>, Vector3<f64>); 10] {
    let zero = Vector3::zeros();
    // Mass: force a + ω × v (classical acceleration of the origin).
    let lin_acc = acc + omega.cross(vel);
    // First moment h: moment h × (a + ω × v), force α × h + ω × (ω × h).
    let h = |e: Vector3<f64>| (e.cross(&lin_acc), alpha.cross(&e) + omega.cross(&omega.cross(&e)));
    // Rotational inertia: moment I α + ω × (I ω), linear in Vec6[I].
    let (a, w) = (alpha, omega);
    let inertia = |la: Vector3<f64>, lw: Vector3<f64>| (la + w.cross(&lw), zero);
    [
        (zero, lin_acc),
        h(Vector3::x()),
        h(Vector3::y()),
        h(Vector3::z()),
        inertia(Vector3::new(a.x, 0.0, 0.0), Vector3::new(w.x, 0.0, 0.0)),
        inertia(Vector3::new(a.y, a.x, 0.0), Vector3::new(w.y, w.x, 0.0)),
        inertia(Vector3::new(a.z, 0.0, a.x), Vector3::new(w.z, 0.0, w.x)),
        inertia(Vector3::new(0.0, a.y, 0.0), Vector3::new(0.0, w.y, 0.0)),
        inertia(Vector3::new(0.0, a.z, a.y), Vector3::new(0.0, w.z, w.y)),
        inertia(Vector3::new(0.0, 0.0, a.z), Vector3::new(0.0, 0.0, w.z)),
    ]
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
