//! Air as an ideal gas: the constants every flow and chamber law uses (PARAMETERS.md §1).

/// Properties of the working gas.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gas {
    /// Specific gas constant R (J/(kg·K)).
    pub gas_constant: f64,
    /// Ratio of specific heats k.
    pub heat_ratio: f64,
    /// Supply and chamber temperature T (K), held constant.
    pub temperature_k: f64,
}

impl Default for Gas {
    /// Dry air at 20 °C: R = 287.05 J/(kg·K), k = 1.4, T = 293.15 K.
    fn default() -> Self {
        Self {
            gas_constant: 287.05,
            heat_ratio: 1.4,
            temperature_k: 293.15,
        }
    }
}

impl Gas {
    /// Critical pressure ratio `(2/(k+1))^(k/(k−1))` (0.528 for air): below it the flow chokes.
    pub fn critical_ratio(&self) -> f64 {
        let k = self.heat_ratio;
        (2.0 / (k + 1.0)).powf(k / (k - 1.0))
    }

    /// `C1 = √(k/R · (2/(k+1))^((k+1)/(k−1)))` of Richer & Hurmuzlu (2000), s·√K/m.
    pub fn choked_coefficient(&self) -> f64 {
        let k = self.heat_ratio;
        (k / self.gas_constant * (2.0 / (k + 1.0)).powf((k + 1.0) / (k - 1.0))).sqrt()
    }

    /// `C2 = √(2k / (R (k−1)))` of Richer & Hurmuzlu (2000), s·√K/m.
    pub fn subsonic_coefficient(&self) -> f64 {
        let k = self.heat_ratio;
        (2.0 * k / (self.gas_constant * (k - 1.0))).sqrt()
    }
}
