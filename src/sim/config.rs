//! The simulated arm's configuration (TOML, e.g. `robots/pneumatic_arm.toml`): the URDF, one
//! actuator, potentiometer and PID gain set per joint (the joint count is whatever the URDF and
//! this file name), sensors, rates and the switchable unmodelled effects.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::effects::{Hose, SoftLimits};
use super::SimError;
use crate::pneumatics::{ActuatorConfig, ArmDescription, JointDescription, SupplyConfig};
use crate::robot::PidGains;

/// Sensor noise and resolution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Potentiometer noise (V).
    pub pot_noise_volts: f64,
    /// Potentiometer ADC bits.
    pub pot_bits: u32,
    /// Pressure sensor gain ν (V per Pa gauge).
    pub pressure_volts_per_pa: f64,
    /// Pressure sensor offset η (V at atmospheric pressure).
    pub pressure_offset_volts: f64,
    /// Pressure sensor noise (V).
    pub pressure_noise_volts: f64,
    /// Pressure ADC bits.
    pub pressure_bits: u32,
}

impl Default for SensorConfig {
    /// PARAMETERS.md §5: pots σ 2 mV, 12 bit; pressure 0-1 MPa gauge → 1-5 V, σ 1 kPa, 12 bit.
    fn default() -> Self {
        Self {
            pot_noise_volts: 0.002,
            pot_bits: 12,
            pressure_volts_per_pa: 4.0e-6,
            pressure_offset_volts: 1.0,
            pressure_noise_volts: 0.004,
            pressure_bits: 12,
        }
    }
}

/// The pneumatic lines from each valve to its cylinder chamber beyond the 0.3 m of tubing that
/// each chamber's dead volume already holds (PARAMETERS.md §1): their volume adds to every
/// chamber's dead volume, and the pressure wave takes the line's whole length over the speed
/// of sound to travel it, a transport delay `τ = L/c` (PARAMETERS.md §2, after Richer &
/// Hurmuzlu 2000; 0.5 m ≈ 1.5 ms) applied to the valve commands, rounded to physics steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinesConfig {
    /// Tubing per chamber beyond what the dead volumes hold (m).
    pub extra_length_m: f64,
    /// Inner diameter of that tubing (m): 2.5 mm for 4/2.5 tube, 4 mm for 6/4.
    pub inner_diameter_m: f64,
    /// Whether the valve commands reach the chambers `τ = L/c` late, L the whole line
    /// (0.3 m + `extra_length_m`).
    pub transport_delay: bool,
}

impl Default for LinesConfig {
    fn default() -> Self {
        Self {
            extra_length_m: 0.0,
            inner_diameter_m: 0.0025,
            transport_delay: false,
        }
    }
}

/// The tubing a chamber's configured dead volume already holds (m).
pub const TUBING_IN_DEAD_VOLUME_M: f64 = 0.3;

/// The speed of sound in the lines' air at 20 °C (m/s), √(kRT).
pub const SPEED_OF_SOUND_M_S: f64 = 343.2;

impl LinesConfig {
    /// The volume each chamber gains from the extra tubing (m³).
    pub fn extra_volume_m3(&self) -> f64 {
        std::f64::consts::FRAC_PI_4 * self.inner_diameter_m.powi(2) * self.extra_length_m
    }

    /// The transport delay (s), zero when switched off.
    pub fn delay_secs(&self) -> f64 {
        if self.transport_delay {
            (TUBING_IN_DEAD_VOLUME_M + self.extra_length_m) / SPEED_OF_SOUND_M_S
        } else {
            0.0
        }
    }
}

/// Switches for the effects a parametric model leaves out (see [`super::effects`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EffectsConfig {
    /// Cylinder seal friction.
    pub seal_friction: bool,
    /// Hoses and cables as springs across joints.
    pub hoses: bool,
    /// Soft joint limits.
    pub soft_limits: bool,
    /// Potentiometer offsets drawn per session (seeded), unknown to a nominal model.
    pub calibration_offsets: bool,
    /// Standard deviation of those offsets (V).
    pub calibration_offset_sd_volts: f64,
    /// Soft-limit spring and damper.
    pub soft_limit: SoftLimits,
}

impl Default for EffectsConfig {
    fn default() -> Self {
        Self {
            seal_friction: true,
            hoses: true,
            soft_limits: true,
            calibration_offsets: true,
            calibration_offset_sd_volts: 0.02,
            soft_limit: SoftLimits::default(),
        }
    }
}

