//! The configuration of the Chapter 4 simulations (TOML; every table optional, the defaults are
//! the documented ones) and the [`Lab`] it builds.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::arm::{Arm, SensorNoise, SimulationSettings};
use super::experiments::{Lab, Simulation1, Simulation2};
use super::grasp::GraspChoice;
use super::perception::DensityChoice;
use super::sensitivity::Sensitivity;
use super::AffordanceError;

/// The arm and its holding posture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArmConfig {
    /// URDF of the arm (relative paths from the working directory).
    pub urdf: PathBuf,
    /// The link objects are held at.
    pub grasp_frame: String,
    /// Holding posture: joint name → angle (rad); joints not named are at zero. The default
    /// reaches out with the forearm and hand horizontal.
    pub posture: BTreeMap<String, f64>,
}

impl Default for ArmConfig {
    fn default() -> Self {
        Self {
            urdf: PathBuf::from("robots/human_arm_7dof.urdf"),
            grasp_frame: "grasp".into(),
            posture: BTreeMap::from([
                ("shoulder_flexion".into(), -1.27),
                ("elbow_flexion".into(), -0.3),
            ]),
        }
    }
}

/// Everything the simulations read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct AffordanceConfig {
    /// The arm.
    pub arm: ArmConfig,
    /// Integration and control timing.
    pub simulation: SimulationSettings,
    /// Sensor noise of Simulations I-IV.
    pub noise: SensorNoise,
    /// Mean or sampled densities for the internal model.
    pub density_choice: DensityChoice,
    /// Simulation I.
    pub sim1: Simulation1,
    /// Simulation II (its objects also train Simulations III and IV).
    pub sim2: Simulation2,
    /// Simulations III and IV.
    pub grasp: GraspChoice,
    /// The sensitivity analysis.
    pub sensitivity: Sensitivity,
}

impl AffordanceConfig {
    /// Reads a TOML file; errors name the file and the entry.
    pub fn read(path: &Path) -> Result<Self, AffordanceError> {
        let text = crate::io::read_text(path).map_err(|e| {
            AffordanceError::config(path.display().to_string(), format!("cannot read: {e}"))
        })?;
        let config: Self = toml::from_str(&text).map_err(|e| {
            AffordanceError::config(path.display().to_string(), e.message().to_string())
                .with_span(&text, e.span())
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Checks the entries that the simulations would otherwise trip over.
    pub fn validate(&self) -> Result<(), AffordanceError> {
        self.simulation.validate()?;
        self.noise.validate()?;
        for (name, v) in [
            ("sim1.eta", self.sim1.eta),
            ("sim2.eta", self.sim2.eta),
            ("sim1.prior_sd", self.sim1.prior_sd),
            ("sim2.prior_sd", self.sim2.prior_sd),
            ("grasp.prior_sd", self.grasp.prior_sd),
            ("sim1.radius", self.sim1.radius),
            ("sim2.radius", self.sim2.radius),
            ("sim2.segment_length", self.sim2.segment_length),
            ("grasp.handle_length", self.grasp.handle_length),
            ("grasp.handle_radius", self.grasp.handle_radius),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(AffordanceError::config(
                    name,
                    format!("{v} must be positive"),
                ));
            }
        }
        if let Some(l) = self
            .sim1
            .lengths
            .iter()
            .find(|l| !(l.is_finite() && **l > 0.0))
        {
            return Err(AffordanceError::config(
                "sim1.lengths",
                format!("{l} must be positive"),
            ));
        }
        for (name, d) in [
            ("sim1.decoy_density", self.sim1.decoy_density),
            ("sim1.material.density", self.sim1.material.density),
            ("sim2.wood.density", self.sim2.wood.density),
            ("sim2.steel.density", self.sim2.steel.density),
        ] {
            if !(d.is_finite() && d > 0.0) {
                return Err(AffordanceError::config(
                    name,
                    format!("{d} must be positive"),
                ));
            }
        }
        let (w, st) = (&self.sim2.wood, &self.sim2.steel);
        let apart = w
            .colour
            .iter()
            .zip(st.colour)
            .map(|(&a, b)| (a as f64 - b as f64).powi(2))
            .sum::<f64>()
            .sqrt();
        if apart < super::perception::COLOUR_TOLERANCE {
            return Err(AffordanceError::config(
                "sim2.wood.colour / sim2.steel.colour",
                format!(
                    "{:?} and {:?} are closer than {} apart: vision cannot tell the materials apart",
                    w.colour,
                    st.colour,
                    super::perception::COLOUR_TOLERANCE
                ),
            ));
        }
        if self.sim2.repeats == 0 {
            return Err(AffordanceError::config(
                "sim2.repeats",
                "must be at least 1",
            ));
        }
        Ok(())
    }

    /// Loads the arm and builds the lab.
    pub fn lab(&self) -> Result<Lab, AffordanceError> {
        self.validate()?;
        Ok(Lab {
            arm: Arm::load(&self.arm.urdf, &self.arm.grasp_frame, &self.arm.posture)?,
            settings: self.simulation.clone(),
            noise: self.noise,
            choice: self.density_choice,
        })
    }
}

impl AffordanceError {
    /// Adds the line and column of a TOML span to a configuration error.
    fn with_span(self, text: &str, span: Option<std::ops::Range<usize>>) -> Self {
        match (self, span) {
            (Self::Config { field, reason }, Some(span)) => {
                let before = &text[..span.start.min(text.len())];
                let line = before.matches('\n').count() + 1;
                let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
                Self::Config {
                    field: format!("{field}:{line}:{column}"),
                    reason,
                }
            }
            (e, _) => e,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `scenarios/affordance.toml` writes out every default, so the documented file and the
    /// code cannot drift apart: the same values, and every key spelt out.
    #[test]
    fn the_example_configuration_is_the_default() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/affordance.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        let file: toml::Value = toml::from_str(&text).unwrap();
        let default = toml::Value::try_from(AffordanceConfig::default()).unwrap();
        assert!(
            file == default,
            "{} differs from AffordanceConfig::default(), which is:\n{}",
            path.display(),
            toml::to_string_pretty(&AffordanceConfig::default()).unwrap()
        );
        let parsed: AffordanceConfig = toml::from_str(&text).unwrap();
        assert_eq!(parsed, AffordanceConfig::default());
    }
}
