//! The infomax saccade problem of seed 3.2 (equations 3.1-3.14, cost 3.8) on burn tensors:
//! a batched iLQG solver over trials (all amplitudes in one solve), and gradients of the fitted
//! velocity error with respect to the model's parameters, for fitting them by gradient descent
//! ([`fit`], `perceive-train oculomotor-fit`) beside the core's pattern search.
//!
//! The problem is `perceive::oculomotor::InfomaxSaccade` (belief `s = [θ, θ̇, Ẑ, σ_Z]`, drive
//! noise `(C + k u) dB`, the exact one-step Riccati update `σ ← σ / (1 + σ h² dt) + n² dt`),
//! written as tensor operations in f64 over a batch of trials. Trials of different durations
//! share one horizon, the longest: after its own end `N_b` a trial's state is held, it has no
//! cost and its control does not enter the dynamics (the backward pass passes its value
//! function through unchanged), and the state cost at `N_b` is its final cost. The solver is the
//! core's `perceive::ilqg::solve` step for step, per trial: the same backward pass (noise terms
//! of the drive, Levenberg-Marquardt μ on the next value Hessian), the same line search, μ
//! schedule, tolerance and stall rule, each trial converging on its own; the core stays the
//! reference and the tests check both give the same trajectories.
//!
//! **Gradients, by unrolling** ([`Differentiation::Unrolled`], the default). The solve runs
//! without autodiff and records, per iteration and trial, the regularisation μ of the backward
//! pass it used and the step size α it accepted (0 where it kept its trajectory). The solve is
//! then replayed on the autodiff graph from its starting controls: each iteration's expansion,
//! backward pass and forward rollout as functions of the parameters, with μ and α held (the
//! line search's choices are piecewise constant in the parameters). The gradient is the exact
//! derivative of the solver's output, the error that the pattern search minimises; the tests
//! check it against central finite differences of the core's solves. Its cost grows with the
//! iterations replayed (about 1.3 s for the six main-sequence trials on one core).
//!
//! [`Differentiation::OneStep`] differentiates through one more iteration from the detached
//! solution instead (one-step differentiation, Bolte, Pauwels & Vaiter 2023): at a fixed point
//! `u* = Φ(u*, θ)`, `∂Φ/∂θ` is the implicit derivative when `∂Φ/∂u = 0`, as for a Newton step.
//! It is four times cheaper but only approximate here: the solves stop on the stall rule, far
//! from the quadratic convergence that would make `∂Φ/∂u` vanish, and at the default
//! parameters its ∂/∂ln β has the wrong sign. The value is the solution's either way.

use std::path::Path;
use std::time::Instant;

use crate::error::{Context, Result};
use burn::module::{Module, Param, ParamId};
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{DType, Device, Int, Tensor, TensorData};
use perceive::ilqg::{Settings, Status};
use perceive::oculomotor::fit::{
    fit as pattern_fit, onset, published_duration, summed_error, with_logs, FitParameter,
    FitSettings,
};
use perceive::oculomotor::recordings::Trial;
use perceive::oculomotor::InfomaxParams;
use serde::Serialize;

/// An f64 tensor from host values.
fn tensor<const D: usize>(values: Vec<f64>, shape: [usize; D], device: &Device) -> Tensor<D> {
    Tensor::from_data(TensorData::new(values, shape), (device, DType::F64))
}

/// A tensor's values on the host.
fn host<const D: usize>(t: Tensor<D>) -> Vec<f64> {
    t.into_data()
        .convert::<f64>()
        .try_into_vec::<f64>()
        .unwrap_or_default()
}

/// `t^n` by repeated multiplication (defined for negative `t`, with gradients).
fn power(t: Tensor<2>, n: u32) -> Tensor<2> {
    let mut out = t.clone();
    for _ in 1..n {
        out = out * t.clone();
    }
    out
}

/// The model's parameters as `[1, 1]` tensors (on the autodiff graph where fitted), ρ and the
/// plant as numbers.
#[derive(Clone)]
pub struct EyeTensors {
    rho: u32,
    beta: Tensor<2>,
    gamma: Tensor<2>,
    q: Tensor<2>,
    snr: Tensor<2>,
    motor_noise: Tensor<2>,
    c_noise: Tensor<2>,
    target_noise: f64,
    tau1: f64,
    tau2: f64,
}

impl EyeTensors {
    /// Constants of `params` on `device`.
    pub fn constant(params: &InfomaxParams, device: &Device) -> Self {
        let c = |v: f64| tensor(vec![v], [1, 1], device);
        Self {
            rho: params.rho,
            beta: c(params.beta),
            gamma: c(params.gamma),
            q: c(params.q),
            snr: c(params.snr),
            motor_noise: c(params.motor_noise),
            c_noise: c(params.c_noise),
            target_noise: params.target_noise,
            tau1: params.plant.tau1,
            tau2: params.plant.tau2,
        }
    }

    /// `params` with the fitted ones replaced by `exp(log_values[i])` (tracked).
    fn with_logs(
        params: &InfomaxParams,
        fitted: &[FitParameter],
        log_values: Tensor<1>,
        device: &Device,
    ) -> Self {
        let mut out = Self::constant(params, device);
        for (i, p) in fitted.iter().enumerate() {
            let v = log_values.clone().narrow(0, i, 1).exp().reshape([1, 1]);
            match p {
                FitParameter::Beta => out.beta = v,
                FitParameter::Gamma => out.gamma = v,
                FitParameter::Q => out.q = v,
                FitParameter::Snr => out.snr = v,
                FitParameter::MotorNoise => out.motor_noise = v,
                FitParameter::CNoise => out.c_noise = v,
                // refused by `batched_params` before any solve
                FitParameter::DriveLimit => {}
            }
        }
        out
    }
}

/// The trials of one batched solve: their targets and segments.
#[derive(Debug, Clone)]
pub struct Batch {
    /// Target eccentricities (deg, positive).
    pub amplitudes: Vec<f64>,
    /// Each trial's saccade segment in steps (`T / dt`).
    pub saccade_steps: Vec<usize>,
    /// Each trial's horizon `N_b` (saccade and fixation).
    pub steps: Vec<usize>,
    /// Step (s).
    pub dt: f64,
    /// σ_Z at onset (deg²).
    pub initial_variance: f64,
}

impl Batch {
    /// Saccades to `amplitudes` with segments `durations` (s) and a fixation of `fixation` s,
    /// stepped every millisecond (as `SaccadeTask`).
    pub fn new(
        amplitudes: &[f64],
        durations: &[f64],
        fixation: f64,
        initial_variance: f64,
    ) -> Result<Self> {
        let dt = 1e-3;
        if amplitudes.is_empty() || amplitudes.len() != durations.len() {
            return Err(crate::error::TrainError::Invalid(format!(
                "a batch needs one duration per amplitude, got {} amplitudes and {} durations",
                amplitudes.len(),
                durations.len()
            )));
        }
        for (a, d) in amplitudes.iter().zip(durations) {
            if !(a.is_finite() && *d > 0.0 && d.is_finite()) {
                return Err(crate::error::TrainError::Invalid(format!("amplitude {a} with segment {d} s: want a finite amplitude and a positive segment")));
            }
        }
        if !(fixation > 0.0 && initial_variance > 0.0) {
            return Err(crate::error::TrainError::Invalid(format!("fixation ({fixation} s) and initial variance ({initial_variance}) must be positive")));
        }
        let fixation_steps = (fixation / dt).round() as usize;
        let saccade_steps: Vec<usize> = durations
            .iter()
            .map(|d| (d / dt).round() as usize)
            .collect();
        Ok(Self {
            amplitudes: amplitudes.iter().map(|a| a.abs()).collect(),
            steps: saccade_steps.iter().map(|s| s + fixation_steps).collect(),
            saccade_steps,
            dt,
            initial_variance,
        })
    }