/// One joint's hardware.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointConfig {
    /// URDF joint name.
    pub name: String,
    /// Potentiometer gain γ (V/rad); its sign must make extension raise the reading.
    pub pot_gain: f64,
    /// Potentiometer offset β (V).
    pub pot_offset: f64,
    /// The actuator.
    #[serde(default)]
    pub actuator: ActuatorConfig,
    /// Gains of the cascaded PID (5.6)-(5.8).
    #[serde(default)]
    pub pid: PidGains,
    /// Rest angle the joint starts at (rad); the middle of its range if absent.
    #[serde(default)]
    pub initial_rad: Option<f64>,
}

/// The whole arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// Robot description, relative to the config file.
    pub urdf: PathBuf,
    /// The joint that closes the hand.
    pub hand_joint: String,
    /// The frame where a grasped rod is held.
    pub grasp_frame: String,
    /// Physics rate (Hz).
    #[serde(default = "default_physics_hz")]
    pub physics_hz: f64,
    /// Control and sensing rate (Hz).
    #[serde(default = "default_control_hz")]
    pub control_hz: f64,
    /// A joint faster than this (rad/s) stops the run as a blow-up.
    #[serde(default = "default_max_speed")]
    pub max_joint_speed_rad_s: f64,
    /// Supply and atmosphere.
    #[serde(default)]
    pub supply: SupplyConfig,
    /// Sensors.
    #[serde(default)]
    pub sensors: SensorConfig,
    /// Unmodelled effects.
    #[serde(default)]
    pub effects: EffectsConfig,
    /// The pneumatic lines from valves to cylinders.
    #[serde(default)]
    pub lines: LinesConfig,
    /// Hoses and cable bundles.
    #[serde(default)]
    pub hose: Vec<Hose>,
    /// One entry per URDF joint.
    pub joint: Vec<JointConfig>,
}

fn default_physics_hz() -> f64 {
    1000.0
}
fn default_control_hz() -> f64 {
    100.0
}
fn default_max_speed() -> f64 {
    40.0
}

impl ArmConfig {
    /// What a model of the arm needs of this file, apart from the simulator's settings: the
    /// URDF and each joint's nominal calibration, cylinder area per pressure volt and linkage
    /// (the physics inverse model's constants).
    pub fn description(&self) -> ArmDescription {
        ArmDescription {
            urdf: self.urdf.clone(),
            joints: self
                .joint
                .iter()
                .map(|jc| {
                    let cyl = &jc.actuator.cylinder;
                    let area = 0.5 * (cyl.piston_area() + cyl.annulus_area());
                    JointDescription {
                        name: jc.name.clone(),
                        pot_gain: jc.pot_gain,
                        pot_offset: jc.pot_offset,
                        area_per_volt: area / self.sensors.pressure_volts_per_pa,
                        linkage: jc.actuator.linkage,
                    }
                })
                .collect(),
        }
    }

    /// Reads a config file; the URDF path is resolved against the file's directory.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = crate::io::read_text(path).map_err(|e| SimError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let mut config: ArmConfig = toml::from_str(&text).map_err(|e| SimError::Parse {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        if config.urdf.is_relative() {
            let dir = path.parent().unwrap_or_else(|| Path::new("."));
            config.urdf = dir.join(&config.urdf);
        }
        Ok(config)
    }

    /// Checks rates and the physics step.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: &str, reason: String| {
            Err(SimError::Config {
                what: what.to_string(),
                reason,
            })
        };
        if !(self.physics_hz.is_finite() && self.physics_hz >= 250.0) {
            return bad(
                "physics_hz",
                format!(
                    "{} Hz: the physics step must be at most 4 ms to stay stable",
                    self.physics_hz
                ),
            );
        }
        if !(self.control_hz.is_finite() && self.control_hz > 0.0) {
            return bad(
                "control_hz",
                format!("{} must be positive", self.control_hz),
            );
        }
        let ratio = self.physics_hz / self.control_hz;
        if (ratio - ratio.round()).abs() > 1e-9 || ratio < 1.0 {
            return bad(
                "control_hz",
                format!(
                    "physics rate {} Hz is not a whole multiple of the control rate {} Hz",
                    self.physics_hz, self.control_hz
                ),
            );
        }
        if !(self.max_joint_speed_rad_s.is_finite() && self.max_joint_speed_rad_s > 0.0) {
            return bad(
                "max_joint_speed_rad_s",
                format!("{} must be positive", self.max_joint_speed_rad_s),
            );
        }
        let l = &self.lines;
        if !(l.extra_length_m.is_finite() && (0.0..=20.0).contains(&l.extra_length_m)) {
            return bad(
                "lines.extra_length_m",
                format!("{} m must be in [0, 20]", l.extra_length_m),
            );
        }
        if !(l.inner_diameter_m.is_finite()
            && l.inner_diameter_m > 0.0
            && l.inner_diameter_m <= 0.05)
        {
            return bad(
                "lines.inner_diameter_m",
                format!("{} m must be in (0, 0.05]", l.inner_diameter_m),
            );
        }
        Ok(())
    }
}
