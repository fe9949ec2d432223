//! The simulated pneumatic humanoid arm of Chapter 5: "the robot" that datasets are recorded
//! from and controllers are evaluated on.
//!
//! | part | file |
//! |---|---|
//! | the `Robot` trait (volts in, volts out, one control period at a time) | [`robot`] |
//! | the arm: rigid bodies + pneumatic actuators + sensors + grasping | [`arm`] |
//! | configuration (TOML) | [`config`] |
//! | sensors: potentiometers, pressure sensors | [`sensors`] |
//! | unmodelled effects: hoses, soft limits | [`effects`] |
//! | the rods of Tables 5.3/5.5 | [`objects`] |
//! | scenarios (TOML) and the runner | [`scenario`] |
//!
//! The joint dynamics are integrated with this crate's articulated-body code
//! ([`crate::dynamics`]); rapier (for the scene: objects, contacts, camera rays) joins when the
//! camera does.

pub mod arm;
pub mod config;
pub mod effects;
pub mod objects;
pub mod rapier_arm;
pub mod robot;
pub mod scenario;
pub mod sensors;

pub use arm::PneumaticArm;
pub use config::ArmConfig;
pub use objects::{parse_object, rod, seed_rods, Rod};
pub use robot::{Robot, SensorFrame};
pub use scenario::{run_scenario, Scenario, Trace};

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
