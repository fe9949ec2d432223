//! Solver tests: LQ problems converge in one iteration to the Riccati solution, noise-free
//! iLQG is iLQR, control-dependent noise makes the controls cautious, limits hold, and bad
//! problems are errors with the history.

use super::*;

/// A double integrator with quadratic costs: x = [p, v], u = force.
struct Lq {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    qf: DMatrix<f64>,
    n: usize,
    noise_scale: f64,
    limit: Option<f64>,
    target: DVector<f64>,
}

impl Lq {
    fn new(n: usize) -> Self {
        let dt = 0.05;
        Self {
            a: DMatrix::from_row_slice(2, 2, &[1.0, dt, 0.0, 1.0]),
            b: DMatrix::from_row_slice(2, 1, &[0.5 * dt * dt, dt]),
            q: DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 0.1])),
            r: DMatrix::from_element(1, 1, 0.01),
            qf: DMatrix::from_diagonal(&DVector::from_vec(vec![100.0, 10.0])),
            n,
            noise_scale: 0.0,
            limit: None,
            target: DVector::from_vec(vec![1.0, 0.0]),
        }
    }
}

impl Problem for Lq {
    fn state_dim(&self) -> usize {
        2
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn horizon(&self) -> usize {
        self.n
    }
    fn dynamics(&self, _t: usize, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        &self.a * x + &self.b * u
    }
    fn dynamics_jacobians(
        &self,
        _t: usize,
        _x: &DVector<f64>,
        _u: &DVector<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        (self.a.clone(), self.b.clone())
    }
    fn cost(&self, _t: usize, x: &DVector<f64>, u: &DVector<f64>) -> f64 {
        let e = x - &self.target;
        0.5 * e.dot(&(&self.q * &e)) + 0.5 * u.dot(&(&self.r * u))
    }
    fn final_cost(&self, x: &DVector<f64>) -> f64 {
        let e = x - &self.target;
        0.5 * e.dot(&(&self.qf * &e))
    }
    fn cost_derivatives(&self, _t: usize, x: &DVector<f64>, u: &DVector<f64>) -> CostDerivatives {
        CostDerivatives {
            lx: &self.q * (x - &self.target),
            lu: &self.r * u,
            lxx: self.q.clone(),
            luu: self.r.clone(),
            lux: DMatrix::zeros(1, 2),
        }
    }
    fn final_cost_derivatives(&self, x: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
        (&self.qf * (x - &self.target), self.qf.clone())
    }
    fn noise(&self, _t: usize, _x: &DVector<f64>, u: &DVector<f64>) -> Vec<NoiseTerm> {
        if self.noise_scale == 0.0 {
            return Vec::new();
        }
        // multiplicative control noise: F = σ B u
        let cu = &self.b * self.noise_scale;
        vec![NoiseTerm {
            c: &cu * u,
            cx: DMatrix::zeros(2, 2),
            cu,
        }]
    }
    fn control_limits(&self) -> Option<(DVector<f64>, DVector<f64>)> {
        self.limit
            .map(|l| (DVector::from_element(1, -l), DVector::from_element(1, l)))
    }
}

/// The finite-horizon discrete Riccati solution of the tracking LQ problem (affine in the
/// target), rolled out from x0.
fn riccati(p: &Lq, x0: &DVector<f64>) -> Vec<DVector<f64>> {
    // in error coordinates e = x − target: e+ = A e + B u + (A − I) target
    let c = (&p.a - DMatrix::identity(2, 2)) * &p.target;
    let mut s = p.qf.clone();
    let mut sv = DVector::zeros(2);
    let mut gains = vec![(DMatrix::zeros(1, 2), DVector::zeros(1)); p.n];
    for t in (0..p.n).rev() {
        let bt = p.b.transpose();
        let h = &p.r + &bt * &s * &p.b;
        let hinv = h.clone().try_inverse().unwrap();
        let k = -&hinv * &bt * &s * &p.a;
        let kff = -&hinv * &bt * (&s * &c + &sv);
        let acl = &p.a + &p.b * &k;
        sv = acl.transpose() * (&s * (&p.b * &kff + &c) + &sv);
        s = &p.q + p.a.transpose() * &s * &acl;
        s = (&s + s.transpose()) * 0.5;
        gains[t] = (k, kff);
    }
    let mut e = x0 - &p.target;
    let mut us = Vec::new();
    for (k, kff) in &gains {
        let u = k * &e + kff;
        e = &p.a * &e + &p.b * &u + &c;
        us.push(u);
    }
    us
}

fn zeros(n: usize, m: usize) -> Vec<DVector<f64>> {
    vec![DVector::zeros(m); n]
}

#[test]
fn lq_converges_in_one_iteration_to_the_riccati_solution() {
    let p = Lq::new(60);
    let x0 = DVector::from_vec(vec![0.0, 0.0]);
    let s = solve(&p, &x0, &zeros(60, 1), &Settings::default()).unwrap();
    let reference = riccati(&p, &x0);
    let worst = s
        .controls
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).amax())
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "largest control difference {worst}");
    // the first iteration takes the full step and is exact; the next finds nothing to gain
    assert_eq!(s.history[0].alpha, 1.0);
    assert!(s.history.len() <= 2, "{} iterations", s.history.len());
    assert!((s.history[0].actual - s.history[0].expected).abs() < 1e-9 * s.history[0].expected);
}

