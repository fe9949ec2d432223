//! The moment arm of a cylinder mounted between two pivots (PARAMETERS.md §1): base pivot at
//! distance `a` from the joint axis on one link, rod-end pivot at distance `b` on the other,
//! `φ(θ) = φ0 + sθ` the angle between them, `s = +1`, or `s = −1` for a cylinder mounted on the
//! other side of the joint (extending it then turns the joint negatively). The cylinder length
//! is `L(θ) = √(a² + b² − 2ab cos φ)` and the moment arm, the Jacobian of rod extension with
//! respect to the joint angle (seed 5.2: `τ_j = J_jj(θ_j) F_j`), is `J(θ) = s ab sin φ / L`.

use super::PneumaticsError;

/// Linkage geometry.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinkageConfig {
    /// Base pivot distance from the joint axis (m).
    pub base_pivot_m: f64,
    /// Rod-end pivot distance from the joint axis (m).
    pub rod_pivot_m: f64,
    /// Pivot angle φ0 at θ = 0 (rad).
    pub angle_offset_rad: f64,
    /// Mounted on the other side: extending the rod turns the joint negatively (`s = −1`).
    pub reversed: bool,
}

impl Default for LinkageConfig {
    /// The elbow example of PARAMETERS.md §1: a = 25 mm, b = 150 mm, φ0 = 90°.
    fn default() -> Self {
        Self {
            base_pivot_m: 0.025,
            rod_pivot_m: 0.150,
            angle_offset_rad: std::f64::consts::FRAC_PI_2,
            reversed: false,
        }
    }
}

impl LinkageConfig {
    /// `s` of the module docs.
    #[inline]
    pub fn direction(&self) -> f64 {
        if self.reversed {
            -1.0
        } else {
            1.0
        }
    }

    /// The pivot angle φ(θ).
    #[inline]
    pub fn pivot_angle(&self, theta: f64) -> f64 {
        self.angle_offset_rad + self.direction() * theta
    }

    /// Checks that the pivots are positive and that φ stays inside (0, π) over the joint
    /// range `[lo, hi]` (the moment arm vanishes at 0 and π).
    pub fn validate(&self, what: &str, lo: f64, hi: f64) -> Result<(), PneumaticsError> {
        for (field, value) in [
            ("base_pivot_m", self.base_pivot_m),
            ("rod_pivot_m", self.rod_pivot_m),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(PneumaticsError::InvalidConfig {
                    what: what.to_string(),
                    field,
                    value,
                    rule: "must be positive",
                });
            }
        }
        let (a, b) = (self.pivot_angle(lo), self.pivot_angle(hi));
        let (phi_lo, phi_hi) = (a.min(b), a.max(b));
        if !(phi_lo > 0.05 && phi_hi < std::f64::consts::PI - 0.05) {
            return Err(PneumaticsError::InvalidConfig {
                what: what.to_string(),
                field: "angle_offset_rad",
                value: self.angle_offset_rad,
                rule: "the pivot angle φ0 ± θ must stay inside (0, π) over the joint range",
            });
        }
        Ok(())
    }

    /// `(L(θ), J(θ))` with one `sin_cos`.
    #[inline]
    pub fn length_and_arm(&self, theta: f64) -> (f64, f64) {
        let (a, b) = (self.base_pivot_m, self.rod_pivot_m);
        let (s, c) = self.pivot_angle(theta).sin_cos();
        let length = (a * a + b * b - 2.0 * a * b * c).sqrt();
        (length, self.direction() * a * b * s / length)
    }

    /// Cylinder length L(θ) between the pivots (m).
    #[inline]
    pub fn length(&self, theta: f64) -> f64 {
        let (a, b) = (self.base_pivot_m, self.rod_pivot_m);
        (a * a + b * b - 2.0 * a * b * self.pivot_angle(theta).cos()).sqrt()
    }

    /// Moment arm J(θ) = dL/dθ (m).
    #[inline]
    pub fn moment_arm(&self, theta: f64) -> f64 {
        let (a, b) = (self.base_pivot_m, self.rod_pivot_m);
        self.direction() * a * b * self.pivot_angle(theta).sin() / self.length(theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moment_arm_is_the_derivative_of_length_and_matches_the_table() {
        let l = LinkageConfig::default();
        let r = LinkageConfig {
            reversed: true,
            ..l
        };
        for link in [l, r] {
            for theta in [-1.0, -0.3, 0.0, 0.4, 1.0] {
                let h = 1e-6;
                let fd = (link.length(theta + h) - link.length(theta - h)) / (2.0 * h);
                assert!((fd - link.moment_arm(theta)).abs() < 1e-9);
            }
        }
        assert!(r.moment_arm(0.2) < 0.0);
        // PARAMETERS.md: J = 24.7 mm at φ = 90°, 14.5 mm at 30°.
        assert!((l.moment_arm(0.0) - 0.0247).abs() < 1e-4);
        let at30 = l.moment_arm(30f64.to_radians() - std::f64::consts::FRAC_PI_2);
        assert!((at30 - 0.0145).abs() < 2e-4, "{at30}");
    }
}
