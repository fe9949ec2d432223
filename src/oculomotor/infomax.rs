//! The infomax eye (seed 3.2): planning in belief space over the eye's state and the belief
//! about the target, `s = [θ, θ̇, Ẑ, σ_Z]`, solved with iLQG.
//!
//! - Eye (3.1): the plant of [`EyePlant`] with noise `(C + u) dB` on the drive.
//! - Target (3.3): `dZ = η dt + n dV`.
//! - Observation (3.4)-(3.5): `dY = (θ − Z) g dt + dW` with acuity
//!   `g = exp(−[(β(θ − Z))^ρ / ρ + γ (θ̇ − Ż)² / 2])`, ρ even.
//! - Belief (3.9)-(3.14), the extended Kalman-Bucy filter: `dẐ = η dt + K dI`,
//!   `K = σ_Z ∂f/∂Ẑ`, `dσ_Z = (n² − K²/σ_Z ·σ_Z)…`; written as `dσ_Z = (n² − σ_Z² h²) dt` with
//!   `h = ∂f/∂Ẑ`. The derivative of `f = (θ − Ẑ) g` is `h = −g (1 − (β(θ − Ẑ))^ρ)`; the seed's
//!   (3.14) prints `g (1 − β(θ − Ẑ)^ρ)`, which drops the power of β (the sign does not matter,
//!   `h` enters squared). Over one step the Riccati part is integrated exactly,
//!   `σ ← σ / (1 + σ h² dt) + n² dt`, which keeps σ_Z positive.
//! - Cost (3.8): `Q u²` throughout; `(θ − Ẑ)² + σ_Z` during the fixation `[T, T + F]`.
//! - Optionally a limit on the drive, `|u| ≤ L` ([`InfomaxParams::drive_limit`]): the
//!   saturation of the saccadic burst neurons, which the seed's model does not have. With
//!   Robinson's plant a constant drive `L` moves the eye at about `(L − θ)/(τ1 + τ2)`, so the
//!   limit caps the peak velocity (the main sequence's saturation near 500 °/s wants
//!   `L ≈ 130°`) and a saturated saccade slows as it goes: its velocity peaks early, the
//!   left skew of large human saccades. Without it every optimal controller here spends its
//!   largest drive late in the segment (the plant's slow pole undoes early drive), and the
//!   acceleration share grows with amplitude.
//!
//! The planner sees the innovation `K dI` as noise on Ẑ and the drive noise as noise on θ̇ (the
//! iLQG noise terms); the noise-free rollout of the policy is the predicted movement.

use super::OculomotorError;
use nalgebra::{DMatrix, DVector};

use super::plant::EyePlant;
use crate::ilqg::{solve, CostDerivatives, IlqgError, NoiseTerm, Problem, Settings, Solution};

/// The parameters of the infomax eye.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InfomaxParams {
    /// The plant.
    pub plant: EyePlant,
    /// Eccentricity fall-off shape ρ (even).
    pub rho: u32,
    /// Eccentricity fall-off rate β (1/deg).
    pub beta: f64,
    /// Retinal-slip fall-off γ ((deg/s)⁻²).
    pub gamma: f64,
    /// Control cost Q (per deg² of drive, per s).
    pub q: f64,
    /// Additive drive noise C (deg).
    pub c_noise: f64,
    /// Scale of the signal-dependent drive noise (the `U dB` of (3.1)).
    pub motor_noise: f64,
    /// Target diffusion n (deg/√s).
    pub target_noise: f64,
    /// Signal-to-noise scale of the observation at the fovea: `dY = snr (θ − Z) g dt + dW`
    /// (the seed's (3.4) has `snr = 1` with the time unit left open; here time is in seconds).
    pub snr: f64,
    /// Largest drive magnitude `|u|` (deg of static eye position), the burst neurons'
    /// saturation (Van Gisbergen, Robinson & Gielen 1981); none in the seed's model.
    pub drive_limit: Option<f64>,
}

