//! Iterative linear-quadratic-Gaussian control (iLQG; Todorov & Li 2005) for nonlinear
//! discrete-time dynamics `x_{t+1} = f_t(x_t, u_t) + Σ_i F_{t,i}(x_t, u_t) ε_i` with
//! state- and control-dependent noise, and its deterministic special case iLQR. The seed's
//! infomax oculomotor model (chapter 3) is solved with it.
//!
//! Each iteration linearises the dynamics and takes a second-order expansion of the cost along
//! the current trajectory, runs the Riccati-like backward pass (with Levenberg-Marquardt
//! regularisation of the value Hessian, Tassa, Erez & Todorov 2012), and a forward pass with a
//! backtracking line search that accepts a step when the actual cost reduction is a fair share
//! of the expected one. Control limits make each step's `δu` a box-constrained QP, solved by
//! projected Newton as in Tassa, Mansard & Todorov (2014); the feedback rows of clamped
//! controls are zeroed.
//!
//! The noise enters the backward pass through its linearisation
//! `F_i ≈ c_i + C^x_i δx + C^u_i δu`: `Q_uu += Σ C^u_i' V' C^u_i`, `Q_u += Σ C^u_i' V' c_i`,
//! `Q_ux += Σ C^u_i' V' C^x_i`, `Q_xx += Σ C^x_i' V' C^x_i`, `Q_x += Σ C^x_i' V' c_i`
//! (`V'` the next step's value Hessian), which penalises large controls when the noise grows
//! with them. Without noise terms the solver is iLQR.

pub mod boxqp;

use std::time::Instant;

use nalgebra::{DMatrix, DVector};

