//! The gains of a joint's cascaded PID (seed 5.2.1, Figure 5.5), as a robot's description
//! gives them (`[[joint]] pid` of an arm file) and the controller (`control::CascadedPid`)
//! runs them.

use serde::{Deserialize, Serialize};

/// Gains of one joint's cascade (volts in, volts out).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PidGains {
    /// k_p: desired pressure difference per volt of potentiometer error.
    pub kp: f64,
    /// k_i (per second).
    pub ki: f64,
    /// k_d (seconds).
    pub kd: f64,
    /// k_u: valve command per volt of pressure-difference error.
    pub ku: f64,
    /// Bound on |k_i ∫ε| (V), an anti-windup clamp.
    pub integral_limit_volts: f64,
}

impl Default for PidGains {
    fn default() -> Self {
        Self {
            kp: 4.0,
            ki: 2.0,
            kd: 0.1,
            ku: 6.0,
            integral_limit_volts: 1.5,
        }
    }
}
