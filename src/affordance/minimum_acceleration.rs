//! Minimum angular acceleration trajectories (seed 4.3.2, after Ben-Itzhak & Karniel 2008),
//! planned per joint in joint space: `Σ_i ∫ θ̈_i² dt` decouples across joints, so a multi-joint
//! plan is one scalar plan per joint with a common duration.
//!
//! - [`Cubic`]: the unconstrained minimiser (Euler-Poisson, `θ⁗ = 0`) with position and velocity
//!   fixed at both ends. It is the plan the model-predictive controller re-solves every control
//!   period from the measured state (where the acceleration is the free control), and the
//!   hammering and tapping swings of Simulations III-IV, which end at a required velocity.
//! - [`BoundedJerk`]: Ben-Itzhak & Karniel's rest-to-rest minimiser with `θ, θ̇, θ̈` fixed at both
//!   ends and the jerk bounded, `|u| ≤ J`: by Pontryagin's principle the jerk is piecewise
//!   constant in three phases, `+J` on `[0, t₁]`, `−j` on `[t₁, T − t₁]`, `+J` on `[T − t₁, T]`,
//!   with `t₁ = T/2 − √(T²/4 − 6Δ/(J T))` and `j = 2J t₁ / (T − 2t₁)`; it exists iff
//!   `J ≥ 32 Δ / T³` (pure bang-bang there, `t₁ = T/4`) and tends to the cubic as `J → ∞`.
//!   The reach that brings the arm out to the holding posture follows it.

/// Position, velocity and acceleration of one joint at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState {
    /// Angle (rad).
    pub position: f64,
    /// Angular velocity (rad/s).
    pub velocity: f64,
    /// Angular acceleration (rad/s²).
    pub acceleration: f64,
}

/// The minimum-acceleration cubic from `(θ₀, θ̇₀)` to `(θ₁, θ̇₁)` in `T` seconds:
/// `θ(t) = θ₀ + θ̇₀ t + c₂ t² + c₃ t³`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cubic {
    c0: f64,
    c1: f64,
    c2: f64,
    c3: f64,
    duration: f64,
}

impl Cubic {
    /// Plans from `(start, start_velocity)` to `(end, end_velocity)` over `duration` (> 0) s.
    pub fn new(
        start: f64,
        start_velocity: f64,
        end: f64,
        end_velocity: f64,
        duration: f64,
    ) -> Self {
        let t = duration;
        let delta = end - start;
        Self {
            c0: start,
            c1: start_velocity,
            c2: (3.0 * delta - (2.0 * start_velocity + end_velocity) * t) / (t * t),
            c3: (-2.0 * delta + (start_velocity + end_velocity) * t) / (t * t * t),
            duration,
        }
    }

    /// The planned acceleration at the start, `2 c₂ = 6Δ/T² − (4θ̇₀ + 2θ̇₁)/T`: the control a
    /// receding-horizon planner applies.
    pub fn initial_acceleration(&self) -> f64 {
        2.0 * self.c2
    }

    /// The state at time `t`, clamped to `[0, T]`.
    pub fn at(&self, t: f64) -> JointState {
        let t = t.clamp(0.0, self.duration);
        JointState {
            position: self.c0 + t * (self.c1 + t * (self.c2 + t * self.c3)),
            velocity: self.c1 + t * (2.0 * self.c2 + 3.0 * t * self.c3),
            acceleration: 2.0 * self.c2 + 6.0 * self.c3 * t,
        }
    }

    /// `∫₀ᵀ θ̈² dt`, the criterion it minimises.
    pub fn squared_acceleration(&self) -> f64 {
        // θ̈ = 2c₂ + 6c₃t is linear: ∫ (a + b t)² = a² T + a b T² + b² T³ / 3.
        let (a, b, t) = (2.0 * self.c2, 6.0 * self.c3, self.duration);
        a * a * t + a * b * t * t + b * b * t * t * t / 3.0
    }
}

