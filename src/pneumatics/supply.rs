//! The two constant pressure sources every valve connects a chamber to: the compressor supply
//! and the atmosphere (seed 5.1). Pressures are absolute.

use super::PneumaticsError;

/// Supply and atmosphere.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupplyConfig {
    /// Supply pressure, absolute (Pa).
    pub supply_pa: f64,
    /// Atmospheric pressure, absolute (Pa).
    pub atmosphere_pa: f64,
}

impl Default for SupplyConfig {
    /// 0.6 MPa gauge supply (the figure; PARAMETERS.md gives 0.4-0.7 MPa gauge) and
    /// standard atmosphere 101.325 kPa.
    fn default() -> Self {
        Self {
            supply_pa: 101_325.0 + 600_000.0,
            atmosphere_pa: 101_325.0,
        }
    }
}

impl SupplyConfig {
    /// Checks that the supply is above atmosphere and both are finite and positive.
    pub fn validate(&self) -> Result<(), PneumaticsError> {
        if !(self.atmosphere_pa.is_finite() && self.atmosphere_pa > 0.0) {
            return Err(PneumaticsError::InvalidConfig {
                what: "supply".into(),
                field: "atmosphere_pa",
                value: self.atmosphere_pa,
                rule: "must be positive",
            });
        }
        if !(self.supply_pa.is_finite() && self.supply_pa > self.atmosphere_pa) {
            return Err(PneumaticsError::InvalidConfig {
                what: "supply".into(),
                field: "supply_pa",
                value: self.supply_pa,
                rule: "must be above atmospheric pressure (absolute Pa)",
            });
        }
        Ok(())
    }
}
