//! A double-acting cylinder (seed Figure 5.2): the extension chamber (1, cap side, piston area
//! A1) pushes the rod out, the flexion chamber (2, rod side, annulus A2 = A1 − Ar) pulls it in.
//! Chamber volumes follow the rod position; the force is
//! `F = A1 p1 − A2 p2 − Ar p_atm − F_friction` (the seed's 5.2, `F = a (π_e − π_f)`, with the
//! unequal areas and the rod's atmospheric side kept; PARAMETERS.md §1).

use super::PneumaticsError;

/// Cylinder geometry.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CylinderConfig {
    /// Bore diameter (m).
    pub bore_m: f64,
    /// Rod diameter (m).
    pub rod_m: f64,
    /// Stroke (m).
    pub stroke_m: f64,
    /// Dead volume of the extension chamber, end cap, port and tubing (m³).
    pub dead_volume_ext_m3: f64,
    /// Dead volume of the flexion chamber (m³).
    pub dead_volume_flex_m3: f64,
}

impl Default for CylinderConfig {
    /// Festo DSNU Ø16/6 with a 50 mm stroke; dead volume 1.5 cm³ + 0.3 m of 2.5 mm tube per
    /// chamber (PARAMETERS.md §1).
    fn default() -> Self {
        Self {
            bore_m: 0.016,
            rod_m: 0.006,
            stroke_m: 0.050,
            dead_volume_ext_m3: 3.0e-6,
            dead_volume_flex_m3: 3.0e-6,
        }
    }
}

impl CylinderConfig {
    /// Checks the geometry; `what` names the cylinder in the error.
    pub fn validate(&self, what: &str) -> Result<(), PneumaticsError> {
        let check = |field: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(PneumaticsError::InvalidConfig {
                    what: what.to_string(),
                    field,
                    value,
                    rule: "must be positive",
                })
            }
        };
        check("bore_m", self.bore_m)?;
        check("rod_m", self.rod_m)?;
        check("stroke_m", self.stroke_m)?;
        check("dead_volume_ext_m3", self.dead_volume_ext_m3)?;
        check("dead_volume_flex_m3", self.dead_volume_flex_m3)?;
        if self.rod_m >= self.bore_m {
            return Err(PneumaticsError::InvalidConfig {
                what: what.to_string(),
                field: "rod_m",
                value: self.rod_m,
                rule: "must be smaller than the bore",
            });
        }
        Ok(())
    }

    /// Piston area A1 (m²).
    pub fn piston_area(&self) -> f64 {
        std::f64::consts::FRAC_PI_4 * self.bore_m * self.bore_m
    }

    /// Rod area Ar (m²).
    pub fn rod_area(&self) -> f64 {
        std::f64::consts::FRAC_PI_4 * self.rod_m * self.rod_m
    }

    /// Annulus area A2 = A1 − Ar (m²).
    pub fn annulus_area(&self) -> f64 {
        self.piston_area() - self.rod_area()
    }

    /// Chamber volumes `(V1, V2)` at rod extension `x` (m from fully retracted, clamped to the
    /// stroke).
    #[inline]
    pub fn volumes(&self, x: f64) -> (f64, f64) {
        let x = x.clamp(0.0, self.stroke_m);
        (
            self.dead_volume_ext_m3 + self.piston_area() * x,
            self.dead_volume_flex_m3 + self.annulus_area() * (self.stroke_m - x),
        )
    }

    /// Pressure force on the rod (N, positive = extending) for absolute chamber pressures.
    #[inline]
    pub fn pressure_force(&self, p_ext: f64, p_flex: f64, p_atm: f64) -> f64 {
        self.piston_area() * p_ext - self.annulus_area() * p_flex - self.rod_area() * p_atm
    }
}
