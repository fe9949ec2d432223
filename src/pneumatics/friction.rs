//! Seal friction of a cylinder (PARAMETERS.md §3): Stribeck + Coulomb + viscous,
//! `F_f(v) = [F_c + (F_s − F_c) exp(−(|v|/v_s)²)] · tanh(v/v_ε) + β v`, with the sign function
//! smoothed over `v_ε` so the force is continuous through zero velocity. This is one of the
//! effects a rigid-body parametric model does not capture.

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_is_the_derivative_of_force() {
        let f = FrictionConfig::default();
        for v in [-0.05, -0.004, -0.0005, 0.0, 0.0007, 0.003, 0.02, 0.2] {
            let h = 1e-8;
            let fd = (f.force(v + h) - f.force(v - h)) / (2.0 * h);
            assert!(
                (fd - f.slope(v)).abs() < 1e-4 * (1.0 + fd.abs()),
                "v {v}: {fd} vs {}",
                f.slope(v)
            );
        }
    }
}

/// Friction parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrictionConfig {
    /// Static (breakaway) force F_s (N).
    pub static_n: f64,
    /// Coulomb force F_c (N).
    pub coulomb_n: f64,
    /// Viscous coefficient β (N·s/m).
    pub viscous_ns_per_m: f64,
    /// Stribeck velocity v_s (m/s).
    pub stribeck_velocity: f64,
    /// Smoothing velocity v_ε of the sign function (m/s).
    pub smoothing_velocity: f64,
}

impl Default for FrictionConfig {
    /// The Ø16 default of PARAMETERS.md §3: F_s 8 N, F_c 5 N, β 30 N·s/m, v_s 0.01 m/s.
    fn default() -> Self {
        Self {
            static_n: 8.0,
            coulomb_n: 5.0,
            viscous_ns_per_m: 30.0,
            stribeck_velocity: 0.01,
            smoothing_velocity: 0.001,
        }
    }
}

impl FrictionConfig {
    /// Friction force (N) opposing rod velocity `v` (m/s): positive for positive `v`.
    #[inline]
    pub fn force(&self, v: f64) -> f64 {
        let stribeck = (-(v / self.stribeck_velocity).powi(2)).exp();
        let magnitude = self.coulomb_n + (self.static_n - self.coulomb_n) * stribeck;
        magnitude * (v / self.smoothing_velocity).tanh() + self.viscous_ns_per_m * v
    }

    /// `dF_f/dv` (N·s/m), the friction's local viscous slope.
    #[inline]
    pub fn slope(&self, v: f64) -> f64 {
        let x = v / self.stribeck_velocity;
        let stribeck = (-x * x).exp();
        let magnitude = self.coulomb_n + (self.static_n - self.coulomb_n) * stribeck;
        let magnitude_slope = (self.static_n - self.coulomb_n)
            * stribeck
            * (-2.0 * v / self.stribeck_velocity.powi(2));
        let t = (v / self.smoothing_velocity).tanh();
        magnitude_slope * t
            + magnitude * (1.0 - t * t) / self.smoothing_velocity
            + self.viscous_ns_per_m
    }
}