impl Default for InfomaxParams {
    fn default() -> Self {
        Self {
            plant: EyePlant::default(),
            rho: 2,
            beta: 0.1,
            gamma: 1e-5,
            q: 1e-4,
            c_noise: 0.0,
            motor_noise: 0.05,
            target_noise: 0.0,
            snr: 10.0,
            drive_limit: None,
        }
    }
}

impl InfomaxParams {
    /// The parameters of the pursuit runs (Figure 3.5): a fovea (β = 0.3/°) and a slip
    /// tolerance (γ = 0.002 (°/s)⁻²) narrow enough that looking away costs information, and a
    /// target that diffuses (n = 3 °/√s), so the uncertainty comes back when the eye lags.
    pub fn pursuit() -> Self {
        Self {
            beta: 0.3,
            gamma: 0.002,
            target_noise: 3.0,
            ..Self::default()
        }
    }

    /// Reads parameters (TOML, the fields of this struct) from `path` and checks them; errors
    /// name the file.
    pub fn load(path: &std::path::Path) -> Result<Self, OculomotorError> {
        let text = crate::io::read_text(path)
            .map_err(|e| OculomotorError::File(format!("reading {}: {e}", path.display())))?;
        let params: Self = toml::from_str(&text).map_err(|e| {
            OculomotorError::File(format!("{}: infomax parameters: {e}", path.display()))
        })?;
        params
            .validate()
            .map_err(|e| OculomotorError::File(format!("{}: {e}", path.display())))?;
        Ok(params)
    }

    /// Checks the values; the error names the parameter.
    pub fn validate(&self) -> Result<(), OculomotorError> {
        if self.rho == 0 || !self.rho.is_multiple_of(2) {
            return Err(OculomotorError::from(format!(
                "rho must be a positive even number, got {}",
                self.rho
            )));
        }
        for (name, v) in [
            ("beta", self.beta),
            ("gamma", self.gamma),
            ("q", self.q),
            ("c_noise", self.c_noise),
            ("motor_noise", self.motor_noise),
            ("target_noise", self.target_noise),
            ("snr", self.snr),
            ("plant.tau1", self.plant.tau1),
            ("plant.tau2", self.plant.tau2),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(OculomotorError::from(format!(
                    "{name} must be finite and non-negative, got {v}"
                )));
            }
        }
        if self.q <= 0.0 || self.plant.tau1 <= 0.0 || self.plant.tau2 <= 0.0 {
            return Err(OculomotorError::from(
                "q, plant.tau1 and plant.tau2 must be positive".to_string(),
            ));
        }
        if let Some(limit) = self.drive_limit {
            if !(limit.is_finite() && limit > 0.0) {
                return Err(OculomotorError::from(format!(
                    "drive_limit must be finite and positive, got {limit}"
                )));
            }
        }
        Ok(())
    }

    /// The acuity `g` (3.5) at eccentricity `e = θ − Z` (deg) and slip `v = θ̇ − Ż` (deg/s).
    pub fn acuity(&self, e: f64, v: f64) -> f64 {
        (-((self.beta * e).powi(self.rho as i32) / self.rho as f64 + 0.5 * self.gamma * v * v))
            .exp()
    }

    /// `(∂h/∂e, ∂h/∂v)` of [`InfomaxParams::observation_slope`]:
    /// `∂h/∂e = snr g β^ρ e^{ρ−1} (1 + ρ − (βe)^ρ)`, `∂h/∂v = −h γ v`.
    pub fn observation_slope_derivatives(&self, e: f64, v: f64) -> (f64, f64) {
        let rho = self.rho as i32;
        let g = self.acuity(e, v);
        let be = (self.beta * e).powi(rho);
        let de =
            self.snr * g * self.beta.powi(rho) * e.powi(rho - 1) * (1.0 + self.rho as f64 - be);
        let h = self.observation_slope(e, v);
        (de, -h * self.gamma * v)
    }

    /// `h = ∂f/∂Ẑ` of `f = snr (θ − Ẑ) g`.
    pub fn observation_slope(&self, e: f64, v: f64) -> f64 {
        -self.snr * self.acuity(e, v) * (1.0 - (self.beta * e).powi(self.rho as i32))
    }
}