/// An optimal-control problem over `horizon` steps: controls `u_0 … u_{N−1}`, states
/// `x_0 … x_N`.
pub trait Problem {
    /// State dimension.
    fn state_dim(&self) -> usize;
    /// Control dimension.
    fn control_dim(&self) -> usize;
    /// Number of control steps `N`.
    fn horizon(&self) -> usize;
    /// The mean dynamics `f_t(x, u)`.
    fn dynamics(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64>;
    /// `(∂f/∂x, ∂f/∂u)`; by default central finite differences.
    fn dynamics_jacobians(
        &self,
        t: usize,
        x: &DVector<f64>,
        u: &DVector<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let fx = finite_jacobian(|x| self.dynamics(t, x, u), x);
        let fu = finite_jacobian(|u| self.dynamics(t, x, u), u);
        (fx, fu)
    }
    /// Running cost `l_t(x, u)`.
    fn cost(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> f64;
    /// Final cost `l_N(x)`.
    fn final_cost(&self, x: &DVector<f64>) -> f64;
    /// Derivatives of the running cost; by default finite differences.
    fn cost_derivatives(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> CostDerivatives {
        finite_cost_derivatives(|x, u| self.cost(t, x, u), x, u)
    }
    /// Gradient and Hessian of the final cost; by default finite differences.
    fn final_cost_derivatives(&self, x: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
        let u = DVector::zeros(0);
        let d = finite_cost_derivatives(|x, _| self.final_cost(x), x, &u);
        (d.lx, d.lxx)
    }
    /// The linearised noise terms `(c_i, C^x_i, C^u_i)` at `(x, u)`; none by default (iLQR).
    fn noise(&self, _t: usize, _x: &DVector<f64>, _u: &DVector<f64>) -> Vec<NoiseTerm> {
        Vec::new()
    }
    /// Elementwise control limits `(lower, upper)`, if any.
    fn control_limits(&self) -> Option<(DVector<f64>, DVector<f64>)> {
        None
    }
}

/// One linearised noise column: `F ≈ c + C^x δx + C^u δu`.
#[derive(Debug, Clone)]
pub struct NoiseTerm {
    /// `c` (n).
    pub c: DVector<f64>,
    /// `C^x` (n × n).
    pub cx: DMatrix<f64>,
    /// `C^u` (n × m).
    pub cu: DMatrix<f64>,
}

/// First and second derivatives of a running cost.
#[derive(Debug, Clone)]
pub struct CostDerivatives {
    /// `∂l/∂x`.
    pub lx: DVector<f64>,
    /// `∂l/∂u`.
    pub lu: DVector<f64>,
    /// `∂²l/∂x²`.
    pub lxx: DMatrix<f64>,
    /// `∂²l/∂u²`.
    pub luu: DMatrix<f64>,
    /// `∂²l/∂u∂x` (m × n).
    pub lux: DMatrix<f64>,
}

/// Central finite-difference Jacobian of `f` at `x`.
pub fn finite_jacobian(
    f: impl Fn(&DVector<f64>) -> DVector<f64>,
    x: &DVector<f64>,
) -> DMatrix<f64> {
    let base = f(x);
    let mut j = DMatrix::zeros(base.len(), x.len());
    for i in 0..x.len() {
        let h = 1e-6 * x[i].abs().max(1.0);
        let (mut a, mut b) = (x.clone(), x.clone());
        a[i] += h;
        b[i] -= h;
        j.set_column(i, &((f(&a) - f(&b)) / (2.0 * h)));
    }
    j
}

/// Finite-difference gradient and Hessian of `l(x, u)`.
pub fn finite_cost_derivatives(
    l: impl Fn(&DVector<f64>, &DVector<f64>) -> f64,
    x: &DVector<f64>,
    u: &DVector<f64>,
) -> CostDerivatives {
    let (n, m) = (x.len(), u.len());
    let z = DVector::from_iterator(n + m, x.iter().chain(u.iter()).copied());
    let split = |z: &DVector<f64>| (z.rows(0, n).into_owned(), z.rows(n, m).into_owned());
    let f = |z: &DVector<f64>| {
        let (x, u) = split(z);
        l(&x, &u)
    };
    let d = n + m;
    let mut g = DVector::zeros(d);
    let mut hess = DMatrix::zeros(d, d);
    let step = |i: usize| 1e-4 * z[i].abs().max(1.0);
    for i in 0..d {
        let h = step(i);
        let (mut a, mut b) = (z.clone(), z.clone());
        a[i] += h;
        b[i] -= h;
        g[i] = (f(&a) - f(&b)) / (2.0 * h);
        for j in 0..=i {
            let k = step(j);
            let mut pp = z.clone();
            pp[i] += h;
            pp[j] += k;
            let mut pm = z.clone();
            pm[i] += h;
            pm[j] -= k;
            let mut mp = z.clone();
            mp[i] -= h;
            mp[j] += k;
            let mut mm = z.clone();
            mm[i] -= h;
            mm[j] -= k;
            let v = (f(&pp) - f(&pm) - f(&mp) + f(&mm)) / (4.0 * h * k);
            hess[(i, j)] = v;
            hess[(j, i)] = v;
        }
    }
    CostDerivatives {
        lx: g.rows(0, n).into_owned(),
        lu: g.rows(n, m).into_owned(),
        lxx: hess.view((0, 0), (n, n)).into_owned(),
        luu: hess.view((n, n), (m, m)).into_owned(),
        lux: hess.view((n, 0), (m, n)).into_owned(),
    }
}

/// Solver settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Most iterations.
    pub max_iterations: usize,
    /// Stop when the relative cost decrease of an accepted step is below this.
    pub tolerance: f64,
    /// Initial regularisation μ (0: none until a backward pass needs it).
    pub mu_initial: f64,
    /// Smallest μ (below it μ is 0).
    pub mu_min: f64,
    /// Largest μ before giving up.
    pub mu_max: f64,
    /// Factor μ grows and shrinks by.
    pub mu_factor: f64,
    /// Line-search step sizes, tried in order.
    pub line_search: Vec<f64>,
    /// Smallest ratio of actual to expected reduction that accepts a step.
    pub accept_ratio: f64,
    /// Stall rule (0: off): stop when the cost fell by less than `stall_tolerance` (relative)
    /// over the last `stall_window` iterations, as on problems whose expansion predicts the
    /// cost poorly and where every step gains a little.
    pub stall_window: usize,
    /// Relative decrease over the window below which the solve has stalled.
    pub stall_tolerance: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tolerance: 1e-9,
            mu_initial: 0.0,
            mu_min: 1e-9,
            mu_max: 1e10,
            mu_factor: 10.0,
            line_search: (0..11).map(|k| 0.5f64.powi(k)).collect(),
            accept_ratio: 1e-4,
            stall_window: 0,
            stall_tolerance: 1e-4,
        }
    }
}