#[test]
fn noise_free_ilqg_is_ilqr_and_control_noise_makes_it_cautious() {
    let x0 = DVector::from_vec(vec![0.0, 0.0]);
    let plain = solve(&Lq::new(40), &x0, &zeros(40, 1), &Settings::default()).unwrap();
    let mut zero_noise = Lq::new(40);
    zero_noise.noise_scale = 1e-300;
    let same = solve(&zero_noise, &x0, &zeros(40, 1), &Settings::default()).unwrap();
    assert_eq!(plain.controls, same.controls);
    let mut noisy = Lq::new(40);
    noisy.noise_scale = 2.0;
    let cautious = solve(&noisy, &x0, &zeros(40, 1), &Settings::default()).unwrap();
    let energy = |s: &Solution| s.controls.iter().map(|u| u[0] * u[0]).sum::<f64>();
    assert!(
        energy(&cautious) < energy(&plain),
        "{} vs {}",
        energy(&cautious),
        energy(&plain)
    );
}

#[test]
fn control_limits_hold_and_cost_no_more_than_clipping() {
    let mut p = Lq::new(60);
    p.limit = Some(2.0);
    let x0 = DVector::from_vec(vec![0.0, 0.0]);
    let s = solve(&p, &x0, &zeros(60, 1), &Settings::default()).unwrap();
    assert!(s.controls.iter().all(|u| u[0].abs() <= 2.0 + 1e-12));
    assert!(
        s.controls.iter().any(|u| (u[0].abs() - 2.0).abs() < 1e-9),
        "a limit is active"
    );
    // clipping the unconstrained solution is feasible but no better
    let free = solve(&Lq::new(60), &x0, &zeros(60, 1), &Settings::default()).unwrap();
    let clipped: Vec<DVector<f64>> = free
        .controls
        .iter()
        .map(|u| u.map(|v| v.clamp(-2.0, 2.0)))
        .collect();
    let r = rollout(&p, &x0, &clipped, None, &p.control_limits());
    assert!(s.cost <= r.cost + 1e-12, "{} vs {}", s.cost, r.cost);
}

/// A torque-limited pendulum swinging up, with finite-difference derivatives.
struct Pendulum;

impl Problem for Pendulum {
    fn state_dim(&self) -> usize {
        2
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn horizon(&self) -> usize {
        100
    }
    fn dynamics(&self, _t: usize, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        let dt = 0.02;
        let acc = -9.81 * x[0].sin() - 0.1 * x[1] + u[0];
        DVector::from_vec(vec![x[0] + dt * x[1], x[1] + dt * acc])
    }
    fn cost(&self, _t: usize, _x: &DVector<f64>, u: &DVector<f64>) -> f64 {
        1e-3 * u[0] * u[0]
    }
    fn final_cost(&self, x: &DVector<f64>) -> f64 {
        1000.0 * ((x[0] - std::f64::consts::PI).powi(2) + 0.1 * x[1] * x[1])
    }
}

#[test]
fn a_nonlinear_pendulum_swings_up_and_the_cost_falls_every_iteration() {
    let x0 = DVector::from_vec(vec![0.0, 0.0]);
    let s = solve(&Pendulum, &x0, &zeros(100, 1), &Settings::default()).unwrap();
    let end = s.states.last().unwrap();
    assert!((end[0] - std::f64::consts::PI).abs() < 0.05, "{end}");
    let costs: Vec<f64> = s
        .history
        .iter()
        .filter(|i| i.alpha > 0.0)
        .map(|i| i.cost)
        .collect();
    assert!(costs.windows(2).all(|w| w[1] <= w[0]));
    assert_ne!(s.status, Status::MaxIterations);
    // finite-difference Jacobians against the analytic ones
    let (fx, fu) =
        Pendulum.dynamics_jacobians(0, &x0.add_scalar(0.3), &DVector::from_element(1, 0.5));
    let want_fx =
        DMatrix::from_row_slice(2, 2, &[1.0, 0.02, -0.02 * 9.81 * 0.3f64.cos(), 1.0 - 0.002]);
    assert!((fx - want_fx).amax() < 1e-7);
    assert!((fu[(1, 0)] - 0.02).abs() < 1e-9);
}

/// Concave in u: no minimum exists.
struct Concave;

impl Problem for Concave {
    fn state_dim(&self) -> usize {
        1
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn horizon(&self) -> usize {
        5
    }
    fn dynamics(&self, _t: usize, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        x + u
    }
    fn cost(&self, _t: usize, _x: &DVector<f64>, u: &DVector<f64>) -> f64 {
        -u[0] * u[0] - 1e12 * u[0] * u[0]
    }
    fn final_cost(&self, _x: &DVector<f64>) -> f64 {
        0.0
    }
}

#[test]
fn ill_conditioned_problems_and_bad_inputs_are_errors() {
    let x0 = DVector::from_element(1, 0.0);
    match solve(&Concave, &x0, &zeros(5, 1), &Settings::default()) {
        Err(IlqgError::IllConditioned { step, .. }) => assert!(step < 5),
        other => panic!("{other:?}"),
    }
    let e = solve(
        &Concave,
        &DVector::zeros(3),
        &zeros(5, 1),
        &Settings::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("x0"), "{e}");
    let e = solve(&Concave, &x0, &zeros(4, 1), &Settings::default()).unwrap_err();
    assert!(e.to_string().contains("initial controls"), "{e}");
}
