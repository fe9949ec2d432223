//! Eye-hand coordination (seed 3.3.3, 3.16, Figure 3.6): a rapid reach to a target 25° away
//! within 600 ms. The hand is a point mass driven through a second-order muscle-like filter
//! (Todorov & Jordan 2002; Todorov 2005: m = 1 kg, τ1 = τ2 = 40 ms; PARAMETERS.md §6), its
//! position in degrees of visual angle:
//! `p⁺ = p + dt v`, `v⁺ = v + dt f/m`, `f⁺ = f (1 − dt/τ2) + g dt/τ2`, `g⁺ = g (1 − dt/τ1) + u_h dt/τ1`.
//!
//! The state is the infomax eye's belief `[θ, θ̇, Ẑ, σ_Z]` and the hand's `[p, v, f, g]`; the
//! controls are the eye's and the hand's drives. In the **eye + hand** condition (3.16) the cost
//! after the movement segment is `(p − Ẑ)² + σ_Z`: the hand is rewarded, and the eye only helps
//! by making the target's position known. In the **eyes only** condition it is (3.8) on the eye.

use super::OculomotorError;
use nalgebra::{DMatrix, DVector};

use super::infomax::{InfomaxParams, InfomaxSaccade, SaccadeTask};
use crate::ilqg::{solve, CostDerivatives, IlqgError, NoiseTerm, Problem, Settings, Solution};

/// The hand of the reach.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Hand {
    /// Mass (kg).
    pub mass: f64,
    /// Activation time constant τ1 (s).
    pub tau1: f64,
    /// Force time constant τ2 (s).
    pub tau2: f64,
    /// Control cost of the hand's drive.
    pub q: f64,
}

impl Default for Hand {
    fn default() -> Self {
        Self {
            mass: 1.0,
            tau1: 0.04,
            tau2: 0.04,
            q: 1e-6,
        }
    }
}

/// Which condition of the experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Condition {
    /// The hand's endpoint is rewarded (3.16).
    EyeAndHand,
    /// The eye's endpoint is rewarded (3.8).
    EyesOnly,
}

/// The eye-hand problem.
pub struct EyeHand {
    eye: InfomaxSaccade,
    hand: Hand,
    condition: Condition,
    a_hand: DMatrix<f64>,
    b_hand: DMatrix<f64>,
    dt: f64,
}

