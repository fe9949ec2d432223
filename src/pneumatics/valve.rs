//! A proportional 3-way valve feeding one chamber (seed 5.1, Figure 5.3): a command voltage
//! 0-10 V sets the port areas to supply and to atmosphere. 0 V: atmosphere fully open; 5 V:
//! both ports nearly closed (leakage only); 10 V: supply fully open. Between, the areas ramp
//! linearly outside a dead band around 5 V (PARAMETERS.md §2). The spool follows the command
//! with a first-order lag.

use super::PneumaticsError;

/// Valve geometry and dynamics.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ValveConfig {
    /// Effective area (discharge coefficient included) of a fully open port (m²).
    pub max_area_m2: f64,
    /// Leakage area of a closed port, as a fraction of `max_area_m2`.
    pub leak_fraction: f64,
    /// Half-width of the dead band around 5 V (V).
    pub dead_band_volts: f64,
    /// Time constant of the spool (s); 0 for an ideal valve.
    pub time_constant_secs: f64,
}

impl Default for ValveConfig {
    /// The Diego-class default of PARAMETERS.md §2: C·d·A = 2.0 mm², 1 % leakage, ±0.2 V dead
    /// band, τ_v = 3 ms.
    fn default() -> Self {
        Self {
            max_area_m2: 2.0e-6,
            leak_fraction: 0.01,
            dead_band_volts: 0.2,
            time_constant_secs: 0.003,
        }
    }
}

/// Port areas of one valve at one spool position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PortAreas {
    /// Area open to the supply (m²).
    pub supply_m2: f64,
    /// Area open to atmosphere (m²).
    pub exhaust_m2: f64,
}

impl ValveConfig {
    /// Checks the configuration; `what` names the valve in the error.
    pub fn validate(&self, what: &str) -> Result<(), PneumaticsError> {
        let bad = |field: &'static str, value: f64, rule: &'static str| {
            Err(PneumaticsError::InvalidConfig {
                what: what.to_string(),
                field,
                value,
                rule,
            })
        };
        if !(self.max_area_m2.is_finite() && self.max_area_m2 > 0.0) {
            return bad("max_area_m2", self.max_area_m2, "must be positive");
        }
        if !(0.0..1.0).contains(&self.leak_fraction) {
            return bad("leak_fraction", self.leak_fraction, "must be in [0, 1)");
        }
        if !(0.0..5.0).contains(&self.dead_band_volts) {
            return bad(
                "dead_band_volts",
                self.dead_band_volts,
                "must be in [0, 5) V",
            );
        }
        if !(self.time_constant_secs.is_finite() && self.time_constant_secs >= 0.0) {
            return bad("time_constant_secs", self.time_constant_secs, "must be ≥ 0");
        }
        Ok(())
    }

    /// Port areas at spool position `volts` (the ideal curve of Figure 5.3, clamped to 0-10 V).
    #[inline]
    pub fn port_areas(&self, volts: f64) -> PortAreas {
        let v = volts.clamp(0.0, 10.0);
        let span = 5.0 - self.dead_band_volts;
        let leak = self.max_area_m2 * self.leak_fraction;
        let open = |x: f64| (x / span).clamp(0.0, 1.0) * (self.max_area_m2 - leak);
        PortAreas {
            supply_m2: leak + open(v - 5.0 - self.dead_band_volts),
            exhaust_m2: leak + open(5.0 - self.dead_band_volts - v),
        }
    }

    /// The spool position after `dt` seconds of following `command_volts` from `spool_volts`
    /// (exact solution of the first-order lag).
    #[inline]
    pub fn advance_spool(&self, spool_volts: f64, command_volts: f64, dt: f64) -> f64 {
        self.follow(spool_volts, command_volts, self.spool_decay(dt))
    }

    /// `exp(−dt/τ_v)`, the fraction of the spool error left after `dt` (0 for an ideal valve).
    #[inline]
    pub fn spool_decay(&self, dt: f64) -> f64 {
        if self.time_constant_secs <= 0.0 {
            0.0
        } else {
            (-dt / self.time_constant_secs).exp()
        }
    }

    /// The spool position after a step whose [`ValveConfig::spool_decay`] is `decay`.
    #[inline]
    pub fn follow(&self, spool_volts: f64, command_volts: f64, decay: f64) -> f64 {
        let target = command_volts.clamp(0.0, 10.0);
        target + (spool_volts - target) * decay
    }
}

/// The single command `u` of (5.3) as the two valve voltages `(u_e, u_f) = (5 + u, 5 − u)`,
/// each clamped to 0-10 V.
#[inline]
pub fn valve_voltages(u: f64) -> (f64, f64) {
    ((5.0 + u).clamp(0.0, 10.0), (5.0 - u).clamp(0.0, 10.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn port_areas_follow_figure_5_3() {
        let v = ValveConfig::default();
        let leak = v.max_area_m2 * v.leak_fraction;
        let at = |u| v.port_areas(u);
        assert_eq!(at(0.0).exhaust_m2, v.max_area_m2);
        assert_eq!(at(0.0).supply_m2, leak);
        assert_eq!(at(5.0).supply_m2, leak);
        assert_eq!(at(5.0).exhaust_m2, leak);
        assert_eq!(at(10.0).supply_m2, v.max_area_m2);
        assert_eq!(at(10.0).exhaust_m2, leak);
        assert!(at(7.5).supply_m2 > leak && at(7.5).supply_m2 < v.max_area_m2);
        assert_eq!(valve_voltages(2.0), (7.0, 3.0));
        assert_eq!(valve_voltages(9.0), (10.0, 0.0));
    }
}
