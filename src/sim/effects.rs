//! Effects of the real robot that a parametric rigid-body model leaves out, each documented
//! and switchable (seed 5.2.2: they are why the physics model reaches r = 0.91 while a learned
//! model reaches 0.97):
//!
//! - seal friction of the cylinders (in [`crate::pneumatics::friction`]);
//! - hoses and cables as springs across joints: a hose spanning joints `j` with coefficients
//!   `c_j` stores `½ k (Σ c_j θ_j − rest)²`, so it couples the joints it spans;
//! - soft joint limits: a stiff spring-damper once a joint passes its range;
//! - sensor calibration offsets (in [`super::sensors`]).

use super::SimError;

/// A hose or cable bundle spanning one or more joints.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hose {
    /// Joint names it spans.
    pub joints: Vec<String>,
    /// Coefficient of each joint angle in its stretch.
    pub coefficients: Vec<f64>,
    /// Stiffness k (N·m/rad).
    pub stiffness_nm_per_rad: f64,
    /// Stretch at rest (rad).
    #[serde(default)]
    pub rest_rad: f64,
}

/// A hose resolved to joint indices.
#[derive(Debug, Clone, PartialEq)]
pub struct HoseSpring {
    joints: Vec<(usize, f64)>,
    stiffness: f64,
    rest: f64,
}

impl HoseSpring {
    /// Resolves the joint names of `hose` against `names`.
    pub fn new(hose: &Hose, names: &[String]) -> Result<Self, SimError> {
        if hose.joints.len() != hose.coefficients.len() || hose.joints.is_empty() {
            return Err(SimError::Config {
                what: format!("hose over {:?}", hose.joints),
                reason: "needs one coefficient per joint and at least one joint".into(),
            });
        }
        if !(hose.stiffness_nm_per_rad.is_finite() && hose.stiffness_nm_per_rad >= 0.0) {
            return Err(SimError::Config {
                what: format!("hose over {:?}", hose.joints),
                reason: format!("stiffness {} must be ≥ 0", hose.stiffness_nm_per_rad),
            });
        }
        let mut joints = Vec::new();
        for (name, c) in hose.joints.iter().zip(&hose.coefficients) {
            let i = names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| SimError::Config {
                    what: "hose".into(),
                    reason: format!("unknown joint {name:?}"),
                })?;
            joints.push((i, *c));
        }
        Ok(Self {
            joints,
            stiffness: hose.stiffness_nm_per_rad,
            rest: hose.rest_rad,
        })
    }

    /// Adds the hose's joint torques at configuration `q` to `tau`.
    pub fn add_torques(&self, q: &[f64], tau: &mut [f64]) {
        let stretch: f64 = self.joints.iter().map(|&(i, c)| c * q[i]).sum::<f64>() - self.rest;
        for &(i, c) in &self.joints {
            tau[i] -= self.stiffness * stretch * c;
        }
    }
}

/// Soft joint limits: `τ = −k·e − c·θ̇` while the joint is `e` past a limit and moving outwards.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SoftLimits {
    /// Stiffness (N·m/rad).
    pub stiffness_nm_per_rad: f64,
    /// Damping (N·m·s/rad), applied only while outside the range.
    pub damping_nms_per_rad: f64,
}

impl Default for SoftLimits {
    fn default() -> Self {
        Self {
            stiffness_nm_per_rad: 40.0,
            damping_nms_per_rad: 0.5,
        }
    }
}

impl SoftLimits {
    /// `−∂τ/∂θ̇` of the limit torque (N·m·s/rad).
    #[inline]
    pub fn damping_at(&self, theta: f64, rate: f64, (lo, hi): (f64, f64)) -> f64 {
        if (theta < lo && rate < 0.0) || (theta > hi && rate > 0.0) {
            self.damping_nms_per_rad
        } else {
            0.0
        }
    }

    /// The limit torque for a joint at `theta`, rate `rate`, range `[lo, hi]`.
    #[inline]
    pub fn torque(&self, theta: f64, rate: f64, (lo, hi): (f64, f64)) -> f64 {
        if theta < lo {
            self.stiffness_nm_per_rad * (lo - theta) - self.damping_nms_per_rad * rate.min(0.0)
        } else if theta > hi {
            -self.stiffness_nm_per_rad * (theta - hi) - self.damping_nms_per_rad * rate.max(0.0)
        } else {
            0.0
        }
    }
}
