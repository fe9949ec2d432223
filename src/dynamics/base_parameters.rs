//! Base inertial parameters: the identifiable linear combinations of γ (Gautier 1990).
//!
//! Some columns of the regressor (A.50) are zero or linear combinations of others for every
//! motion (the first link's mass of a fixed base, or a massless link's parameters that only act
//! together with its neighbour's). In a regressor stacked over random states, a column that lies
//! in the span of the columns before it is dependent. The base
//! parameters are then `β = γ_b + K γ_d` with `W_d = W_b K`, and `W γ = W_b β` for every state.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::model::{Model, PARAMETERS_PER_LINK};
use super::regressor::joint_torque_regressor;
use super::DynamicsError;

/// The identifiable combinations of the inertial parameters of a model.
#[derive(Debug, Clone)]
pub struct BaseParameters {
    /// Indices (per-link layout) of the independent columns, ascending.
    pub independent: Vec<usize>,
    /// Indices of the columns that depend on the independent ones (including zero columns).
    pub dependent: Vec<usize>,
    /// `K` with `W_d = W_b K` (independent × dependent).
    pub combination: DMatrix<f64>,
}

impl BaseParameters {
    /// Number of base parameters.
    pub fn count(&self) -> usize {
        self.independent.len()
    }

    /// `β = γ_b + K γ_d`.
    pub fn from_full(&self, gamma: &DVector<f64>) -> DVector<f64> {
        let gb = DVector::from_iterator(
            self.independent.len(),
            self.independent.iter().map(|&i| gamma[i]),
        );
        let gd = DVector::from_iterator(
            self.dependent.len(),
            self.dependent.iter().map(|&i| gamma[i]),
        );
        gb + &self.combination * gd
    }

    /// The base regressor `W_b` (the independent columns of a full regressor).
    pub fn reduce_regressor(&self, regressor: &DMatrix<f64>) -> DMatrix<f64> {
        regressor.select_columns(self.independent.iter())
    }
}

/// Finds the base parameters from `samples` random states (drawn with `seed`; positions
/// within the joint limits, velocities and accelerations in ±2 rad/s, ±5 rad/s²).
pub fn base_parameters(
    model: &Model,
    samples: usize,
    seed: u64,
) -> Result<BaseParameters, DynamicsError> {
    let n = model.dof();
    let cols = n * PARAMETERS_PER_LINK;
    let samples = samples.max(cols.div_ceil(n.max(1)) + 5);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut data = model.data();
    let mut stacked = DMatrix::zeros(samples * n, cols);
    for s in 0..samples {
        let q = model.random_configuration(&mut rng);
        let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
        let qdd: Vec<f64> = (0..n).map(|_| rng.random_range(-5.0..5.0)).collect();
        let w = joint_torque_regressor(model, &mut data, &q, &qd, &qdd)?;
        stacked.view_mut((s * n, 0), (n, cols)).copy_from(w);
    }
    Ok(from_stacked_regressor(&stacked))
}

/// Base parameters of an already stacked regressor `W` (rows: samples × joints).
pub fn from_stacked_regressor(stacked: &DMatrix<f64>) -> BaseParameters {
    let cols = stacked.ncols();
    // Column scale for the rank decision: relative to the largest column norm.
    let max_norm = (0..cols)
        .map(|c| stacked.column(c).norm())
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    // Greedy Gram-Schmidt in column order (re-orthogonalised twice): a column is independent
    // when it keeps a residual after removing its projection on the columns kept before it.
    // (Householder QR without pivoting misjudges columns that follow a zero column.)
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let mut independent = Vec::new();
    let mut dependent = Vec::new();
    for c in 0..cols {
        let column = stacked.column(c).clone_owned();
        let norm = column.norm();
        let mut residual = column;
        for _ in 0..2 {
            for b in &basis {
                let proj = b.dot(&residual);
                residual.axpy(-proj, b, 1.0);
            }
        }
        let left = residual.norm();
        if left > 1e-7 * norm && left > 1e-10 * max_norm {
            basis.push(residual / left);
            independent.push(c);
        } else {
            dependent.push(c);
        }
    }
    let wb = stacked.select_columns(independent.iter());
    let wd = stacked.select_columns(dependent.iter());
    let combination = if dependent.is_empty() {
        DMatrix::zeros(independent.len(), 0)
    } else {
        // Least squares W_b K = W_d by QR of W_b (full column rank by construction).
        let qr = wb.qr();
        let qt_wd = qr.q().transpose() * wd;
        let mut k = qr
            .r()
            .solve_upper_triangular(&qt_wd)
            .unwrap_or_else(|| DMatrix::zeros(independent.len(), dependent.len()));
        // Entries that are rounding noise are exactly zero in theory.
        k.apply(|x| {
            if x.abs() < 1e-10 {
                *x = 0.0
            }
        });
        k
    };
    BaseParameters {
        independent,
        dependent,
        combination,
    }
}