/// The solver's schedule: how μ moves, which step the line search accepts and when a solve
/// ends. [`solve`] and the batched tensor solver of perceive-train (`train/src/oculomotor.rs`)
/// both follow it, so the two differ only in how they compute the expansion, the backward pass
/// and the rollout.
impl Settings {
    /// Raises `mu` after a failed backward pass or a rejected step, to `max(μ·factor, μ_min)`;
    /// false when it has passed `mu_max` (the solve cannot go on).
    pub fn raise_mu(&self, mu: &mut f64) -> bool {
        *mu = (*mu * self.mu_factor).max(self.mu_min);
        *mu <= self.mu_max
    }

    /// Lowers `mu` after an accepted step, to `μ / factor`, or 0 below `mu_min`.
    pub fn lower_mu(&self, mu: &mut f64) {
        *mu /= self.mu_factor;
        if *mu < self.mu_min {
            *mu = 0.0;
        }
    }

    /// The reduction the quadratic model expects of step size `alpha`: `−(α ΔV₁ + α² ΔV₂)`.
    pub fn expected_reduction(alpha: f64, dv: [f64; 2]) -> f64 {
        -(alpha * dv[0] + alpha * alpha * dv[1])
    }

    /// Whether a step that reduced the cost by `actual`, where the model expected `expected`,
    /// is accepted: by the ratio when a reduction was expected, else by any reduction.
    pub fn accepts(&self, expected: f64, actual: f64) -> bool {
        if expected > 0.0 {
            actual / expected > self.accept_ratio
        } else {
            actual > 0.0
        }
    }

    /// Whether an accepted step that reduced the cost `cost` by `actual` ends the solve as
    /// converged (relative reduction below the tolerance).
    pub fn converged(&self, actual: f64, cost: f64) -> bool {
        actual / cost.abs().max(1e-300) < self.tolerance
    }

    /// Whether a rejected iteration, whose full step the model expected to reduce `cost` by
    /// `expected_full`, ends the solve as stationary.
    pub fn stationary(&self, expected_full: f64, cost: f64) -> bool {
        expected_full.abs() <= self.tolerance * cost.abs().max(1e-300)
    }

    /// Whether the stall rule ends a solve of `iterations` iterations so far, whose cost after
    /// iteration `k` is `cost_after(k)` (the last is the current cost).
    pub fn stalled(&self, iterations: usize, cost_after: impl Fn(usize) -> f64) -> bool {
        let w = self.stall_window;
        if w == 0 || iterations <= w {
            return false;
        }
        let (before, now) = (cost_after(iterations - 1 - w), cost_after(iterations - 1));
        before - now < self.stall_tolerance * before.abs().max(1e-300)
    }
}

/// One iteration's record.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Iteration {
    /// Cost after the iteration.
    pub cost: f64,
    /// Regularisation used by the accepted backward pass.
    pub mu: f64,
    /// Accepted line-search step (0 when no step was accepted).
    pub alpha: f64,
    /// Expected reduction of the accepted step.
    pub expected: f64,
    /// Actual reduction.
    pub actual: f64,
    /// Seconds linearising the dynamics and expanding the cost.
    pub derivatives_s: f64,
    /// Seconds in backward passes (including rejected ones).
    pub backward_s: f64,
    /// Seconds in forward passes.
    pub forward_s: f64,
}

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The relative cost decrease fell below the tolerance.
    Converged,
    /// The expected reduction vanished (a stationary point).
    Stationary,
    /// Out of iterations.
    MaxIterations,
    /// No line-search step lowered the cost even with the largest regularisation: the
    /// expansion no longer predicts the cost (derivative noise or strong nonlinearity); the
    /// last accepted trajectory is returned.
    NoProgress,
    /// The stall rule of [`Settings::stall_window`] stopped it.
    Stalled,
}