    /// The saccades of `trials`' amplitudes with the published segments and `settings`'
    /// fixation and initial variance, as the core's fit solves them.
    pub fn for_trials(trials: &[Trial], settings: &FitSettings) -> Result<Self> {
        let amplitudes: Vec<f64> = trials.iter().map(|t| t.amplitude()).collect();
        let durations: Vec<f64> = amplitudes.iter().map(|&a| published_duration(a)).collect();
        Self::new(
            &amplitudes,
            &durations,
            settings.fixation,
            settings.initial_variance,
        )
    }

    /// Trials in the batch.
    pub fn len(&self) -> usize {
        self.amplitudes.len()
    }

    /// Whether the batch is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.amplitudes.is_empty()
    }

    /// The shared horizon: the longest trial.
    pub fn horizon(&self) -> usize {
        self.steps.iter().copied().max().unwrap_or(0)
    }

    /// Per step `t ∈ 0..=N`: `[B, 1]` activity (1 while `t < N_b`) and state-cost weight
    /// (`dt` on `[T_b, N_b]`).
    fn masks(&self, device: &Device) -> Masks {
        let (n, b) = (self.horizon(), self.len());
        let active: Vec<Vec<f64>> = (0..=n)
            .map(|t| {
                self.steps
                    .iter()
                    .map(|&s| if t < s { 1.0 } else { 0.0 })
                    .collect()
            })
            .collect();
        let weight: Vec<Vec<f64>> = (0..=n)
            .map(|t| {
                self.saccade_steps
                    .iter()
                    .zip(&self.steps)
                    .map(|(&s, &e)| if t >= s && t <= e { self.dt } else { 0.0 })
                    .collect()
            })
            .collect();
        let stacked = |rows: &[Vec<f64>]| {
            tensor(
                rows.iter().flatten().copied().collect(),
                [rows.len() * b, 1],
                device,
            )
        };
        Masks {
            active: active
                .iter()
                .map(|r| tensor(r.clone(), [b, 1], device))
                .collect(),
            weight: weight
                .iter()
                .map(|r| tensor(r.clone(), [b, 1], device))
                .collect(),
            active_all: stacked(&active[..n]),
            weight_all: stacked(&weight[..n]),
        }
    }

    /// The initial belief `[B, 4]`: eye at 0 and still, target believed at the amplitude.
    fn initial_state(&self, device: &Device) -> Tensor<2> {
        let v = self
            .amplitudes
            .iter()
            .flat_map(|&a| [0.0, 0.0, a, self.initial_variance])
            .collect();
        tensor(v, [self.len(), 4], device)
    }

    /// The core's warm start: the drive that holds the eye on the target, 0 after the trial.
    fn initial_controls(&self) -> Vec<f64> {
        let (n, b) = (self.horizon(), self.len());
        let mut u = vec![0.0; n * b];
        for t in 0..n {
            for j in 0..b {
                if t < self.steps[j] {
                    u[t * b + j] = self.amplitudes[j];
                }
            }
        }
        u
    }
}

struct Masks {
    active: Vec<Tensor<2>>,
    weight: Vec<Tensor<2>>,
    /// `active` of steps `0..N` stacked `[N·B, 1]`.
    active_all: Tensor<2>,
    /// `weight` of steps `0..N` stacked.
    weight_all: Tensor<2>,
}

/// The linearisation and cost expansion at `M` rows of `(x, u)`.
struct Expansion {
    fx: Tensor<3>,
    fu: Tensor<3>,
    lx: Tensor<3>,
    lxx: Tensor<3>,
    lu: Tensor<3>,
    luu: Tensor<3>,
    /// The drive noise column `c` and its control slope `C^u` (`[M, 4, 1]`).
    noise_c: Tensor<3>,
    noise_cu: Tensor<3>,
}

impl Expansion {
    /// Splits a stacked expansion of `N·B` rows into `N` of `B`.
    fn split(self, n: usize) -> Vec<Expansion> {
        let parts = |t: Tensor<3>| t.chunk(n, 0).into_iter();
        let mut fx = parts(self.fx);
        let mut fu = parts(self.fu);
        let mut lx = parts(self.lx);
        let mut lxx = parts(self.lxx);
        let mut lu = parts(self.lu);
        let mut luu = parts(self.luu);
        let mut nc = parts(self.noise_c);
        let mut ncu = parts(self.noise_cu);
        (0..n)
            .filter_map(|_| {
                Some(Expansion {
                    fx: fx.next()?,
                    fu: fu.next()?,
                    lx: lx.next()?,
                    lxx: lxx.next()?,
                    lu: lu.next()?,
                    luu: luu.next()?,
                    noise_c: nc.next()?,
                    noise_cu: ncu.next()?,
                })
            })
            .collect()
    }
}

/// The belief dynamics, costs and derivatives of [`EyeTensors`] on rows of states `[M, 4]`
/// and controls `[M, 1]`, with per-row activity `a` and state-cost weight `w` (`[M, 1]`).
struct Model<'a> {
    eye: &'a EyeTensors,
    dt: f64,
    device: Device,
}

