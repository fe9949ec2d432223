//! Sequential Bayesian linear regression of material densities (4.19 / C.13).
//!
//! While the hand holds an object, the torque the object causes is `τ^o_t = K_t H A δ` (4.18):
//! `K_t` is the hand link's ten regressor columns (A.50), `H A` the object's density map
//! (C.10). After each trial, the Gaussian belief `N(μ_δ, Σ_δ)` over the densities is updated with
//! the stacked `K H A` and `τ^o` of that trial; `η` is the precision of the torque noise, whose
//! inverse acts as a learning rate.

use nalgebra::{DMatrix, DVector};

use super::ellipsoid::CompositeObject;
use super::model::{Data, Model, PARAMETERS_PER_LINK};
use super::regressor::joint_torque_regressor;
use super::rnea::rnea;
use super::DynamicsError;

/// A Gaussian belief over material densities (kg/m³).
#[derive(Debug, Clone, PartialEq)]
pub struct DensityBelief {
    /// Mean `μ_δ`.
    pub mean: DVector<f64>,
    /// Covariance `Σ_δ` (symmetric positive definite).
    pub covariance: DMatrix<f64>,
}

impl DensityBelief {
    /// A prior with independent densities: means and standard deviations per material.
    pub fn independent(means: &[f64], std_devs: &[f64]) -> Result<Self, DynamicsError> {
        if means.len() != std_devs.len() {
            return Err(DynamicsError::DimensionMismatch {
                what: "prior standard deviations",
                expected: means.len(),
                found: std_devs.len(),
            });
        }
        if let Some((i, s)) = std_devs
            .iter()
            .enumerate()
            .find(|(_, s)| !(s.is_finite() && **s > 0.0))
        {
            return Err(DynamicsError::InvalidBelief {
                reason: format!("standard deviation {s} of material {i} must be positive"),
            });
        }
        Ok(Self {
            mean: DVector::from_column_slice(means),
            covariance: DMatrix::from_diagonal(&DVector::from_iterator(
                std_devs.len(),
                std_devs.iter().map(|s| s * s),
            )),
        })
    }

    /// Posterior standard deviations (square roots of the covariance diagonal).
    pub fn std_devs(&self) -> DVector<f64> {
        self.covariance.diagonal().map(f64::sqrt)
    }

    /// One update (C.13) with the design matrix `Φ = K H A` (rows × r), the observed object
    /// torques `τ^o` (rows) and the observation precision `η`:
    /// `Σ̄ = (Σ⁻¹ + η ΦᵀΦ)⁻¹`, `μ̄ = Σ̄ (Σ⁻¹ μ + η Φᵀ τ^o)`.
    pub fn update(
        &mut self,
        design: &DMatrix<f64>,
        torques: &DVector<f64>,
        eta: f64,
    ) -> Result<(), DynamicsError> {
        let r = self.mean.len();
        if design.ncols() != r {
            return Err(DynamicsError::DimensionMismatch {
                what: "design matrix columns",
                expected: r,
                found: design.ncols(),
            });
        }
        if design.nrows() != torques.len() {
            return Err(DynamicsError::DimensionMismatch {
                what: "object torques",
                expected: design.nrows(),
                found: torques.len(),
            });
        }
        if !(eta.is_finite() && eta > 0.0) {
            return Err(DynamicsError::InvalidBelief {
                reason: format!("observation precision η = {eta} must be positive"),
            });
        }
        if design.iter().chain(torques.iter()).any(|v| !v.is_finite()) {
            return Err(DynamicsError::InvalidBelief {
                reason: "the trial's design matrix or torques hold NaN or infinity".into(),
            });
        }
        let prior_precision = self
            .covariance
            .clone()
            .cholesky()
            .ok_or_else(|| DynamicsError::InvalidBelief {
                reason: "prior covariance is not positive definite".into(),
            })?
            .inverse();
        let precision = &prior_precision + design.tr_mul(design) * eta;
        let chol = precision
            .cholesky()
            .ok_or_else(|| DynamicsError::InvalidBelief {
                reason: "posterior precision is not positive definite".into(),
            })?;
        let rhs = &prior_precision * &self.mean + design.tr_mul(torques) * eta;
        self.mean = chol.solve(&rhs);
        let cov = chol.inverse();
        self.covariance = (&cov + cov.transpose()) * 0.5;
        Ok(())
    }
}

/// The torques and design matrix of one trial of holding `object` in the hand.
#[derive(Debug, Clone)]
pub struct ObjectTrial {
    /// `K H A` stacked over the trial's samples (rows = samples × joints, columns = materials).
    pub design: DMatrix<f64>,
    /// `τ^o = τ − τ^r` stacked likewise (B.2): measured torques minus the robot's own.
    pub object_torques: DVector<f64>,
}