/// A solution: the trajectory, the feedback policy and the iteration history.
#[derive(Debug, Clone)]
pub struct Solution {
    /// States `x_0 … x_N`.
    pub states: Vec<DVector<f64>>,
    /// Controls `u_0 … u_{N−1}`.
    pub controls: Vec<DVector<f64>>,
    /// Feedforward terms `k_t` of the last backward pass.
    pub feedforward: Vec<DVector<f64>>,
    /// Feedback gains `K_t`: `u = ū_t + K_t (x − x̄_t)`.
    pub feedback: Vec<DMatrix<f64>>,
    /// Total cost.
    pub cost: f64,
    /// Per iteration.
    pub history: Vec<Iteration>,
    /// Why it stopped.
    pub status: Status,
}

/// Why the solver failed; carries the history so far.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum IlqgError {
    /// Inputs of the wrong size or non-finite.
    #[error("iLQG: {0}")]
    Input(String),
    /// The backward pass stayed ill-conditioned up to the largest regularisation.
    #[error("iLQG: the backward pass is ill-conditioned at step {step} even with μ = {mu:e} (after {} iterations; last cost {last_cost})", history.len())]
    IllConditioned {
        /// Time step where `Q_uu` was not positive definite.
        step: usize,
        /// The regularisation reached.
        mu: f64,
        /// Cost before the failure.
        last_cost: f64,
        /// Iterations so far.
        history: Vec<Iteration>,
    },
    /// A rollout produced a non-finite state or cost.
    #[error("iLQG: the rollout diverged (non-finite state or cost) at iteration {iteration}")]
    Diverged {
        /// Iteration.
        iteration: usize,
        /// Iterations so far.
        history: Vec<Iteration>,
    },
}

struct Rollout {
    states: Vec<DVector<f64>>,
    controls: Vec<DVector<f64>>,
    cost: f64,
}

fn clamp(u: &mut DVector<f64>, limits: &Option<(DVector<f64>, DVector<f64>)>) {
    if let Some((lo, hi)) = limits {
        for i in 0..u.len() {
            u[i] = u[i].clamp(lo[i], hi[i]);
        }
    }
}

/// The policy of a forward pass: `u = ū_t + α k_t + K_t (x − x̄_t)`.
struct Feedback<'a> {
    states: &'a [DVector<f64>],
    k: &'a [DVector<f64>],
    kk: &'a [DMatrix<f64>],
    alpha: f64,
}

fn rollout<P: Problem + ?Sized>(
    p: &P,
    x0: &DVector<f64>,
    controls: &[DVector<f64>],
    feedback: Option<Feedback<'_>>,
    limits: &Option<(DVector<f64>, DVector<f64>)>,
) -> Rollout {
    let n = p.horizon();
    let mut states = Vec::with_capacity(n + 1);
    let mut us = Vec::with_capacity(n);
    let mut x = x0.clone();
    let mut cost = 0.0;
    for (t, nominal) in controls.iter().enumerate().take(n) {
        let mut u = nominal.clone();
        if let Some(f) = &feedback {
            u += f.alpha * &f.k[t] + &f.kk[t] * (&x - &f.states[t]);
        }
        clamp(&mut u, limits);
        cost += p.cost(t, &x, &u);
        let next = p.dynamics(t, &x, &u);
        states.push(std::mem::replace(&mut x, next));
        us.push(u);
    }
    cost += p.final_cost(&x);
    states.push(x);
    Rollout {
        states,
        controls: us,
        cost,
    }
}

struct Expansion {
    fx: Vec<DMatrix<f64>>,
    fu: Vec<DMatrix<f64>>,
    l: Vec<CostDerivatives>,
    noise: Vec<Vec<NoiseTerm>>,
    final_x: DVector<f64>,
    final_xx: DMatrix<f64>,
}

fn expand<P: Problem + ?Sized>(p: &P, r: &Rollout) -> Expansion {
    let n = p.horizon();
    let (mut fx, mut fu, mut l, mut noise) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for t in 0..n {
        let (a, b) = p.dynamics_jacobians(t, &r.states[t], &r.controls[t]);
        fx.push(a);
        fu.push(b);
        l.push(p.cost_derivatives(t, &r.states[t], &r.controls[t]));
        noise.push(p.noise(t, &r.states[t], &r.controls[t]));
    }
    let (final_x, final_xx) = p.final_cost_derivatives(&r.states[n]);
    Expansion {
        fx,
        fu,
        l,
        noise,
        final_x,
        final_xx,
    }
}