impl Model<'_> {
    fn column(x: &Tensor<2>, i: usize) -> Tensor<2> {
        x.clone().narrow(1, i, 1)
    }

    /// `[θ, θ̇, Ẑ, σ_Z]` as `[M, 1]` columns.
    fn columns(x: &Tensor<2>) -> [Tensor<2>; 4] {
        [0, 1, 2, 3].map(|i| Self::column(x, i))
    }

    /// `(h, ∂h/∂e, ∂h/∂v)` of the observation slope at eccentricity `e` and slip `v`
    /// (`InfomaxParams::observation_slope`, (3.5), (3.14)).
    fn slope(&self, e: Tensor<2>, v: Tensor<2>) -> (Tensor<2>, Tensor<2>, Tensor<2>) {
        let p = self.eye;
        let rho = p.rho;
        let be = e * p.beta.clone();
        let be_rho = power(be.clone(), rho);
        let g = (be_rho.clone().div_scalar(rho as f64)
            + v.clone() * v.clone() * p.gamma.clone().mul_scalar(0.5))
        .neg()
        .exp();
        let snr_g = g * p.snr.clone();
        let h = (be_rho.clone().neg().add_scalar(1.0) * snr_g.clone()).neg();
        let he =
            snr_g * p.beta.clone() * power(be, rho - 1) * be_rho.neg().add_scalar(1.0 + rho as f64);
        let hv = (h.clone() * v * p.gamma.clone()).neg();
        (h, he, hv)
    }

    /// `k = τ1 τ2` and the damping `(τ1 + τ2) / k`.
    fn plant(&self) -> (f64, f64) {
        let k = self.eye.tau1 * self.eye.tau2;
        (k, (self.eye.tau1 + self.eye.tau2) / k)
    }

    /// `f(x, u)`; held where inactive.
    fn dynamics(&self, x: &Tensor<2>, u: &Tensor<2>, a: &Tensor<2>) -> Tensor<2> {
        let dt = self.dt;
        let (k, damping) = self.plant();
        let [theta, vel, z, sigma] = Self::columns(x);
        let (h, _, _) = self.slope(theta.clone() - z.clone(), vel.clone());
        let next_theta = theta.clone() + vel.clone().mul_scalar(dt);
        let next_vel =
            vel.clone() + (u.clone() - theta).mul_scalar(dt / k) - vel.mul_scalar(dt * damping);
        let d = (sigma.clone() * h.clone() * h)
            .mul_scalar(dt)
            .add_scalar(1.0);
        let next_sigma = sigma / d + self.eye.target_noise.powi(2) * dt;
        let next = Tensor::cat(vec![next_theta, next_vel, z, next_sigma], 1);
        x.clone() + (next - x.clone()) * a.clone()
    }

    /// The state cost of (3.8), `(θ − Ẑ)² + σ_Z`, per row.
    fn state_cost(x: &Tensor<2>) -> Tensor<2> {
        let e = Self::column(x, 0) - Self::column(x, 2);
        e.clone() * e + Self::column(x, 3)
    }

    /// Running cost `a Q u² dt + w ((θ − Ẑ)² + σ_Z)` per row `[M, 1]`.
    fn cost(&self, x: &Tensor<2>, u: &Tensor<2>, a: &Tensor<2>, w: &Tensor<2>) -> Tensor<2> {
        u.clone() * u.clone() * self.eye.q.clone().mul_scalar(self.dt) * a.clone()
            + Self::state_cost(x) * w.clone()
    }

    fn constant3(&self, values: Vec<f64>, shape: [usize; 3]) -> Tensor<3> {
        tensor(values, shape, &self.device)
    }

    /// Jacobians, cost expansion and drive-noise terms. Inactive rows get `f_x = I`, `f_u = 0`,
    /// no cost and a unit control curvature, so their gains are zero.
    fn expand(&self, x: &Tensor<2>, u: &Tensor<2>, a: &Tensor<2>, w: &Tensor<2>) -> Expansion {
        let m = x.dims()[0];
        let dt = self.dt;
        let (k, damping) = self.plant();
        let [theta, vel, z, sigma] = Self::columns(x);
        let e = theta - z;
        let (h, he, hv) = self.slope(e.clone(), vel);
        let d = (sigma.clone() * h.clone() * h.clone())
            .mul_scalar(dt)
            .add_scalar(1.0);
        let d2 = d.clone() * d;
        let dh = (sigma.clone() * sigma * h).mul_scalar(-2.0 * dt) / d2.clone();
        let a3 = a.clone().reshape([m, 1, 1]);
        let w3 = w.clone().reshape([m, 1, 1]);
        #[rustfmt::skip]
        let linear = self.constant3(vec![
            0.0, dt, 0.0, 0.0,
            -dt / k, -dt * damping, 0.0, 0.0,
            0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, -1.0,
        ], [1, 4, 4]);
        let identity = self.constant3(
            (0..16)
                .map(|i| if i % 5 == 0 { 1.0 } else { 0.0 })
                .collect(),
            [1, 4, 4],
        );
        let sigma_row = Tensor::cat(
            vec![
                dh.clone() * he.clone(),
                dh.clone() * hv,
                (dh * he).neg(),
                d2.recip(),
            ],
            1,
        )
        .reshape([m, 1, 4]);
        let sigma_row = Tensor::cat(
            vec![
                Tensor::zeros([m, 3, 4], (&self.device, DType::F64)),
                sigma_row,
            ],
            1,
        );
        let fx = (linear + sigma_row) * a3.clone() + identity;
        let drive = self.constant3(vec![0.0, dt / k, 0.0, 0.0], [1, 4, 1]);
        let fu = drive * a3.clone();
        let zero = e.zeros_like();
        let one = zero.clone().add_scalar(1.0);
        let lx = Tensor::cat(
            vec![e.clone().mul_scalar(2.0), zero, e.mul_scalar(-2.0), one],
            1,
        )
        .reshape([m, 4, 1])
            * w3.clone();
        #[rustfmt::skip]
        let lxx = self.constant3(vec![
            2.0, 0.0, -2.0, 0.0,
            0.0, 0.0, 0.0, 0.0,
            -2.0, 0.0, 2.0, 0.0,
            0.0, 0.0, 0.0, 0.0,
        ], [1, 4, 4]) * w3;
        let q2dt = self.eye.q.clone().mul_scalar(2.0 * dt).reshape([1, 1, 1]);
        let lu = u.clone().reshape([m, 1, 1]) * q2dt.clone() * a3.clone();
        let luu = q2dt * a3.clone() - a3.clone() + 1.0;
        // drive noise (C + k u) dB entering like the drive, scaled by √dt (the core's noise())
        let column = self.constant3(vec![0.0, dt.sqrt() / k, 0.0, 0.0], [1, 4, 1]);
        let motor = self.eye.motor_noise.clone().reshape([1, 1, 1]);
        let amount = u.clone().reshape([m, 1, 1]) * motor.clone()
            + self.eye.c_noise.clone().reshape([1, 1, 1]);
        let noise_c = column.clone() * amount * a3.clone();
        let noise_cu = column * motor * a3;
        Expansion {
            fx,
            fu,
            lx,
            lxx,
            lu,
            luu,
            noise_c,
            noise_cu,
        }
    }
}

/// Gains of one backward pass: `k_t` `[B, 1, 1]`, `K_t` `[B, 1, 4]`, and per trial the expected
/// reduction terms `[Σ k'Q_u, Σ ½ k'Q_uu k]` and the smallest regularised `Q_uu`.
struct Gains {
    k: Vec<Tensor<3>>,
    kk: Vec<Tensor<3>>,
    dv: [Tensor<2>; 2],
    smallest_quu: Tensor<2>,
}

/// The backward pass (the core's `ilqg::backward` with one control), `mu` per trial `[B, 1]`.
fn backward(steps: &[Expansion], final_x: Tensor<3>, final_xx: Tensor<3>, mu: &Tensor<2>) -> Gains {
    let b = mu.dims()[0];
    let mu3 = mu.clone().reshape([b, 1, 1]);
    let (mut vx, mut vxx) = (final_x, final_xx);
    let n = steps.len();
    let (mut ks, mut kks) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let zero = mu.zeros_like();
    let (mut dv0, mut dv1) = (zero.clone(), zero.clone());
    let mut smallest = zero.add_scalar(f64::INFINITY);
    for e in steps.iter().rev() {
        let fx_t = e.fx.clone().swap_dims(1, 2);
        let fu_t = e.fu.clone().swap_dims(1, 2);
        let fx_v = fx_t.clone().matmul(vxx.clone());
        let fu_v = fu_t.clone().matmul(vxx.clone());
        let qx = e.lx.clone() + fx_t.matmul(vx.clone());
        let cu_t = e.noise_cu.clone().swap_dims(1, 2);
        let cu_v = cu_t.matmul(vxx.clone());
        let qu =
            e.lu.clone() + fu_t.clone().matmul(vx.clone()) + cu_v.clone().matmul(e.noise_c.clone());
        let qxx = e.lxx.clone() + fx_v.matmul(e.fx.clone());
        let quu =
            e.luu.clone() + fu_v.clone().matmul(e.fu.clone()) + cu_v.matmul(e.noise_cu.clone());
        let qux = fu_v.matmul(e.fx.clone());
        let quu_reg = quu.clone() + fu_t.clone().matmul(e.fu.clone()) * mu3.clone();
        let qux_reg = qux.clone() + fu_t.matmul(e.fx.clone()) * mu3.clone();
        smallest = smallest.min_pair(quu_reg.clone().reshape([b, 1]));
        let inverse = quu_reg.clamp_min(1e-300).recip();
        let k = (qu.clone() * inverse.clone()).neg();
        let kk = (qux_reg * inverse).neg();
        dv0 = dv0 + (k.clone() * qu.clone()).reshape([b, 1]);
        dv1 = dv1
            + (k.clone() * k.clone() * quu.clone())
                .reshape([b, 1])
                .mul_scalar(0.5);
        let kk_t = kk.clone().swap_dims(1, 2);
        let qux_t = qux.clone().swap_dims(1, 2);
        vx = qx
            + kk_t.clone() * (quu.clone() * k.clone())
            + kk_t.clone() * qu
            + qux_t.clone() * k.clone();
        let v = qxx
            + kk_t.clone().matmul(kk.clone()) * quu
            + kk_t.matmul(qux)
            + qux_t.matmul(kk.clone());
        vxx = (v.clone() + v.swap_dims(1, 2)).mul_scalar(0.5);
        ks.push(k);
        kks.push(kk);
    }
    ks.reverse();
    kks.reverse();
    Gains {
        k: ks,
        kk: kks,
        dv: [dv0, dv1],
        smallest_quu: smallest,
    }
}