impl ObjectTrial {
    /// Builds a trial from states `(q, qd, qdd)` and the torques measured at them, for an
    /// object (given in the frame of joint `hand`'s body) whose robot-only torques come from
    /// `model` (the known part of B.1).
    pub fn from_measurements(
        model: &Model,
        data: &mut Data,
        hand: usize,
        object_in_hand: &CompositeObject,
        states: &[[Vec<f64>; 3]],
        measured_torques: &[Vec<f64>],
    ) -> Result<Self, DynamicsError> {
        if states.len() != measured_torques.len() {
            return Err(DynamicsError::DimensionMismatch {
                what: "torque samples",
                expected: states.len(),
                found: measured_torques.len(),
            });
        }
        if hand >= model.dof() {
            return Err(DynamicsError::DimensionMismatch {
                what: "hand joint index",
                expected: model.dof(),
                found: hand,
            });
        }
        let n = model.dof();
        let map = object_in_hand.density_map();
        let mut design = DMatrix::zeros(states.len() * n, object_in_hand.materials);
        let mut torques = DVector::zeros(states.len() * n);
        for (s, ([q, qd, qdd], tau)) in states.iter().zip(measured_torques).enumerate() {
            model.check_vector("measured torque", tau)?;
            let robot = rnea(model, data, q, qd, qdd)?.clone();
            let regressor = joint_torque_regressor(model, data, q, qd, qdd)?;
            let base = hand * PARAMETERS_PER_LINK;
            let k = regressor.columns(base, 10);
            design.rows_mut(s * n, n).copy_from(&(k * &map));
            for j in 0..n {
                torques[s * n + j] = tau[j] - robot[j];
            }
        }
        Ok(Self {
            design,
            object_torques: torques,
        })
    }
}

/// A smooth excitation trajectory for identification: each joint moves as
/// `q_j(t) = c_j + A_j sin(2π f_j t + φ_j)` inside its limits, with analytic velocity and
/// acceleration. Amplitudes, frequencies and phases are drawn from `rng`.
#[derive(Debug, Clone)]
pub struct ExcitationTrajectory {
    center: Vec<f64>,
    amplitude: Vec<f64>,
    omega: Vec<f64>,
    phase: Vec<f64>,
}

impl ExcitationTrajectory {
    /// Draws a trajectory that uses up to `range_fraction` of each joint's range.
    pub fn random(model: &Model, range_fraction: f64, rng: &mut impl rand::Rng) -> Self {
        let n = model.dof();
        let mut t = Self {
            center: Vec::with_capacity(n),
            amplitude: Vec::with_capacity(n),
            omega: Vec::with_capacity(n),
            phase: Vec::with_capacity(n),
        };
        for joint in &model.joints {
            let (lo, hi) = joint.limits.unwrap_or((-1.0, 1.0));
            let half = 0.5 * (hi - lo);
            t.center.push(0.5 * (lo + hi));
            t.amplitude
                .push(half * range_fraction * rng.random_range(0.5..1.0));
            t.omega
                .push(2.0 * std::f64::consts::PI * rng.random_range(0.2..0.8));
            t.phase
                .push(rng.random_range(0.0..2.0 * std::f64::consts::PI));
        }
        t
    }

    /// `(q, qd, qdd)` at time `t` (s).
    pub fn state(&self, t: f64) -> [Vec<f64>; 3] {
        let n = self.center.len();
        let mut q = Vec::with_capacity(n);
        let mut qd = Vec::with_capacity(n);
        let mut qdd = Vec::with_capacity(n);
        for j in 0..n {
            let (s, c) = (self.omega[j] * t + self.phase[j]).sin_cos();
            let (a, w) = (self.amplitude[j], self.omega[j]);
            q.push(self.center[j] + a * s);
            qd.push(a * w * c);
            qdd.push(-a * w * w * s);
        }
        [q, qd, qdd]
    }
}

/// Simulates one trial of holding `object_in_hand` (densities `true_densities`) with joint
/// `hand`'s body: the joint torques of the arm-plus-object along `trajectory`, sampled at
/// `rate_hz` for `seconds`, with Gaussian torque noise of standard deviation `noise_nm` (N·m),
/// then returns the identification data of that trial.
#[allow(clippy::too_many_arguments)]
pub fn simulate_holding_trial(
    model: &Model,
    hand: usize,
    object_in_hand: &CompositeObject,
    true_densities: &[f64],
    trajectory: &ExcitationTrajectory,
    seconds: f64,
    rate_hz: f64,
    noise_nm: f64,
    rng: &mut impl rand::Rng,
) -> Result<ObjectTrial, DynamicsError> {
    use rand_distr::{Distribution, Normal};
    let held = model.with_attached(hand, &object_in_hand.inertia(true_densities)?)?;
    let noise = Normal::new(0.0, noise_nm.max(0.0)).map_err(|e| DynamicsError::InvalidBelief {
        reason: format!("torque noise {noise_nm}: {e}"),
    })?;
    let samples = (seconds * rate_hz).round().max(1.0) as usize;
    let mut data = held.data();
    let mut states = Vec::with_capacity(samples);
    let mut torques = Vec::with_capacity(samples);
    for s in 0..samples {
        let state = trajectory.state(s as f64 / rate_hz);
        let tau = rnea(&held, &mut data, &state[0], &state[1], &state[2])?;
        torques.push(tau.iter().map(|t| t + noise.sample(rng)).collect());
        states.push(state);
    }
    let mut robot_data = model.data();
    ObjectTrial::from_measurements(
        model,
        &mut robot_data,
        hand,
        object_in_hand,
        &states,
        &torques,
    )
}