struct Backward {
    k: Vec<DVector<f64>>,
    kk: Vec<DMatrix<f64>>,
    /// Expected reduction terms `[Σ k'Q_u, Σ ½ k'Q_uu k]`.
    dv: [f64; 2],
}

/// The backward pass; `Err(step)` where `Q_uu` is not positive definite.
fn backward(
    e: &Expansion,
    controls: &[DVector<f64>],
    mu: f64,
    limits: &Option<(DVector<f64>, DVector<f64>)>,
) -> Result<Backward, usize> {
    let n = e.fx.len();
    let mut vx = e.final_x.clone();
    let mut vxx = e.final_xx.clone();
    let mut k = vec![DVector::zeros(0); n];
    let mut kk = vec![DMatrix::zeros(0, 0); n];
    let mut dv = [0.0, 0.0];
    for t in (0..n).rev() {
        let (fx, fu, l) = (&e.fx[t], &e.fu[t], &e.l[t]);
        let fx_t = fx.transpose();
        let fu_t = fu.transpose();
        // f_x'V' and f_u'V' once each (the products associate left to right, as before)
        let fx_v = &fx_t * &vxx;
        let fu_v = &fu_t * &vxx;
        let mut qx = &l.lx + &fx_t * &vx;
        let mut qu = &l.lu + &fu_t * &vx;
        let mut qxx = &l.lxx + &fx_v * fx;
        let mut quu = &l.luu + &fu_v * fu;
        let mut qux = &l.lux + &fu_v * fx;
        for term in &e.noise[t] {
            let cu_v = term.cu.transpose() * &vxx;
            let cx_v = term.cx.transpose() * &vxx;
            qu += &cu_v * &term.c;
            quu += &cu_v * &term.cu;
            qux += &cu_v * &term.cx;
            qx += &cx_v * &term.c;
            qxx += &cx_v * &term.cx;
        }
        let quu = (&quu + quu.transpose()) * 0.5;
        // the gains come from the regularised terms (μ added to the next value Hessian,
        // Tassa, Erez & Todorov 2012); the value update below uses the plain ones
        let quu_reg = &quu + &fu_t * fu * mu;
        let qux_reg = &qux + &fu_t * fx * mu;
        let (kt, kkt) = match limits {
            None => {
                let chol = quu_reg.clone().cholesky().ok_or(t)?;
                (-chol.solve(&qu), -chol.solve(&qux_reg))
            }
            Some((lo, hi)) => {
                let lower = lo - &controls[t];
                let upper = hi - &controls[t];
                let start = k.get(t + 1).filter(|v| v.len() == qu.len()).cloned();
                let qp = boxqp::solve(&quu_reg, &qu, &lower, &upper, start.as_ref()).ok_or(t)?;
                let mut kkt = DMatrix::zeros(qu.len(), qux.ncols());
                if let Some(free) = &qp.free_cholesky {
                    // feedback only in the free dimensions
                    let rows: Vec<usize> = (0..qu.len()).filter(|&i| qp.free[i]).collect();
                    let sub =
                        DMatrix::from_fn(rows.len(), qux.ncols(), |r, c| qux_reg[(rows[r], c)]);
                    let g = -free.solve(&sub);
                    for (r, &i) in rows.iter().enumerate() {
                        kkt.set_row(i, &g.row(r));
                    }
                }
                (qp.x, kkt)
            }
        };
        dv[0] += kt.dot(&qu);
        dv[1] += 0.5 * kt.dot(&(&quu * &kt));
        let kkt_t = kkt.transpose();
        vx = &qx + &kkt_t * &quu * &kt + &kkt_t * &qu + qux.transpose() * &kt;
        let v = &qxx + &kkt_t * &quu * &kkt + &kkt_t * &qux + qux.transpose() * &kkt;
        vxx = (&v + v.transpose()) * 0.5;
        k[t] = kt;
        kk[t] = kkt;
    }
    Ok(Backward { k, kk, dv })
}