/// A batched trajectory: states `x_0 … x_N` and controls `u_0 … u_{N−1}` (`[B, 4]`, `[B, 1]`)
/// with each trial's total cost `[B, 1]`.
#[derive(Clone)]
struct Trajectory {
    states: Vec<Tensor<2>>,
    controls: Vec<Tensor<2>>,
    cost: Tensor<2>,
}

/// The feedback policy of a forward pass, with a step size per trial `[B, 1]`.
struct Policy<'a> {
    nominal: &'a Trajectory,
    gains: &'a Gains,
    alpha: Tensor<2>,
}

fn rollout(
    model: &Model<'_>,
    masks: &Masks,
    x0: Tensor<2>,
    controls: &[Tensor<2>],
    policy: Option<&Policy<'_>>,
) -> Trajectory {
    let n = controls.len();
    let b = x0.dims()[0];
    let mut states = Vec::with_capacity(n + 1);
    let mut us = Vec::with_capacity(n);
    let mut x = x0;
    let mut cost = masks.active[0].zeros_like();
    for (t, nominal) in controls.iter().enumerate() {
        let mut u = nominal.clone();
        if let Some(p) = policy {
            let dx = (x.clone() - p.nominal.states[t].clone()).reshape([b, 4, 1]);
            let feedback = p.gains.kk[t].clone().matmul(dx).reshape([b, 1]);
            u = u + p.gains.k[t].clone().reshape([b, 1]) * p.alpha.clone() + feedback;
        }
        cost = cost + model.cost(&x, &u, &masks.active[t], &masks.weight[t]);
        let next = model.dynamics(&x, &u, &masks.active[t]);
        states.push(std::mem::replace(&mut x, next));
        us.push(u);
    }
    cost = cost + Model::state_cost(&x) * masks.weight[n].clone();
    states.push(x);
    Trajectory {
        states,
        controls: us,
        cost,
    }
}

/// The expansion of every step of `trajectory`, computed on all steps at once and split.
fn expand_all(model: &Model<'_>, masks: &Masks, trajectory: &Trajectory) -> Vec<Expansion> {
    let n = trajectory.controls.len();
    let xs = Tensor::cat(trajectory.states[..n].to_vec(), 0);
    let us = Tensor::cat(trajectory.controls.clone(), 0);
    model
        .expand(&xs, &us, &masks.active_all, &masks.weight_all)
        .split(n)
}

/// The final cost's gradient and Hessian `[B, 4, 1]`, `[B, 4, 4]` (weights of the last step).
fn final_expansion(model: &Model<'_>, x: &Tensor<2>, w: &Tensor<2>) -> (Tensor<3>, Tensor<3>) {
    let a = w.zeros_like();
    let u = w.zeros_like();
    let e = model.expand(x, &u, &a, w);
    (e.lx, e.lxx)
}

/// One trial's outcome of a batched solve.
#[derive(Debug, Clone, Serialize)]
pub struct TrialSolve {
    /// Its cost.
    pub cost: f64,
    /// Iterations it took.
    pub iterations: usize,
    /// Why it stopped.
    pub status: Status,
    /// Its final μ.
    pub mu: f64,
}

/// A batched solution on the host.
#[derive(Debug, Clone)]
pub struct BatchSolution {
    /// Per trial: `θ̇` at steps `0 ..= N_b` (deg/s).
    pub velocity: Vec<Vec<f64>>,
    /// Per trial: `θ` at steps `0 ..= N_b` (deg).
    pub position: Vec<Vec<f64>>,
    /// Per trial: the controls `u_0 … u_{N−1}` of the shared horizon.
    pub controls: Vec<Vec<f64>>,
    /// Per trial.
    pub trials: Vec<TrialSolve>,
}

/// Host values of a list of `[B, c]` step tensors as `[B][N·c]`.
fn per_trial(steps: &[Tensor<2>], column: usize) -> Vec<Vec<f64>> {
    let stacked = Tensor::stack::<3>(steps.to_vec(), 0); // [N, B, c]
    let [n, b, c] = stacked.dims();
    let v = host(stacked);
    (0..b)
        .map(|j| (0..n).map(|t| v[(t * b + j) * c + column]).collect())
        .collect()
}

/// The batched solver's state between calls: the solution and each trial's μ.
struct Solved {
    trajectory: Trajectory,
    mu: Vec<f64>,
    trials: Vec<TrialSolve>,
    /// The controls the solve started from, `[N·B]` (step-major).
    start: Vec<f64>,
    /// Per iteration, per trial: the μ of the backward pass whose gains were used and the step
    /// size accepted (0: the trajectory stayed), to replay the solve on the autodiff graph.
    iterations: Vec<(Vec<f64>, Vec<f64>)>,
}

