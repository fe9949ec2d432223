//! The simulated robots: robots that meet [`crate::robot::Robot`], so that datasets are
//! recorded from them and controllers evaluated on them as on a real arm.
//!
//! | part | file |
//! |---|---|
//! | the pneumatic arm of Chapter 5: rigid bodies + pneumatic actuators + sensors + grasping (valves in, volts out) | [`arm`] |
//! | its configuration (TOML), for the 7-joint arm and the 38-joint preset alike | [`config`] |
//! | sensors: potentiometers, pressure sensors | [`sensors`] |
//! | unmodelled effects: hoses, soft limits | [`effects`] |
//! | the same rigid bodies in rapier, and a torque-driven robot on them (torques in, angles out) | [`rapier_arm`] |
//!
//! The pneumatic arm's joint dynamics are integrated with this crate's articulated-body code
//! ([`crate::dynamics`]). The scenarios it is driven through, and the recording of them, are
//! experiments (`crate::experiment`).

pub mod arm;
pub mod config;
pub mod effects;
pub mod rapier_arm;
pub mod sensors;

pub use crate::objects::{parse_object, rod, seed_rods, Rod};
pub use arm::PneumaticArm;
pub use config::ArmConfig;
pub use rapier_arm::TorqueArm;

use crate::dynamics::DynamicsError;
use crate::pneumatics::PneumaticsError;

/// Errors of the simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// Path.
        path: String,
        /// OS error.
        message: String,
    },
    /// A file is not valid.
    #[error("{path}: {message}")]
    Parse {
        /// Path.
        path: String,
        /// What is wrong, with the line where the parser knows it.
        message: String,
    },
    /// A configuration value is unusable.
    #[error("{what}: {reason}")]
    Config {
        /// Which setting.
        what: String,
        /// Why.
        reason: String,
    },
    /// The robot model.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// An actuator.
    #[error(transparent)]
    Pneumatics(#[from] PneumaticsError),
    /// A command the robot cannot take.
    #[error("valve command: {reason}")]
    Command {
        /// Why.
        reason: String,
    },
    /// The simulation diverged.
    #[error("simulation blew up at t = {time_secs:.3} s: {what} = {value}")]
    BlowUp {
        /// When.
        time_secs: f64,
        /// Which quantity.
        what: String,
        /// Its value.
        value: f64,
    },
}