/// What the task rewards after the first segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskObjective {
    /// (3.8): the eye on the target estimate, `(θ − Ẑ)² + σ_Z`.
    #[default]
    Saccade,
    /// (3.15): only the target's uncertainty, `σ_Z` (smooth pursuit as information seeking).
    Pursuit,
}

/// A task (3.8), (3.15): a target at `amplitude` deg moving at `velocity` deg/s, believed at
/// first with variance `initial_variance`; the first segment lasts `duration` s, the second
/// (fixation, or tracking) `fixation` s.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SaccadeTask {
    /// Target eccentricity at onset (deg).
    pub amplitude: f64,
    /// Target velocity η (deg/s).
    pub velocity: f64,
    /// σ_Z at onset (deg²).
    pub initial_variance: f64,
    /// Saccade segment T (s).
    pub duration: f64,
    /// Fixation segment F (s).
    pub fixation: f64,
    /// Step (s).
    pub dt: f64,
    /// What the second segment rewards.
    pub objective: TaskObjective,
}

impl Default for SaccadeTask {
    fn default() -> Self {
        Self {
            amplitude: 10.0,
            velocity: 0.0,
            initial_variance: 1.0,
            duration: 0.05,
            fixation: 0.05,
            dt: 1e-3,
            objective: TaskObjective::Saccade,
        }
    }
}

impl SaccadeTask {
    /// Smooth pursuit (3.15) for 400 ms of a target starting `offset` deg away and moving at
    /// `velocity` deg/s, its position believed at first with a variance of 0.5 deg².
    pub fn pursuit(offset: f64, velocity: f64) -> Self {
        Self {
            amplitude: offset,
            velocity,
            initial_variance: 0.5,
            duration: 0.001,
            fixation: 0.4,
            objective: TaskObjective::Pursuit,
            ..Self::default()
        }
    }
}

/// The belief-space problem of one task.
pub struct InfomaxSaccade {
    params: InfomaxParams,
    task: SaccadeTask,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    steps: usize,
    saccade_steps: usize,
}

impl InfomaxSaccade {
    /// The problem of `task` under `params`.
    pub fn new(params: InfomaxParams, task: SaccadeTask) -> Result<Self, OculomotorError> {
        params.validate()?;
        if !(task.dt > 0.0 && task.duration > 0.0 && task.fixation > 0.0) {
            return Err(OculomotorError::from(
                "dt, duration and fixation must be positive".to_string(),
            ));
        }
        if !(task.initial_variance.is_finite() && task.initial_variance > 0.0) {
            return Err(OculomotorError::from(format!(
                "initial_variance must be positive, got {}",
                task.initial_variance
            )));
        }
        let (a, b) = params.plant.discrete(task.dt);
        let saccade_steps = (task.duration / task.dt).round() as usize;
        let steps = saccade_steps + (task.fixation / task.dt).round() as usize;
        Ok(Self {
            params,
            task,
            a,
            b,
            steps,
            saccade_steps,
        })
    }

    /// The belief at onset: eye at 0 and still, target believed at the amplitude.
    pub fn initial_state(&self) -> DVector<f64> {
        DVector::from_vec(vec![
            0.0,
            0.0,
            self.task.amplitude,
            self.task.initial_variance,
        ])
    }

    fn slope(&self, x: &DVector<f64>) -> f64 {
        self.params
            .observation_slope(x[0] - x[2], x[1] - self.task.velocity)
    }