/// Solves every trial of `batch` under `eye` on `device` (no autodiff), from `warm` controls
/// (per trial, the shared horizon) or the core's warm start.
fn solve_on(
    eye: &EyeTensors,
    batch: &Batch,
    settings: &Settings,
    warm: Option<&[Vec<f64>]>,
    device: &Device,
) -> Result<Solved> {
    let (n, b) = (batch.horizon(), batch.len());
    let model = Model {
        eye,
        dt: batch.dt,
        device: device.clone(),
    };
    let masks = batch.masks(device);
    let x0 = batch.initial_state(device);
    let u0 = match warm {
        Some(w) if w.len() == b && w.iter().all(|u| u.len() == n) => {
            (0..n * b).map(|i| w[i % b][i / b]).collect()
        }
        Some(_) => {
            return Err(crate::error::TrainError::Invalid(format!(
                "warm start: want {b} trials of {n} controls"
            )))
        }
        None => batch.initial_controls(),
    };
    let start = u0.clone();
    let u0 = tensor(u0, [n, b], device);
    let controls: Vec<Tensor<2>> = (0..n)
        .map(|t| u0.clone().narrow(0, t, 1).reshape([b, 1]))
        .collect();
    let mut current = rollout(&model, &masks, x0.clone(), &controls, None);
    let mut cost = host(current.cost.clone());
    if let Some(j) = cost.iter().position(|c| !c.is_finite()) {
        return Err(crate::error::TrainError::Invalid(format!(
            "the rollout of the {}° trial diverged before the first iteration",
            batch.amplitudes[j]
        )));
    }
    let mut mu = vec![settings.mu_initial; b];
    let mut done: Vec<Option<Status>> = vec![None; b];
    let mut history: Vec<Vec<f64>> = vec![Vec::new(); b];
    let mut iterations = Vec::new();
    for _ in 0..settings.max_iterations {
        if done.iter().all(Option::is_some) {
            break;
        }
        // the expansion of all steps at once, then per step
        let steps = expand_all(&model, &masks, &current);
        let (final_x, final_xx) = final_expansion(&model, &current.states[n], &masks.weight[n]);
        let gains = loop {
            let g = backward(
                &steps,
                final_x.clone(),
                final_xx.clone(),
                &tensor(mu.clone(), [b, 1], device),
            );
            let smallest = host(g.smallest_quu.clone());
            let bad: Vec<usize> = (0..b)
                .filter(|&j| {
                    done[j].is_none()
                        && smallest[j].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
                })
                .collect();
            if bad.is_empty() {
                break g;
            }
            for &j in &bad {
                if !settings.raise_mu(&mut mu[j]) {
                    return Err(crate::error::TrainError::Invalid(format!("the {}° trial's backward pass is ill-conditioned even with μ = {:e} (after {} iterations; cost {})",
                        batch.amplitudes[j], mu[j], history[j].len(), cost[j])));
                }
            }
        };
        let mu_used = mu.clone();
        let (dv0, dv1) = (host(gains.dv[0].clone()), host(gains.dv[1].clone()));
        // line search per trial: each tries the step sizes in order until one is accepted
        let mut accepted: Vec<Option<(f64, f64)>> = vec![None; b];
        let mut next = current.clone();
        let mut choice = vec![0.0; b];
        for &alpha in &settings.line_search {
            let pending: Vec<usize> = (0..b)
                .filter(|&j| done[j].is_none() && accepted[j].is_none())
                .collect();
            if pending.is_empty() {
                break;
            }
            let alphas: Vec<f64> = (0..b)
                .map(|j| if pending.contains(&j) { alpha } else { 0.0 })
                .collect();
            let policy = Policy {
                nominal: &current,
                gains: &gains,
                alpha: tensor(alphas, [b, 1], device),
            };
            let trial = rollout(&model, &masks, x0.clone(), &current.controls, Some(&policy));
            let trial_cost = host(trial.cost.clone());
            let mut take = vec![0.0; b];
            for &j in &pending {
                if !trial_cost[j].is_finite() {
                    continue;
                }
                let expected = Settings::expected_reduction(alpha, [dv0[j], dv1[j]]);
                let actual = cost[j] - trial_cost[j];
                if settings.accepts(expected, actual) {
                    accepted[j] = Some((actual, trial_cost[j]));
                    take[j] = 1.0;
                    choice[j] = alpha;
                }
            }
            if take.iter().any(|&t| t > 0.0) {
                let sel = tensor(take, [b, 1], device);
                let pick = |old: &Tensor<2>, new: &Tensor<2>| {
                    old.clone() + (new.clone() - old.clone()) * sel.clone()
                };
                let picked = |old: &[Tensor<2>], new: &[Tensor<2>]| -> Vec<Tensor<2>> {
                    old.iter().zip(new).map(|(o, n)| pick(o, n)).collect()
                };
                next = Trajectory {
                    states: picked(&next.states, &trial.states),
                    controls: picked(&next.controls, &trial.controls),
                    cost: pick(&next.cost, &trial.cost),
                };
            }
        }
        for j in 0..b {
            if done[j].is_some() {
                continue;
            }
            match accepted[j] {
                Some((actual, new_cost)) => {
                    let converged = settings.converged(actual, cost[j]);
                    cost[j] = new_cost;
                    history[j].push(new_cost);
                    settings.lower_mu(&mut mu[j]);
                    if converged {
                        done[j] = Some(Status::Converged);
                    }
                }
                None => {
                    history[j].push(cost[j]);
                    let expected_full = Settings::expected_reduction(1.0, [dv0[j], dv1[j]]);
                    if settings.stationary(expected_full, cost[j]) {
                        done[j] = Some(Status::Stationary);
                    } else if !settings.raise_mu(&mut mu[j]) {
                        done[j] = Some(Status::NoProgress);
                    }
                }
            }
            let hj = &history[j];
            if done[j].is_none() && settings.stalled(hj.len(), |k| hj[k]) {
                done[j] = Some(Status::Stalled);
            }
        }
        iterations.push((mu_used, choice));
        current = next;
    }
    let trials = (0..b)
        .map(|j| TrialSolve {
            cost: cost[j],
            iterations: history[j].len(),
            status: done[j].unwrap_or(Status::MaxIterations),
            mu: mu[j],
        })
        .collect();
    Ok(Solved {
        trajectory: current,
        mu,
        trials,
        start,
        iterations,
    })
}

fn to_host(batch: &Batch, solved: &Solved) -> BatchSolution {
    let cut = |rows: Vec<Vec<f64>>| {
        rows.into_iter()
            .zip(&batch.steps)
            .map(|(r, &s)| r[..=s].to_vec())
            .collect()
    };
    BatchSolution {
        velocity: cut(per_trial(&solved.trajectory.states, 1)),
        position: cut(per_trial(&solved.trajectory.states, 0)),
        controls: per_trial(&solved.trajectory.controls, 0),
        trials: solved.trials.clone(),
    }
}

/// Checks `params` for the batched solver, which has no control limits: a drive limit is
/// an error (the core's solver handles it).
fn batched_params(params: &InfomaxParams) -> Result<()> {
    params.validate().map_err(crate::error::TrainError::from)?;
    if let Some(limit) = params.drive_limit {
        return Err(crate::error::TrainError::Invalid(format!(
            "drive_limit = {limit}: the batched solver has no control limits; \
             fit a drive-limited eye with `perceive oculomotor fit`"
        )));
    }
    Ok(())
}

/// Solves every trial of `batch` under `params` in one batched iLQG solve on `device`.
pub fn solve(
    params: &InfomaxParams,
    batch: &Batch,
    settings: &Settings,
    device: &Device,
) -> Result<BatchSolution> {
    batched_params(params)?;
    let eye = EyeTensors::constant(params, device);
    let solved = solve_on(&eye, batch, settings, None, device)?;
    Ok(to_host(batch, &solved))
}

/// The velocity RSE of `perceive::oculomotor::fit::velocity_rse` as a tensor function of the
/// model's velocities: per trial, the interpolation at the measured times (onsets aligned, the
/// model's onset taken from `reference`, constant) as gathered indices and weights.
struct RseTarget {
    lower: Tensor<2, Int>,
    upper: Tensor<2, Int>,
    fraction: Tensor<2>,
    measured: Tensor<2>,
    mask: Tensor<2>,
}

impl RseTarget {
    /// `reference[j]`: trial `j`'s model velocity (`N_b + 1` samples) that fixes its onset;
    /// `horizon + 1` samples per row on the tensor side.
    fn new(
        trials: &[Trial],
        reference: &[Vec<f64>],
        dt: f64,
        horizon: usize,
        device: &Device,
    ) -> Self {
        let width = trials.iter().map(|t| t.time.len()).max().unwrap_or(0);
        let b = trials.len();
        let (mut lo, mut hi) = (vec![0i64; b * width], vec![0i64; b * width]);
        let (mut frac, mut meas, mut mask) = (
            vec![0.0; b * width],
            vec![0.0; b * width],
            vec![0.0; b * width],
        );
        for (j, (trial, model)) in trials.iter().zip(reference).enumerate() {
            let sign = if trial.amplitude() < 0.0 { -1.0 } else { 1.0 };
            let measured: Vec<f64> = trial.velocity.iter().map(|v| v * sign).collect();
            let (m0, r0) = (onset(model), onset(&measured));
            let last = model.len().saturating_sub(1).min(horizon) as i64;
            for (i, (&t, &v)) in trial.time[r0..].iter().zip(&measured[r0..]).enumerate() {
                let at = j * width + i;
                let x = (t - trial.time[r0]) / dt + m0 as f64;
                let (l, h, f) = if x <= 0.0 {
                    (0, 0, 0.0)
                } else {
                    let k = x.floor() as i64;
                    if k + 1 > last {
                        (last, last, 0.0)
                    } else {
                        (k, k + 1, x - k as f64)
                    }
                };
                lo[at] = l;
                hi[at] = h;
                frac[at] = f;
                meas[at] = v;
                mask[at] = 1.0;
            }
        }
        let ints =
            |v: Vec<i64>| Tensor::<2, Int>::from_data(TensorData::new(v, [b, width]), device);
        Self {
            lower: ints(lo),
            upper: ints(hi),
            fraction: tensor(frac, [b, width], device),
            measured: tensor(meas, [b, width], device),
            mask: tensor(mask, [b, width], device),
        }
    }

    /// Per-trial RSE `[B, 1]` of velocities `[B, N + 1]`.
    fn rse(&self, velocity: Tensor<2>) -> Tensor<2> {
        let lo = velocity.clone().gather(1, self.lower.clone());
        let hi = velocity.gather(1, self.upper.clone());
        let f = self.fraction.clone();
        let predicted = lo * (f.clone().neg().add_scalar(1.0)) + hi * f;
        let r = (predicted - self.measured.clone()) * self.mask.clone();
        (r.clone() * r).sum_dim(1).sqrt()
    }
}