impl EyeHand {
    /// The reach of `task` (amplitude, the movement segment and the window) under `params`.
    pub fn new(
        params: InfomaxParams,
        hand: Hand,
        task: SaccadeTask,
        condition: Condition,
    ) -> Result<Self, OculomotorError> {
        for (name, v) in [
            ("hand.mass", hand.mass),
            ("hand.tau1", hand.tau1),
            ("hand.tau2", hand.tau2),
            ("hand.q", hand.q),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(OculomotorError::from(format!(
                    "{name} must be positive, got {v}"
                )));
            }
        }
        if params.drive_limit.is_some() {
            return Err(OculomotorError::Invalid(
                "eye-hand: the drive_limit of the eye is not modelled in the reach; \
                 leave it out of the parameters"
                    .into(),
            ));
        }
        let dt = task.dt;
        let eye = InfomaxSaccade::new(params, task)?;
        let a_hand = DMatrix::from_row_slice(
            4,
            4,
            &[
                1.0,
                dt,
                0.0,
                0.0,
                0.0,
                1.0,
                dt / hand.mass,
                0.0,
                0.0,
                0.0,
                1.0 - dt / hand.tau2,
                dt / hand.tau2,
                0.0,
                0.0,
                0.0,
                1.0 - dt / hand.tau1,
            ],
        );
        let b_hand = DMatrix::from_row_slice(4, 1, &[0.0, 0.0, 0.0, dt / hand.tau1]);
        Ok(Self {
            eye,
            hand,
            condition,
            a_hand,
            b_hand,
            dt,
        })
    }

    /// Eye and hand at rest at 0, the target believed at the amplitude.
    pub fn initial_state(&self) -> DVector<f64> {
        let e = self.eye.initial_state();
        DVector::from_iterator(8, e.iter().copied().chain([0.0; 4]))
    }

    /// Solves from rest (both drives starting at the target).
    pub fn solve(&self, settings: &Settings) -> Result<Solution, IlqgError> {
        let z = self.eye.initial_state()[2];
        let u0 = vec![DVector::from_vec(vec![z, 0.0]); self.horizon()];
        solve(self, &self.initial_state(), &u0, settings)
    }

    fn split(x: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
        (x.rows(0, 4).into_owned(), x.rows(4, 4).into_owned())
    }

    /// The rewarded position (eye or hand) and its index in the state.
    fn rewarded(&self) -> usize {
        match self.condition {
            Condition::EyeAndHand => 4,
            Condition::EyesOnly => 0,
        }
    }

    fn state_cost(&self, x: &DVector<f64>) -> f64 {
        (x[self.rewarded()] - x[2]).powi(2) + x[3]
    }

    fn state_cost_derivatives(&self, x: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
        let r = self.rewarded();
        let e = x[r] - x[2];
        let mut g = DVector::zeros(8);
        let mut h = DMatrix::zeros(8, 8);
        g[r] = 2.0 * e;
        g[2] = -2.0 * e;
        g[3] = 1.0;
        h[(r, r)] = 2.0;
        h[(2, 2)] = 2.0;
        h[(r, 2)] = -2.0;
        h[(2, r)] = -2.0;
        (g, h)
    }

    fn effort(&self, u: &DVector<f64>) -> f64 {
        let q_eye = self.eye_params_q();
        (q_eye * u[0] * u[0] + self.hand.q * u[1] * u[1]) * self.dt
    }

    fn eye_params_q(&self) -> f64 {
        self.eye.params().q
    }
}