    /// Solves the task from rest with iLQG.
    pub fn solve(&self, settings: &Settings) -> Result<Solution, IlqgError> {
        // warm start: the drive that would hold the eye on the target's path
        let u0 = (0..self.steps)
            .map(|t| {
                let z = self.task.amplitude + self.task.velocity * t as f64 * self.task.dt;
                // steady drive of the plant for a ramp: θ + (τ1 + τ2) θ̇
                let lead = (self.params.plant.tau1 + self.params.plant.tau2) * self.task.velocity;
                DVector::from_element(1, z + lead)
            })
            .collect::<Vec<_>>();
        solve(self, &self.initial_state(), &u0, settings)
    }

    fn state_cost(&self, x: &DVector<f64>) -> f64 {
        match self.task.objective {
            TaskObjective::Saccade => (x[0] - x[2]).powi(2) + x[3],
            TaskObjective::Pursuit => x[3],
        }
    }

    /// Gradient and Hessian of [`InfomaxSaccade::state_cost`].
    fn state_cost_derivatives(&self, x: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
        let mut g = DVector::zeros(4);
        let mut hess = DMatrix::zeros(4, 4);
        g[3] = 1.0;
        if self.task.objective == TaskObjective::Saccade {
            let e = x[0] - x[2];
            g[0] = 2.0 * e;
            g[2] = -2.0 * e;
            hess[(0, 0)] = 2.0;
            hess[(2, 2)] = 2.0;
            hess[(0, 2)] = -2.0;
            hess[(2, 0)] = -2.0;
        }
        (g, hess)
    }

    /// Step index where the fixation starts.
    pub fn saccade_steps(&self) -> usize {
        self.saccade_steps
    }

    /// The parameters.
    pub fn params(&self) -> &InfomaxParams {
        &self.params
    }
}