/// How the error is differentiated through the solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Differentiation {
    /// Through every iteration of the solve, replayed on the graph from its start with each
    /// iteration's regularisation and accepted step size held: the exact derivative of the
    /// solver's output.
    Unrolled,
    /// Through one more iteration from the detached solution (one-step differentiation).
    OneStep,
}

/// The fitted parameters' logarithms, the one parameter tensor of the gradient fit.
#[derive(Module, Debug)]
pub struct LogParameters {
    /// `ln p` of each fitted parameter, in the order of the fit's list.
    pub values: Param<Tensor<1>>,
}

impl LogParameters {
    fn new(logs: &[f64], device: &Device) -> Self {
        Self {
            values: Param::initialized(
                ParamId::from(1),
                tensor(logs.to_vec(), [logs.len()], device).require_grad(),
            ),
        }
    }

    fn logs(&self) -> Vec<f64> {
        host(self.values.val())
    }

    fn gradient(&self, grads: &burn::tensor::Gradients) -> Result<Vec<f64>> {
        self.values
            .val()
            .grad(grads)
            .map(host)
            .context("no gradient reached the parameters")
    }
}

/// The fitted error at the solution `solved` (per trial) and its gradients with respect to
/// `logs`, by one-step differentiation (see the module docs).
#[allow(clippy::too_many_arguments)]
fn error_gradient(
    base: &InfomaxParams,
    fitted: &[FitParameter],
    logs: &LogParameters,
    batch: &Batch,
    trials: &[Trial],
    solved: &Solved,
    differentiation: Differentiation,
    device: &Device,
) -> (Vec<f64>, burn::tensor::Gradients) {
    let (n, b) = (batch.horizon(), batch.len());
    let eye = EyeTensors::with_logs(base, fitted, logs.values.val(), device);
    let model = Model {
        eye: &eye,
        dt: batch.dt,
        device: device.clone(),
    };
    let masks = batch.masks(device);
    let x0 = batch.initial_state(device);
    let moved = |t: &Tensor<2>| tensor(host(t.clone()), [b, t.dims()[1]], device);
    // one iLQG iteration on the graph: expansion, backward pass with μ, rollout with α
    let iterate = |nominal: &Trajectory, mu: &[f64], alpha: &[f64]| {
        let steps = expand_all(&model, &masks, nominal);
        let (fx, fxx) = final_expansion(&model, &nominal.states[n], &masks.weight[n]);
        let gains = backward(&steps, fx, fxx, &tensor(mu.to_vec(), [b, 1], device));
        let policy = Policy {
            nominal,
            gains: &gains,
            alpha: tensor(alpha.to_vec(), [b, 1], device),
        };
        rollout(&model, &masks, x0.clone(), &nominal.controls, Some(&policy))
    };
    let nominal = match differentiation {
        Differentiation::Unrolled => {
            // the solve again from its start, each iteration's μ and α held
            let u0 = tensor(solved.start.clone(), [n, b], device);
            let controls: Vec<Tensor<2>> = (0..n)
                .map(|t| u0.clone().narrow(0, t, 1).reshape([b, 1]))
                .collect();
            let mut nominal = rollout(&model, &masks, x0.clone(), &controls, None);
            for (mu, alpha) in &solved.iterations {
                nominal = iterate(&nominal, mu, alpha);
            }
            nominal
        }
        Differentiation::OneStep => {
            let detached = Trajectory {
                states: solved.trajectory.states.iter().map(moved).collect(),
                controls: solved.trajectory.controls.iter().map(moved).collect(),
                cost: moved(&solved.trajectory.cost),
            };
            iterate(&detached, &solved.mu, &vec![1.0; b])
        }
    };
    let velocity = Tensor::stack::<3>(nominal.states.clone(), 0) // [N+1, B, 4]
        .narrow(2, 1, 1)
        .reshape([n + 1, b])
        .swap_dims(0, 1);
    // the value is the solution's, the derivative the step's (straight through)
    let solved_velocity =
        Tensor::stack::<3>(solved.trajectory.states.iter().map(moved).collect(), 0)
            .narrow(2, 1, 1)
            .reshape([n + 1, b])
            .swap_dims(0, 1);
    let velocity = solved_velocity + velocity.clone() - velocity.detach();
    let reference = to_host(batch, solved).velocity;
    let target = RseTarget::new(trials, &reference, batch.dt, n, device);
    let per_trial = target.rse(velocity);
    let values = host(per_trial.clone());
    (values, per_trial.sum().backward())
}

/// The summed velocity RSE of `params` on `trials` (published segments, `settings`' fixation,
/// variance and solver) from one batched solve, and its gradient with respect to the
/// logarithms of `fitted` by `differentiation`.
pub fn error_and_gradient(
    params: &InfomaxParams,
    fitted: &[FitParameter],
    trials: &[Trial],
    settings: &FitSettings,
    differentiation: Differentiation,
) -> Result<(f64, Vec<f64>)> {
    batched_params(params)?;
    let batch = Batch::for_trials(trials, settings)?;
    let plain = Device::flex();
    let device = Device::flex().autodiff();
    let solved = solve_on(
        &EyeTensors::constant(params, &plain),
        &batch,
        &settings.solver(),
        None,
        &plain,
    )?;
    let logs: Vec<f64> = fitted.iter().map(|p| p.get(params).ln()).collect();
    let module = LogParameters::new(&logs, &device);
    let (per_trial, grads) = error_gradient(
        params,
        fitted,
        &module,
        &batch,
        trials,
        &solved,
        differentiation,
        &device,
    );
    let gradient = module.gradient(&grads)?;
    Ok((per_trial.iter().sum(), gradient))
}

/// Settings of the gradient fit (`perceive-train oculomotor-fit`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GradientFitSettings {
    /// The parameters fitted (in log space), as the pattern search's.
    pub parameters: Vec<FitParameter>,
    /// Adam steps.
    pub steps: usize,
    /// Adam's learning rate on the log-parameters at the first step, annealed (cosine) to a
    /// tenth of it at the last.
    pub learning_rate: f64,
    /// How the error is differentiated through the solve.
    pub differentiation: Differentiation,
    /// Start each step's solve from the previous step's controls (faster, but the error then
    /// depends on the path; off: every solve starts as the core's, so both fits minimise the
    /// same function).
    pub warm_start: bool,
    /// The pattern search run beside it (its settings also give the fixation segment, the
    /// initial variance and the solver's stall rule for both).
    pub pattern: FitSettings,
}

impl Default for GradientFitSettings {
    /// The pattern search's settings with a stall window of 2 for both fits' solves (each
    /// iteration of a solve is replayed on the graph; see [`FitSettings::stall_window`]).
    fn default() -> Self {
        let pattern = FitSettings {
            stall_window: 2,
            ..FitSettings::default()
        };
        Self {
            parameters: pattern.parameters.clone(),
            steps: 40,
            learning_rate: 0.2,
            differentiation: Differentiation::Unrolled,
            warm_start: false,
            pattern,
        }
    }
}

impl GradientFitSettings {
    /// The defaults with the pattern search's evaluation budget.
    pub fn with_pattern_evaluations(max_evaluations: usize) -> Self {
        let mut s = Self::default();
        s.pattern.max_evaluations = max_evaluations;
        s
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        if self.parameters.is_empty() {
            return Err(crate::error::TrainError::Invalid(
                "nothing to fit: name at least one parameter".to_string(),
            ));
        }
        if self.parameters.contains(&FitParameter::DriveLimit) {
            return Err(crate::error::TrainError::Invalid(
                "drive_limit cannot be fitted by the batched solver, which has no control limits"
                    .to_string(),
            ));
        }
        if self.steps == 0 {
            return Err(crate::error::TrainError::Invalid(
                "steps must be at least 1".to_string(),
            ));
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return Err(crate::error::TrainError::Invalid(format!(
                "learning_rate must be positive, got {}",
                self.learning_rate
            )));
        }
        Ok(())
    }
}