/// Solves `problem` from `x0`, starting from `initial_controls` (a warm start).
pub fn solve<P: Problem + ?Sized>(
    problem: &P,
    x0: &DVector<f64>,
    initial_controls: &[DVector<f64>],
    settings: &Settings,
) -> Result<Solution, IlqgError> {
    let (n, m) = (problem.horizon(), problem.control_dim());
    if x0.len() != problem.state_dim() {
        return Err(IlqgError::Input(format!(
            "x0 has {} entries, the problem's state {}",
            x0.len(),
            problem.state_dim()
        )));
    }
    if initial_controls.len() != n || initial_controls.iter().any(|u| u.len() != m) {
        return Err(IlqgError::Input(format!(
            "want {n} initial controls of size {m}, got {}",
            initial_controls.len()
        )));
    }
    if x0
        .iter()
        .chain(initial_controls.iter().flatten())
        .any(|v| !v.is_finite())
    {
        return Err(IlqgError::Input("non-finite x0 or initial controls".into()));
    }
    let limits = problem.control_limits();
    let mut current = rollout(problem, x0, initial_controls, None, &limits);
    if !current.cost.is_finite() {
        return Err(IlqgError::Diverged {
            iteration: 0,
            history: Vec::new(),
        });
    }
    let mut mu = settings.mu_initial;
    let mut history = Vec::new();
    let mut status = Status::MaxIterations;
    let mut last_gains = (Vec::new(), Vec::new());
    for _ in 0..settings.max_iterations {
        let t0 = Instant::now();
        let expansion = expand(problem, &current);
        let derivatives_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let pass = loop {
            match backward(&expansion, &current.controls, mu, &limits) {
                Ok(b) => break b,
                Err(step) => {
                    if !settings.raise_mu(&mut mu) {
                        return Err(IlqgError::IllConditioned {
                            step,
                            mu,
                            last_cost: current.cost,
                            history,
                        });
                    }
                }
            }
        };
        let backward_s = t1.elapsed().as_secs_f64();
        let t2 = Instant::now();
        let mut accepted = None;
        for &alpha in &settings.line_search {
            let expected = Settings::expected_reduction(alpha, pass.dv);
            let feedback = Feedback {
                states: &current.states,
                k: &pass.k,
                kk: &pass.kk,
                alpha,
            };
            let trial = rollout(problem, x0, &current.controls, Some(feedback), &limits);
            if !trial.cost.is_finite() {
                continue;
            }
            let actual = current.cost - trial.cost;
            if settings.accepts(expected, actual) {
                accepted = Some((alpha, expected, actual, trial));
                break;
            }
        }
        let forward_s = t2.elapsed().as_secs_f64();
        let expected_full = Settings::expected_reduction(1.0, pass.dv);
        last_gains = (pass.k, pass.kk);
        match accepted {
            Some((alpha, expected, actual, trial)) => {
                let converged = settings.converged(actual, current.cost);
                current = trial;
                history.push(Iteration {
                    cost: current.cost,
                    mu,
                    alpha,
                    expected,
                    actual,
                    derivatives_s,
                    backward_s,
                    forward_s,
                });
                settings.lower_mu(&mut mu);
                if converged {
                    status = Status::Converged;
                    break;
                }
            }
            None => {
                history.push(Iteration {
                    cost: current.cost,
                    mu,
                    alpha: 0.0,
                    expected: expected_full,
                    actual: 0.0,
                    derivatives_s,
                    backward_s,
                    forward_s,
                });
                if settings.stationary(expected_full, current.cost) {
                    status = Status::Stationary;
                    break;
                }
                if !settings.raise_mu(&mut mu) {
                    status = Status::NoProgress;
                    break;
                }
            }
        }
        if settings.stalled(history.len(), |k| history[k].cost) {
            status = Status::Stalled;
            break;
        }
    }
    Ok(Solution {
        states: current.states,
        controls: current.controls,
        feedforward: last_gains.0,
        feedback: last_gains.1,
        cost: current.cost,
        history,
        status,
    })
}

#[cfg(test)]
mod tests;