impl Problem for InfomaxSaccade {
    fn state_dim(&self) -> usize {
        4
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn horizon(&self) -> usize {
        self.steps
    }
    fn dynamics(&self, _t: usize, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        let dt = self.task.dt;
        let eye = &self.a * x.rows(0, 2) + &self.b * u;
        let h = self.slope(x);
        let sigma = x[3];
        let n2 = self.params.target_noise.powi(2);
        let next_sigma = sigma / (1.0 + sigma * h * h * dt) + n2 * dt;
        DVector::from_vec(vec![
            eye[0],
            eye[1],
            x[2] + self.task.velocity * dt,
            next_sigma,
        ])
    }
    fn dynamics_jacobians(
        &self,
        _t: usize,
        x: &DVector<f64>,
        _u: &DVector<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let dt = self.task.dt;
        let mut fx = DMatrix::zeros(4, 4);
        fx.view_mut((0, 0), (2, 2)).copy_from(&self.a);
        fx[(2, 2)] = 1.0;
        let (e, v) = (x[0] - x[2], x[1] - self.task.velocity);
        let h = self.params.observation_slope(e, v);
        let (he, hv) = self.params.observation_slope_derivatives(e, v);
        let sigma = x[3];
        let d = 1.0 + sigma * h * h * dt;
        // σ' = σ / (1 + σ h² dt) + n² dt
        fx[(3, 3)] = 1.0 / (d * d);
        let dh = -2.0 * sigma * sigma * h * dt / (d * d);
        fx[(3, 0)] = dh * he;
        fx[(3, 1)] = dh * hv;
        fx[(3, 2)] = -dh * he;
        let mut fu = DMatrix::zeros(4, 1);
        fu.view_mut((0, 0), (2, 1)).copy_from(&self.b);
        (fx, fu)
    }
    fn cost_derivatives(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> CostDerivatives {
        let dt = self.task.dt;
        let (mut lx, mut lxx) = (DVector::zeros(4), DMatrix::zeros(4, 4));
        if t >= self.saccade_steps {
            let (gx, gxx) = self.state_cost_derivatives(x);
            lx = gx * dt;
            lxx = gxx * dt;
        }
        CostDerivatives {
            lx,
            lu: DVector::from_element(1, 2.0 * self.params.q * u[0] * dt),
            lxx,
            luu: DMatrix::from_element(1, 1, 2.0 * self.params.q * dt),
            lux: DMatrix::zeros(1, 4),
        }
    }
    fn final_cost_derivatives(&self, x: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
        let (gx, gxx) = self.state_cost_derivatives(x);
        (gx * self.task.dt, gxx * self.task.dt)
    }
    fn cost(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> f64 {
        let dt = self.task.dt;
        let effort = self.params.q * u[0] * u[0] * dt;
        if t >= self.saccade_steps {
            effort + self.state_cost(x) * dt
        } else {
            effort
        }
    }
    fn final_cost(&self, x: &DVector<f64>) -> f64 {
        self.state_cost(x) * self.task.dt
    }
    fn control_limits(&self) -> Option<(DVector<f64>, DVector<f64>)> {
        self.params
            .drive_limit
            .map(|l| (DVector::from_element(1, -l), DVector::from_element(1, l)))
    }
    fn noise(&self, _t: usize, x: &DVector<f64>, u: &DVector<f64>) -> Vec<NoiseTerm> {
        let sq = self.task.dt.sqrt();
        // drive noise (C + k u) dB entering like the drive
        let k = self.params.motor_noise;
        let b_col = self.b.column(0).into_owned() / self.task.dt * sq;
        let mut drive_c = DVector::zeros(4);
        let mut drive_cu = DMatrix::zeros(4, 1);
        for i in 0..2 {
            drive_c[i] = b_col[i] * (self.params.c_noise + k * u[0]);
            drive_cu[(i, 0)] = b_col[i] * k;
        }
        // the innovation K dI moves the estimate: K = σ_Z h
        let mut innovation = DVector::zeros(4);
        innovation[2] = x[3] * self.slope(x) * sq;
        vec![
            NoiseTerm {
                c: drive_c,
                cx: DMatrix::zeros(4, 4),
                cu: drive_cu,
            },
            NoiseTerm {
                c: innovation,
                cx: DMatrix::zeros(4, 4),
                cu: DMatrix::zeros(4, 1),
            },
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stall_rule_stops_a_crawling_solve_near_its_end_cost() {
        // parameters where the expansion predicts the cost poorly: each step gains a little
        let params = InfomaxParams {
            rho: 4,
            beta: 1.5643,
            gamma: 5.755e-5,
            q: 7.788e-5,
            motor_noise: 0.0824,
            snr: 16.487,
            ..InfomaxParams::default()
        };
        let task = SaccadeTask {
            amplitude: 40.0,
            duration: 0.109,
            ..SaccadeTask::default()
        };
        let problem = InfomaxSaccade::new(params, task).unwrap();
        let full = problem.solve(&Settings::default()).unwrap();
        let stalled = problem
            .solve(&Settings {
                stall_window: 5,
                ..Settings::default()
            })
            .unwrap();
        assert_eq!(stalled.status, crate::ilqg::Status::Stalled);
        assert!(stalled.history.len() < full.history.len() / 3);
        assert!(stalled.cost >= full.cost && stalled.cost < full.cost * 1.01);
    }

    #[test]
    fn a_drive_limit_caps_the_drive_and_skews_the_large_saccades() {
        let shape = |limit: Option<f64>, amplitude: f64| {
            let params = InfomaxParams {
                drive_limit: limit,
                q: 1e-5,
                ..InfomaxParams::default()
            };
            let task = SaccadeTask {
                amplitude,
                duration: crate::oculomotor::fit::published_duration(amplitude),
                ..SaccadeTask::default()
            };
            let s = InfomaxSaccade::new(params, task)
                .unwrap()
                .solve(&Settings::default())
                .unwrap();
            let drive = s.controls.iter().map(|u| u[0].abs()).fold(0.0, f64::max);
            let velocity: Vec<f64> = s.states.iter().map(|x| x[1]).collect();
            let shape = crate::oculomotor::ProfileShape::of(&velocity).unwrap();
            (drive, shape.peak, shape.acceleration_share())
        };
        let (free_drive, free_peak, free_share) = shape(None, 50.0);
        let (drive, peak, share) = shape(Some(130.0), 50.0);
        assert!(
            free_drive > 140.0 && drive <= 130.0 + 1e-9,
            "{free_drive} {drive}"
        );
        // a saturated drive: slower at the peak, and the peak comes early
        assert!(
            peak < free_peak && share < free_share - 0.05,
            "{peak} {free_peak} {share} {free_share}"
        );
        // the share falls with amplitude once the drive saturates
        let (_, _, share_20) = shape(Some(130.0), 20.0);
        assert!(share < share_20 - 0.1, "{share} vs {share_20} at 20°");
        // a small saccade stays under the limit: it is the free one, to the solver's tolerance
        let (limited, free) = (shape(Some(130.0), 5.0), shape(None, 5.0));
        assert!(
            limited.0 < 130.0 && (limited.1 - free.1).abs() < 1e-2 * free.1,
            "{limited:?} {free:?}"
        );
        assert!((limited.2 - free.2).abs() < 0.02, "{limited:?} {free:?}");
        for bad in [0.0, -5.0, f64::NAN, f64::INFINITY] {
            let p = InfomaxParams {
                drive_limit: Some(bad),
                ..InfomaxParams::default()
            };
            assert!(
                p.validate()
                    .unwrap_err()
                    .to_string()
                    .contains("drive_limit"),
                "{bad}"
            );
        }
    }

    #[test]
    fn acuity_and_slope() {
        let p = InfomaxParams {
            rho: 4,
            beta: 0.2,
            gamma: 0.01,
            ..InfomaxParams::default()
        };
        assert!((p.acuity(0.0, 0.0) - 1.0).abs() < 1e-12);
        // (βe)^ρ / ρ = (0.2·5)^4 / 4 = 0.25; γ v²/2 = 0.01·100/2 = 0.5
        assert!((p.acuity(5.0, 10.0) - (-0.75f64).exp()).abs() < 1e-12);
        assert!(
            p.acuity(-5.0, 0.0) == p.acuity(5.0, 0.0),
            "ρ even: symmetric"
        );
        // h against a finite difference of f = (θ − Ẑ) g in Ẑ
        let (theta, z, v) = (2.0, 4.5, 3.0);
        let f = |z: f64| p.snr * (theta - z) * p.acuity(theta - z, v);
        let numeric = (f(z + 1e-6) - f(z - 1e-6)) / 2e-6;
        assert!((p.observation_slope(theta - z, v) - numeric).abs() < 1e-6);
    }

    #[test]
    fn the_planned_saccade_reaches_the_target_and_learns_where_it_is() {
        let task = SaccadeTask::default();
        let problem = InfomaxSaccade::new(InfomaxParams::default(), task.clone()).unwrap();
        let s = problem.solve(&Settings::default()).unwrap();
        let end = s.states.last().unwrap();
        assert!(
            (end[0] - task.amplitude).abs() < 0.5,
            "eye ends at {}",
            end[0]
        );
        assert!(end[3] < 0.5 * task.initial_variance, "σ_Z {}", end[3]);
        let peak = s.states.iter().map(|x| x[1]).fold(0.0, f64::max);
        assert!(peak > 50.0, "peak velocity {peak} deg/s");
        // a target farther out is reached faster at the peak
        let far = InfomaxSaccade::new(
            InfomaxParams::default(),
            SaccadeTask {
                amplitude: 20.0,
                ..task
            },
        )
        .unwrap()
        .solve(&Settings::default())
        .unwrap();
        let far_peak = far.states.iter().map(|x| x[1]).fold(0.0, f64::max);
        assert!(far_peak > peak, "{far_peak} vs {peak}");
    }

    /// Smooth pursuit (3.15) of a target moving at `velocity` from `offset`: the eye's peak
    /// velocity and its mean velocity over the last 100 ms.
    fn pursuit(offset: f64, velocity: f64) -> (f64, f64) {
        let s = InfomaxSaccade::new(
            InfomaxParams::pursuit(),
            SaccadeTask::pursuit(offset, velocity),
        )
        .unwrap()
        .solve(&Settings::default())
        .unwrap();
        let v: Vec<f64> = s.states.iter().map(|x| x[1]).collect();
        let peak = v.iter().copied().fold(0.0, f64::max);
        let tail = &v[v.len() - 100..];
        (peak, tail.iter().sum::<f64>() / tail.len() as f64)
    }

    #[test]
    fn pursuit_tracks_and_catches_up_with_a_saccade_only_from_an_offset() {
        let (peak, tracking) = pursuit(0.0, 20.0);
        assert!(
            (tracking - 20.0).abs() < 4.0,
            "tracking at {tracking} deg/s"
        );
        assert!(
            peak < 1.6 * 20.0,
            "no catch-up saccade from zero offset: peak {peak}"
        );
        let (peak, tracking) = pursuit(5.0, 10.0);
        assert!(
            (tracking - 10.0).abs() < 3.0,
            "tracking at {tracking} deg/s"
        );
        assert!(peak > 5.0 * 10.0, "a catch-up saccade from 5°: peak {peak}");
    }

    #[test]
    fn analytic_derivatives_match_finite_differences() {
        use crate::ilqg::{finite_cost_derivatives, finite_jacobian};
        for (objective, rho) in [(TaskObjective::Saccade, 2), (TaskObjective::Pursuit, 4)] {
            let params = InfomaxParams {
                rho,
                gamma: 0.002,
                target_noise: 1.0,
                ..InfomaxParams::default()
            };
            let task = SaccadeTask {
                velocity: 7.0,
                objective,
                ..SaccadeTask::default()
            };
            let p = InfomaxSaccade::new(params, task).unwrap();
            for (x, u) in [
                (vec![1.0, 30.0, 4.0, 0.6], 3.0),
                (vec![-2.0, -5.0, 1.5, 0.2], -1.0),
                (vec![9.0, 200.0, 10.0, 1.3], 12.0),
            ] {
                let (x, u) = (DVector::from_vec(x), DVector::from_element(1, u));
                let (fx, fu) = p.dynamics_jacobians(0, &x, &u);
                let nfx = finite_jacobian(|x| p.dynamics(0, x, &u), &x);
                let nfu = finite_jacobian(|u| p.dynamics(0, &x, u), &u);
                assert!(
                    (&fx - &nfx).amax() < 1e-6 * nfx.amax().max(1.0),
                    "{fx} {nfx}"
                );
                assert!((&fu - &nfu).amax() < 1e-8, "{fu} {nfu}");
                let t = p.saccade_steps() + 1;
                let d = p.cost_derivatives(t, &x, &u);
                let n = finite_cost_derivatives(|x, u| p.cost(t, x, u), &x, &u);
                assert!((&d.lx - &n.lx).amax() < 1e-7 && (&d.lu - &n.lu).amax() < 1e-8);
                assert!((&d.lxx - &n.lxx).amax() < 1e-4 && (&d.luu - &n.luu).amax() < 1e-6);
            }
        }
    }

    #[test]
    fn invalid_parameters_are_named() {
        let e = InfomaxParams {
            rho: 3,
            ..InfomaxParams::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("rho") && e.contains("even"), "{e}");
        let e = InfomaxParams {
            motor_noise: -1.0,
            ..InfomaxParams::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("motor_noise"), "{e}");
    }
}