/// One Adam step's record.
#[derive(Debug, Clone, Serialize)]
pub struct GradientStep {
    /// The parameters at this step (natural units, in the order of the fitted list).
    pub values: Vec<f64>,
    /// Summed velocity RSE at them (deg/s), from the batched solve.
    pub error: f64,
    /// The gradient of the error with respect to the log-parameters.
    pub gradient: Vec<f64>,
    /// Iterations of the batched solve (the most over trials).
    pub solver_iterations: usize,
}

/// What `oculomotor-fit` reports: both fits from the same start on the same targets.
#[derive(Debug, Clone, Serialize)]
pub struct GradientFitReport {
    /// The settings.
    pub settings: GradientFitSettings,
    /// Where the targets came from.
    pub source: String,
    /// The trials' names.
    pub trials: Vec<String>,
    /// The start.
    pub initial: InfomaxParams,
    /// Error at the start (the core's solver).
    pub initial_error: f64,
    /// Gradient descent: per step.
    pub gradient_steps: Vec<GradientStep>,
    /// The best parameters gradient descent visited.
    pub gradient_fitted: InfomaxParams,
    /// Their error, solved again by the core from its cold start (comparable with the pattern
    /// search's).
    pub gradient_error: f64,
    /// Pattern search.
    pub pattern: perceive::oculomotor::fit::FitResult,
    /// Wall time of each fit (printed, not written: outputs are byte-for-byte repeatable).
    #[serde(skip)]
    pub seconds: (f64, f64),
}

/// Fits `settings.parameters` of `initial` to `trials` by Adam on the one-step gradients of the
/// batched solve, and by the core's pattern search from the same start; `tick` after each Adam
/// step and each pattern-search evaluation.
pub fn fit(
    initial: &InfomaxParams,
    trials: &[Trial],
    source: &str,
    settings: &GradientFitSettings,
    tick: &(dyn Fn() + Sync),
) -> Result<GradientFitReport> {
    settings.validate()?;
    batched_params(initial)?;
    if trials.is_empty() {
        return Err(crate::error::TrainError::Invalid(
            "no trials to fit".to_string(),
        ));
    }
    if let Some(p) = settings.parameters.iter().find(|p| p.get(initial) <= 0.0) {
        return Err(crate::error::TrainError::Invalid(format!(
            "{} must be positive to be fitted (searched in log space), got {}",
            p.name(),
            p.get(initial)
        )));
    }
    let pattern_settings = FitSettings {
        parameters: settings.parameters.clone(),
        ..settings.pattern.clone()
    };
    let solver = pattern_settings.solver();
    let batch = Batch::for_trials(trials, &pattern_settings)?;
    let initial_error =
        summed_error(initial, trials, &pattern_settings).map_err(crate::error::TrainError::from)?;

    let start = Instant::now();
    let plain = Device::flex();
    let device = Device::flex().autodiff();
    let logs0: Vec<f64> = settings
        .parameters
        .iter()
        .map(|p| p.get(initial).ln())
        .collect();
    let mut module = LogParameters::new(&logs0, &device);
    let mut optim = AdamConfig::new().init();
    let mut steps = Vec::with_capacity(settings.steps);
    let mut warm: Option<Vec<Vec<f64>>> = None;
    let mut best: Option<(f64, Vec<f64>)> = None;
    for step in 0..settings.steps {
        let logs = module.logs();
        let params = with_logs(initial, &settings.parameters, &logs);
        let eye = EyeTensors::constant(&params, &plain);
        let solved = solve_on(&eye, &batch, &solver, warm.as_deref(), &plain)
            .with_context(|| format!("gradient step {step}: the batched solve"))?;
        let (per_trial, grads) = error_gradient(
            initial,
            &settings.parameters,
            &module,
            &batch,
            trials,
            &solved,
            settings.differentiation,
            &device,
        );
        let error: f64 = per_trial.iter().sum();
        if !error.is_finite() {
            return Err(crate::error::TrainError::Invalid(format!(
                "gradient step {step}: the error is not finite at {params:?}"
            )));
        }
        let gradient = module.gradient(&grads)?;
        if gradient.iter().any(|g| !g.is_finite()) {
            return Err(crate::error::TrainError::Invalid(format!(
                "gradient step {step}: a non-finite gradient {gradient:?}"
            )));
        }
        if best.as_ref().is_none_or(|(e, _)| error < *e) {
            best = Some((error, logs.clone()));
        }
        steps.push(GradientStep {
            values: logs.iter().map(|l| l.exp()).collect(),
            error,
            gradient,
            solver_iterations: solved
                .trials
                .iter()
                .map(|t| t.iterations)
                .max()
                .unwrap_or(0),
        });
        if settings.warm_start {
            warm = Some(per_trial_controls(&solved));
        }
        let g = GradientsParams::from_grads(grads, &module);
        // cosine annealing from the learning rate to a tenth of it
        let progress = step as f64 / settings.steps.max(2).saturating_sub(1) as f64;
        let rate =
            settings.learning_rate * (0.1 + 0.45 * (1.0 + (std::f64::consts::PI * progress).cos()));
        module = optim.step(rate, module, g);
        tick();
    }
    let (_, best_logs) = best.context("no gradient step ran")?;
    let gradient_fitted = with_logs(initial, &settings.parameters, &best_logs);
    let gradient_error = summed_error(&gradient_fitted, trials, &pattern_settings)
        .map_err(crate::error::TrainError::from)
        .context("the gradient fit's parameters")?;
    let gradient_seconds = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let pattern = pattern_fit(initial, trials, &pattern_settings, tick)
        .map_err(crate::error::TrainError::from)?;
    let pattern_seconds = start.elapsed().as_secs_f64();
    Ok(GradientFitReport {
        settings: settings.clone(),
        source: source.to_string(),
        trials: trials.iter().map(|t| t.name.clone()).collect(),
        initial: initial.clone(),
        initial_error,
        gradient_steps: steps,
        gradient_fitted,
        gradient_error,
        pattern,
        seconds: (gradient_seconds, pattern_seconds),
    })
}

/// The solution's controls per trial over the shared horizon.
fn per_trial_controls(solved: &Solved) -> Vec<Vec<f64>> {
    per_trial(&solved.trajectory.controls, 0)
}