impl Problem for EyeHand {
    fn state_dim(&self) -> usize {
        8
    }
    fn control_dim(&self) -> usize {
        2
    }
    fn horizon(&self) -> usize {
        self.eye.horizon()
    }
    fn dynamics(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        let (eye, hand) = Self::split(x);
        let e = self.eye.dynamics(t, &eye, &u.rows(0, 1).into_owned());
        let h = &self.a_hand * hand + &self.b_hand * u[1];
        DVector::from_iterator(8, e.iter().chain(h.iter()).copied())
    }
    fn dynamics_jacobians(
        &self,
        t: usize,
        x: &DVector<f64>,
        u: &DVector<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let (eye, _) = Self::split(x);
        let (efx, efu) = self
            .eye
            .dynamics_jacobians(t, &eye, &u.rows(0, 1).into_owned());
        let mut fx = DMatrix::zeros(8, 8);
        fx.view_mut((0, 0), (4, 4)).copy_from(&efx);
        fx.view_mut((4, 4), (4, 4)).copy_from(&self.a_hand);
        let mut fu = DMatrix::zeros(8, 2);
        fu.view_mut((0, 0), (4, 1)).copy_from(&efu);
        fu.view_mut((4, 1), (4, 1)).copy_from(&self.b_hand);
        (fx, fu)
    }
    fn cost(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> f64 {
        let effort = self.effort(u);
        if t >= self.eye.saccade_steps() {
            effort + self.state_cost(x) * self.dt
        } else {
            effort
        }
    }
    fn final_cost(&self, x: &DVector<f64>) -> f64 {
        self.state_cost(x) * self.dt
    }
    fn cost_derivatives(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> CostDerivatives {
        let (mut lx, mut lxx) = (DVector::zeros(8), DMatrix::zeros(8, 8));
        if t >= self.eye.saccade_steps() {
            let (g, h) = self.state_cost_derivatives(x);
            lx = g * self.dt;
            lxx = h * self.dt;
        }
        let q = [self.eye_params_q(), self.hand.q];
        CostDerivatives {
            lx,
            lu: DVector::from_vec(vec![
                2.0 * q[0] * u[0] * self.dt,
                2.0 * q[1] * u[1] * self.dt,
            ]),
            lxx,
            luu: DMatrix::from_diagonal(&DVector::from_vec(vec![
                2.0 * q[0] * self.dt,
                2.0 * q[1] * self.dt,
            ])),
            lux: DMatrix::zeros(2, 8),
        }
    }
    fn final_cost_derivatives(&self, x: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
        let (g, h) = self.state_cost_derivatives(x);
        (g * self.dt, h * self.dt)
    }
    fn noise(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> Vec<NoiseTerm> {
        let (eye, _) = Self::split(x);
        self.eye
            .noise(t, &eye, &u.rows(0, 1).into_owned())
            .into_iter()
            .map(|n| {
                let mut c = DVector::zeros(8);
                c.rows_mut(0, 4).copy_from(&n.c);
                let mut cu = DMatrix::zeros(8, 2);
                cu.view_mut((0, 0), (4, 1)).copy_from(&n.cu);
                NoiseTerm {
                    c,
                    cx: DMatrix::zeros(8, 8),
                    cu,
                }
            })
            .collect()
    }
}

/// The task of the seed's experiment: 25° within a 600 ms window, the first 250 ms moving.
pub fn reach_task() -> SaccadeTask {
    SaccadeTask {
        amplitude: 25.0,
        duration: 0.25,
        fixation: 0.35,
        ..SaccadeTask::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eye_end(condition: Condition) -> (f64, f64) {
        let p = EyeHand::new(
            InfomaxParams::default(),
            Hand::default(),
            reach_task(),
            condition,
        )
        .unwrap();
        let s = p.solve(&Settings::default()).unwrap();
        let end = s.states.last().unwrap();
        (end[0], end[4])
    }

    #[test]
    fn the_eye_undershoots_more_when_only_the_hand_is_rewarded() {
        let (eye_with_hand, hand) = eye_end(Condition::EyeAndHand);
        let (eye_alone, _) = eye_end(Condition::EyesOnly);
        assert!((hand - 25.0).abs() < 1.0, "the hand reaches: {hand}");
        assert!(
            (eye_alone - 25.0).abs() < 1.0,
            "the eye reaches when rewarded: {eye_alone}"
        );
        assert!(
            25.0 - eye_with_hand > 25.0 - eye_alone,
            "eye endpoint with the hand rewarded {eye_with_hand}, eye rewarded {eye_alone}"
        );
    }

    #[test]
    fn analytic_jacobians_match_finite_differences() {
        let p = EyeHand::new(
            InfomaxParams::default(),
            Hand::default(),
            reach_task(),
            Condition::EyeAndHand,
        )
        .unwrap();
        let x = DVector::from_vec(vec![3.0, 40.0, 24.0, 0.7, 5.0, 20.0, 3.0, 1.0]);
        let u = DVector::from_vec(vec![10.0, 4.0]);
        let (fx, fu) = p.dynamics_jacobians(0, &x, &u);
        let nfx = crate::ilqg::finite_jacobian(|x| p.dynamics(0, x, &u), &x);
        let nfu = crate::ilqg::finite_jacobian(|u| p.dynamics(0, &x, u), &u);
        assert!((fx - nfx).amax() < 1e-6 && (fu - nfu).amax() < 1e-8);
        assert!(
            Hand {
                mass: 0.0,
                ..Hand::default()
            }
            .mass
                == 0.0
        );
        let e = EyeHand::new(
            InfomaxParams::default(),
            Hand {
                mass: 0.0,
                ..Hand::default()
            },
            reach_task(),
            Condition::EyesOnly,
        )
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("hand.mass"), "{e}");
    }
}
