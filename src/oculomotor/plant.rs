//! The second-order eye plant (3.1)-(3.2) and a quadratic saccade problem on it.

use nalgebra::{DMatrix, DVector};

use crate::ilqg::{CostDerivatives, Problem};

/// The linear eye plant `ẋ = A x + B u`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EyePlant {
    /// Slow time constant τ1 (s).
    pub tau1: f64,
    /// Fast time constant τ2 (s).
    pub tau2: f64,
}

impl Default for EyePlant {
    /// τ1 = 224 ms, τ2 = 13 ms (Robinson's plant in Harris & Wolpert 1998).
    fn default() -> Self {
        Self {
            tau1: 0.224,
            tau2: 0.013,
        }
    }
}

impl EyePlant {
    /// `A` of the continuous plant.
    pub fn a(&self) -> DMatrix<f64> {
        let k = self.tau1 * self.tau2;
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0 / k, -(self.tau1 + self.tau2) / k])
    }

    /// `B` of the continuous plant.
    pub fn b(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / (self.tau1 * self.tau2)])
    }

    /// `(I + dt A, dt B)`: the explicit-Euler step.
    pub fn discrete(&self, dt: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        (DMatrix::identity(2, 2) + self.a() * dt, self.b() * dt)
    }
}

/// A saccade to `target` (rad) as a quadratic problem: control effort `½ r u²` throughout,
/// `½ (w_p (θ − target)² + w_v θ̇²)` from `hold_from` steps on, and `w_terminal` times that at
/// the end. The problem of `benches/peers/ilqr_eye_numpy.py`.
#[derive(Debug, Clone)]
pub struct SaccadeLq {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    /// Steps.
    pub steps: usize,
    /// Target (rad).
    pub target: f64,
    /// Control weight.
    pub r: f64,
    /// Position weight.
    pub wp: f64,
    /// Velocity weight.
    pub wv: f64,
    /// First step with the position and velocity cost.
    pub hold_from: usize,
    /// Final-cost multiplier.
    pub w_terminal: f64,
}

impl SaccadeLq {
    /// A saccade on `plant` stepped every `dt` s for `steps` steps to `target`, with the given
    /// weights; the hold cost applies from step `hold_from`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        plant: &EyePlant,
        dt: f64,
        steps: usize,
        target: f64,
        r: f64,
        wp: f64,
        wv: f64,
        hold_from: usize,
        w_terminal: f64,
    ) -> Self {
        let (a, b) = plant.discrete(dt);
        Self {
            a,
            b,
            steps,
            target,
            r,
            wp,
            wv,
            hold_from,
            w_terminal,
        }
    }

    /// The discrete input matrix `dt B`.
    pub fn input_matrix(&self) -> &DMatrix<f64> {
        &self.b
    }

    /// The peer's problem: 300 steps of 1 ms to 10°, r = 1e-4, w_p = 1, w_v = 1e-3, the hold
    /// from 50 ms, terminal weight 10.
    pub fn peer() -> Self {
        let (a, b) = EyePlant::default().discrete(1e-3);
        Self {
            a,
            b,
            steps: 300,
            target: 10f64.to_radians(),
            r: 1e-4,
            wp: 1.0,
            wv: 1e-3,
            hold_from: 50,
            w_terminal: 10.0,
        }
    }

    fn weights(&self, w: f64) -> DMatrix<f64> {
        DMatrix::from_diagonal(&DVector::from_vec(vec![self.wp * w, self.wv * w]))
    }

    fn error(&self, x: &DVector<f64>) -> DVector<f64> {
        DVector::from_vec(vec![x[0] - self.target, x[1]])
    }

    fn hold(&self, t: usize) -> f64 {
        if t >= self.hold_from {
            1.0
        } else {
            0.0
        }
    }
}

impl Problem for SaccadeLq {
    fn state_dim(&self) -> usize {
        2
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn horizon(&self) -> usize {
        self.steps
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
    fn cost(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> f64 {
        let e = self.error(x);
        0.5 * self.r * u[0] * u[0] + 0.5 * e.dot(&(self.weights(self.hold(t)) * &e))
    }
    fn final_cost(&self, x: &DVector<f64>) -> f64 {
        let e = self.error(x);
        0.5 * e.dot(&(self.weights(self.w_terminal) * &e))
    }
    fn cost_derivatives(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> CostDerivatives {
        let w = self.weights(self.hold(t));
        CostDerivatives {
            lx: &w * self.error(x),
            lu: DVector::from_element(1, self.r * u[0]),
            lxx: w,
            luu: DMatrix::from_element(1, 1, self.r),
            lux: DMatrix::zeros(1, 2),
        }
    }
    fn final_cost_derivatives(&self, x: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
        let w = self.weights(self.w_terminal);
        (&w * self.error(x), w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ilqg::{solve, Settings};

    #[test]
    fn the_plant_has_unit_static_gain_and_its_time_constants() {
        let p = EyePlant::default();
        // steady state of ẋ = A x + B u with u = 1: θ = 1
        let x = -p.a().try_inverse().unwrap() * p.b();
        assert!((x[(0, 0)] - 1.0).abs() < 1e-12 && x[(1, 0)].abs() < 1e-12);
        // the eigenvalues are −1/τ1 and −1/τ2
        let mut ev: Vec<f64> = p.a().complex_eigenvalues().iter().map(|c| c.re).collect();
        ev.sort_by(f64::total_cmp);
        assert!((ev[0] + 1.0 / 0.013).abs() < 1e-6 && (ev[1] + 1.0 / 0.224).abs() < 1e-6);
    }

    #[test]
    fn the_peer_saccade_matches_the_numpy_solution() {
        // benches/peers/ilqr_eye_numpy.py: final cost 0.0036341862894522714, end at 9.9934°,
        // peak velocity 278.19 °/s, 2 iterations
        let p = SaccadeLq::peer();
        let u0 = vec![DVector::zeros(1); p.steps];
        let s = solve(&p, &DVector::zeros(2), &u0, &Settings::default()).unwrap();
        assert!(
            (s.cost - 0.003_634_186_289_452_271_4).abs() < 1e-12,
            "{}",
            s.cost
        );
        let end = s.states.last().unwrap()[0].to_degrees();
        assert!((end - 9.993_421).abs() < 1e-5, "{end}");
        let peak = s
            .states
            .iter()
            .map(|x| x[1].to_degrees())
            .fold(0.0, f64::max);
        assert!((peak - 278.193).abs() < 1e-2, "{peak}");
        assert!(s.history.len() <= 2);
    }
}