/// Writes `results.json`, `fitted.toml` (for `perceive oculomotor saccades --params`),
/// `report.md` and `error.svg` of a fit into `out`.
pub fn write_report(out: &Path, r: &GradientFitReport) -> Result<String> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    perceive::io::write_atomic(&out.join("results.json"), &serde_json::to_vec_pretty(r)?)?;
    perceive::io::write_atomic(
        &out.join("fitted.toml"),
        toml::to_string(&r.gradient_fitted)?.as_bytes(),
    )?;
    let names: Vec<&str> = r.settings.parameters.iter().map(|p| p.name()).collect();
    let solves: usize = r.gradient_steps.len();
    let mut md = format!(
        "# Infomax eye fitted by gradient descent and by pattern search\n\n\
         Targets: {} ({} trials). Fitted (in log space): {}. Error: the velocity RSE summed over \
         trials (°/s), as `perceive oculomotor fit`.\n\n\
         - **Gradient descent**: Adam (learning rate {}) for {} steps; each step solves all trials \
         in one batched iLQG solve on burn tensors (f64){} and differentiates the error {}.\n\
         - **Pattern search**: the core's Hooke-Jeeves search (`perceive::oculomotor::fit`), one \
         nalgebra iLQG solve per trial per evaluation.\n\n\
         | | ρ | β | γ | Q | SNR | drive noise k | C | error | solves of all trials |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        r.source,
        r.trials.len(),
        names.join(", "),
        r.settings.learning_rate,
        r.settings.steps,
        if r.settings.warm_start {
            ", warm-started from the previous step's controls"
        } else {
            ""
        },
        match r.settings.differentiation {
            Differentiation::Unrolled => {
                "through every iteration of that solve (unrolled, each iteration's μ and step size held)"
            }
            Differentiation::OneStep => {
                "through one more iteration from the detached solution (one-step differentiation)"
            }
        },
    );
    for (name, p, e, n) in [
        ("start", &r.initial, r.initial_error, 1),
        (
            "gradient descent",
            &r.gradient_fitted,
            r.gradient_error,
            solves,
        ),
        (
            "pattern search",
            &r.pattern.fitted,
            r.pattern.fitted_error,
            r.pattern.evaluations,
        ),
    ] {
        md.push_str(&format!(
            "| {name} | {} | {:.4} | {:.3e} | {:.3e} | {:.3} | {:.4} | {:.4} | {e:.1} | {n} |\n",
            p.rho, p.beta, p.gamma, p.q, p.snr, p.motor_noise, p.c_noise
        ));
    }
    md.push_str(
        "\nBoth errors are of the core's solver from its cold start (the gradient fit's best step \
         solved again), so they compare directly. The fits' wall times are printed by the \
         command, not written here (the files are byte-for-byte repeatable).\n\n\
         | Adam step | error | gradient (∂error/∂ln p) | solver iterations |\n|---|---|---|---|\n",
    );
    for (i, s) in r.gradient_steps.iter().enumerate() {
        let g: Vec<String> = s.gradient.iter().map(|g| format!("{g:.1}")).collect();
        md.push_str(&format!(
            "| {} | {:.1} | {} | {} |\n",
            i + 1,
            s.error,
            g.join(", "),
            s.solver_iterations
        ));
    }
    md.push_str("\n![error](error.svg)\n\n`fitted.toml` (the gradient fit's parameters) feeds `perceive oculomotor saccades --params`.\n");
    perceive::io::write_atomic(&out.join("report.md"), md.as_bytes())?;
    let descent: Vec<f64> = r.gradient_steps.iter().map(|s| s.error).collect();
    crate::report::plot_named_series(
        &out.join("error.svg"),
        "Infomax eye fit: summed velocity RSE",
        "Adam step / accepted pattern move",
        "error (°/s)",
        &[
            ("gradient descent (batched burn iLQG)", &descent),
            ("pattern search (core)", &r.pattern.history),
        ],
    )?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;
    use perceive::oculomotor::{InfomaxSaccade, MainSequence, SaccadeTask};

    const FITTED: [FitParameter; 4] = [
        FitParameter::Beta,
        FitParameter::Gamma,
        FitParameter::Q,
        FitParameter::Snr,
    ];

    #[test]
    fn the_batched_solve_gives_the_core_solvers_trajectories() {
        let amplitudes = [5.0, 25.0, 50.0];
        let durations: Vec<f64> = amplitudes.iter().map(|&a| published_duration(a)).collect();
        let batch = Batch::new(&amplitudes, &durations, 0.05, 1.0).unwrap();
        let settings = FitSettings::default().solver();
        let params = InfomaxParams::default();
        let batched = solve(&params, &batch, &settings, &Device::flex()).unwrap();
        for (j, &a) in amplitudes.iter().enumerate() {
            let task = SaccadeTask {
                amplitude: a,
                duration: durations[j],
                ..SaccadeTask::default()
            };
            let core = InfomaxSaccade::new(params.clone(), task)
                .unwrap()
                .solve(&settings)
                .unwrap();
            assert_eq!(core.states.len(), batched.velocity[j].len());
            for (x, (v, p)) in core
                .states
                .iter()
                .zip(batched.velocity[j].iter().zip(&batched.position[j]))
            {
                assert!((x[1] - v).abs() < 1e-6, "{a}°: velocity {} vs {v}", x[1]);
                assert!((x[0] - p).abs() < 1e-8, "{a}°: position {} vs {p}", x[0]);
            }
            assert_eq!(core.history.len(), batched.trials[j].iterations, "{a}°");
            assert_eq!(core.status, batched.trials[j].status, "{a}°");
            assert!((core.cost - batched.trials[j].cost).abs() < 1e-12 * core.cost.abs().max(1.0));
        }
    }

    #[test]
    fn the_unrolled_gradient_is_the_derivative_of_the_solvers_error() {
        let trials = MainSequence::default().trials(&[10.0, 40.0]).unwrap();
        let settings = FitSettings {
            stall_window: 2,
            ..FitSettings::default()
        };
        let params = InfomaxParams::default();
        let core = |p: &InfomaxParams| summed_error(p, &trials, &settings).unwrap();
        let (error, gradient) = error_and_gradient(
            &params,
            &FITTED,
            &trials,
            &settings,
            Differentiation::Unrolled,
        )
        .unwrap();
        // the value is the core's error
        assert!(
            (error - core(&params)).abs() < 1e-6 * error,
            "{error} vs {}",
            core(&params)
        );
        // the derivative is the finite difference of the core's solves
        let h = 1e-3;
        for (i, p) in FITTED.iter().enumerate() {
            let at = |s: f64| with_logs(&params, &[*p], &[p.get(&params).ln() + s]);
            let fd = (core(&at(h)) - core(&at(-h))) / (2.0 * h);
            assert!(
                (gradient[i] - fd).abs() < 1e-3 * fd.abs().max(1.0),
                "∂/∂ln {}: {} vs finite difference {fd}",
                p.name(),
                gradient[i]
            );
        }
        // one-step differentiation is cheaper and only approximate, but finite
        let (one, g1) = error_and_gradient(
            &params,
            &FITTED,
            &trials,
            &settings,
            Differentiation::OneStep,
        )
        .unwrap();
        assert!((one - error).abs() < 1e-9 * error);
        assert!(g1.iter().all(|g| g.is_finite()) && g1 != gradient);
    }

    #[test]
    fn bad_batches_and_settings_are_refused() {
        assert!(Batch::new(&[10.0], &[], 0.05, 1.0).is_err());
        assert!(Batch::new(&[10.0], &[-0.01], 0.05, 1.0).is_err());
        assert!(Batch::new(&[f64::NAN], &[0.03], 0.05, 1.0).is_err());
        assert!(Batch::new(&[10.0], &[0.03], 0.05, 0.0).is_err());
        let s = GradientFitSettings {
            learning_rate: -1.0,
            ..GradientFitSettings::default()
        };
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("learning_rate"));
        let trials = MainSequence::default().trials(&[10.0]).unwrap();
        let zero_gamma = InfomaxParams {
            gamma: 0.0,
            ..InfomaxParams::default()
        };
        let fit_error = |params: &InfomaxParams| {
            fit(
                params,
                &trials,
                "t",
                &GradientFitSettings::default(),
                &|| {},
            )
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
        };
        let e = fit_error(&zero_gamma);
        assert!(e.contains("gamma"), "{e}");
        // no control limits here: a drive-limited eye, or fitting the limit, is refused
        let limited = InfomaxParams {
            drive_limit: Some(130.0),
            ..InfomaxParams::default()
        };
        let batch = Batch::new(&[10.0], &[0.043], 0.05, 1.0).unwrap();
        let e = solve(&limited, &batch, &Settings::default(), &Device::flex())
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("drive_limit"), "{e}");
        let e = fit_error(&limited);
        assert!(e.contains("drive_limit"), "{e}");
        let s = GradientFitSettings {
            parameters: vec![FitParameter::DriveLimit],
            ..GradientFitSettings::default()
        };
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("drive_limit"));
    }
}