/// Why a bounded-jerk plan does not exist.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The duration is not positive and finite.
    #[error("duration {0} s must be positive and finite")]
    Duration(f64),
    /// The jerk bound is too small to cover the distance in time.
    #[error("jerk bound {jerk} rad/s³ is below 32 Δ / T³ = {needed} rad/s³ for Δ = {delta} rad in {duration} s")]
    JerkTooSmall {
        /// The bound asked for.
        jerk: f64,
        /// The least feasible bound.
        needed: f64,
        /// The distance.
        delta: f64,
        /// The duration.
        duration: f64,
    },
}

/// Ben-Itzhak & Karniel's rest-to-rest minimum-acceleration motion with bounded jerk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundedJerk {
    start: f64,
    /// `+J` in the direction of motion (rad/s³, signed).
    outer_jerk: f64,
    /// `−j` in the middle phase (signed).
    middle_jerk: f64,
    switch: f64,
    duration: f64,
}

impl BoundedJerk {
    /// The least jerk bound for which a plan over `delta` in `duration` exists: `32|Δ|/T³`.
    pub fn least_jerk(delta: f64, duration: f64) -> f64 {
        32.0 * delta.abs() / duration.powi(3)
    }

    /// Plans the motion from rest at `start` to rest at `end` in `duration` s with `|u| ≤ jerk`.
    pub fn new(start: f64, end: f64, duration: f64, jerk: f64) -> Result<Self, PlanError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(PlanError::Duration(duration));
        }
        let delta = end - start;
        let needed = Self::least_jerk(delta, duration);
        if delta == 0.0 {
            return Ok(Self {
                start,
                outer_jerk: 0.0,
                middle_jerk: 0.0,
                switch: duration / 4.0,
                duration,
            });
        }
        // A relative tolerance lets the bang-bang limit itself through rounding.
        if !(jerk.is_finite() && jerk >= needed * (1.0 - 1e-12)) {
            return Err(PlanError::JerkTooSmall {
                jerk,
                needed,
                delta,
                duration,
            });
        }
        let (t, d) = (duration, delta.abs());
        let radicand = (t * t / 4.0 - 6.0 * d / (jerk * t)).max(0.0);
        let t1 = t / 2.0 - radicand.sqrt();
        let j = 2.0 * jerk * t1 / (t - 2.0 * t1);
        let sign = delta.signum();
        Ok(Self {
            start,
            outer_jerk: sign * jerk,
            middle_jerk: -sign * j,
            switch: t1,
            duration,
        })
    }

    /// The first switching time `t₁` (s).
    pub fn switch_time(&self) -> f64 {
        self.switch
    }

    /// The magnitude of the middle phase's jerk `j` (rad/s³).
    pub fn middle_jerk(&self) -> f64 {
        self.middle_jerk.abs()
    }

    /// The state at time `t`, clamped to `[0, T]`: the phases integrated in closed form.
    pub fn at(&self, t: f64) -> JointState {
        let t = t.clamp(0.0, self.duration);
        let phases = [
            (self.switch, self.outer_jerk),
            (self.duration - 2.0 * self.switch, self.middle_jerk),
            (self.switch, self.outer_jerk),
        ];
        let (mut p, mut v, mut a) = (self.start, 0.0, 0.0);
        let mut left = t;
        for (length, jerk) in phases {
            let h = left.min(length);
            p += h * (v + h * (a / 2.0 + h * jerk / 6.0));
            v += h * (a + h * jerk / 2.0);
            a += h * jerk;
            left -= h;
            if left <= 0.0 {
                break;
            }
        }
        JointState {
            position: p,
            velocity: v,
            acceleration: a,
        }
    }
}

/// A multi-joint rest-to-rest reach: one [`BoundedJerk`] per joint with a common duration and
/// each joint's jerk bound `factor · 32|Δ_i|/T³` (`factor ≥ 1`).
#[derive(Debug, Clone, PartialEq)]
pub struct Reach {
    joints: Vec<BoundedJerk>,
}

impl Reach {
    /// Plans from `start` to `end` (same lengths) in `duration` s.
    pub fn new(start: &[f64], end: &[f64], duration: f64, factor: f64) -> Result<Self, PlanError> {
        let joints = start
            .iter()
            .zip(end)
            .map(|(&a, &b)| {
                BoundedJerk::new(
                    a,
                    b,
                    duration,
                    factor.max(1.0) * BoundedJerk::least_jerk(b - a, duration),
                )
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { joints })
    }

    /// Positions and velocities of every joint at `t`.
    pub fn at(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        self.joints
            .iter()
            .map(|j| {
                let s = j.at(t);
                (s.position, s.velocity)
            })
            .unzip()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cubic_meets_its_boundary_conditions() {
        let c = Cubic::new(0.3, -0.5, -0.2, 1.5, 0.4);
        let (a, b) = (c.at(0.0), c.at(0.4));
        assert!((a.position - 0.3).abs() < 1e-12 && (a.velocity + 0.5).abs() < 1e-12);
        assert!((b.position + 0.2).abs() < 1e-12 && (b.velocity - 1.5).abs() < 1e-12);
        assert!((c.initial_acceleration() - a.acceleration).abs() < 1e-12);
    }

    #[test]
    fn the_cubic_has_less_squared_acceleration_than_a_quintic_with_the_same_ends() {
        // Rest to rest over 1: the minimum-jerk quintic has ∫θ̈² = 120/7 ≈ 17.1, the cubic 12.
        let c = Cubic::new(0.0, 0.0, 1.0, 0.0, 1.0);
        assert!((c.squared_acceleration() - 12.0).abs() < 1e-9);
        let n = 20_000;
        let quintic: f64 = (0..n)
            .map(|k| {
                let s = (k as f64 + 0.5) / n as f64;
                let acc = 60.0 * s - 180.0 * s * s + 120.0 * s * s * s;
                acc * acc / n as f64
            })
            .sum();
        assert!((quintic - 120.0 / 7.0).abs() < 1e-3 && quintic > c.squared_acceleration());
    }

    #[test]
    fn bounded_jerk_goes_rest_to_rest_and_tends_to_the_cubic() {
        let (delta, t) = (0.8, 0.5);
        for factor in [1.0, 1.5, 4.0, 1e4] {
            let plan = BoundedJerk::new(
                0.1,
                0.1 + delta,
                t,
                factor * BoundedJerk::least_jerk(delta, t),
            )
            .unwrap();
            let end = plan.at(t);
            assert!(
                (end.position - (0.1 + delta)).abs() < 1e-9,
                "{factor}: {end:?}"
            );
            assert!(end.velocity.abs() < 1e-9 && end.acceleration.abs() < 1e-9);
            assert!(
                plan.middle_jerk() <= factor * BoundedJerk::least_jerk(delta, t) * (1.0 + 1e-9)
            );
        }
        // bang-bang at the least bound: t1 = T/4, peak speed 2Δ/T, peak acceleration 8Δ/T²
        let bang = BoundedJerk::new(0.0, delta, t, BoundedJerk::least_jerk(delta, t)).unwrap();
        assert!((bang.switch_time() - t / 4.0).abs() < 1e-9);
        assert!((bang.at(t / 2.0).velocity - 2.0 * delta / t).abs() < 1e-9);
        assert!((bang.at(t / 4.0).acceleration - 8.0 * delta / (t * t)).abs() < 1e-9);
        // a huge bound: the middle jerk tends to the cubic's 12Δ/T³
        let smooth =
            BoundedJerk::new(0.0, delta, t, 1e6 * BoundedJerk::least_jerk(delta, t)).unwrap();
        assert!((smooth.middle_jerk() / (12.0 * delta / t.powi(3)) - 1.0).abs() < 1e-3);
        // downward motions mirror
        let down =
            BoundedJerk::new(0.0, -delta, t, 2.0 * BoundedJerk::least_jerk(delta, t)).unwrap();
        assert!((down.at(t).position + delta).abs() < 1e-9 && down.at(0.1).velocity < 0.0);
    }

    #[test]
    fn too_little_jerk_or_time_is_an_error() {
        assert!(matches!(
            BoundedJerk::new(0.0, 1.0, 0.5, 10.0),
            Err(PlanError::JerkTooSmall { .. })
        ));
        assert!(matches!(
            BoundedJerk::new(0.0, 1.0, 0.0, 1e9),
            Err(PlanError::Duration(_))
        ));
        let still = BoundedJerk::new(0.4, 0.4, 1.0, 0.0).unwrap();
        assert_eq!(still.at(0.5).position, 0.4);
    }
}
