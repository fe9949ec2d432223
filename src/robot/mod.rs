//! The interface every robot and every controller meets, the lowest layer of perceive
//! (ARCHITECTURE.md): a [`Robot`] takes a [`Command`] and gives a [`SensorFrame`], one control
//! period at a time (seed 5.1). Two kinds of robot meet it: a pneumatic one driven by valve
//! voltages (the arm of Chapter 5, `sim::PneumaticArm`) and a torque-driven one
//! (`sim::TorqueArm`, a URDF arm in rapier). The inverse models a controller feeds forward
//! ([`InverseModel`]), the window of desired readings they are given ([`ModelWindow`], built
//! by one function for training and for control) and the visual features of a held object
//! ([`ObjectFeatures`]) live here too, so that the models, the simulators, the controllers and
//! the trainers all speak of them in one way.

pub mod features;
pub mod gains;
pub mod grasp_cue;
pub mod inverse_model;
pub mod window;

pub use features::ObjectFeatures;
pub use gains::PidGains;
pub use grasp_cue::{GraspCue, GraspSignal};
pub use inverse_model::{InverseModel, InverseModelError, ModelRequest, PidOnly};
pub use window::{InputForm, ModelWindow};

/// How a robot's joints are driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Actuation {
    /// Per joint an extension and a flexion valve (0-10 V each), as the pneumatic arm.
    Valves,
    /// Per joint a torque (N m), as an electric arm under torque control.
    Torques,
}

/// One control period's command, held until the next.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Valve voltages `(u^e, u^f)` per joint (0-10 V each; (5.8)).
    Valves {
        /// Extension valves (V).
        ext_volts: Vec<f64>,
        /// Flexion valves (V).
        flex_volts: Vec<f64>,
    },
    /// Joint torques (N m).
    Torques {
        /// One per joint.
        newton_metres: Vec<f64>,
    },
}

impl Command {
    /// The kind of robot the command is for.
    pub fn actuation(&self) -> Actuation {
        match self {
            Command::Valves { .. } => Actuation::Valves,
            Command::Torques { .. } => Actuation::Torques,
        }
    }

    /// The extension and flexion voltages of a valve command.
    pub fn valve_volts(&self) -> Option<(&[f64], &[f64])> {
        match self {
            Command::Valves {
                ext_volts,
                flex_volts,
            } => Some((ext_volts, flex_volts)),
            Command::Torques { .. } => None,
        }
    }

    /// Checks the command against a robot of `joints` joints driven by `actuation`: the kind,
    /// one value per joint, every value finite. The error says what is wrong.
    pub fn check(&self, actuation: Actuation, joints: usize) -> Result<(), CommandError> {
        if self.actuation() != actuation {
            return Err(CommandError::Kind {
                given: self.actuation(),
                robot: actuation,
            });
        }
        let lists: Vec<(&'static str, &[f64])> = match self {
            Command::Valves {
                ext_volts,
                flex_volts,
            } => vec![("extension", ext_volts), ("flexion", flex_volts)],
            Command::Torques { newton_metres } => vec![("torque", newton_metres)],
        };
        for (what, values) in lists {
            if values.len() != joints {
                return Err(CommandError::Length {
                    what,
                    given: values.len(),
                    joints,
                });
            }
            if let Some((joint, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(CommandError::NonFinite { what, joint, value });
            }
        }
        Ok(())
    }
}

/// A command a robot cannot take.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// A command of the other kind.
    #[error("a {given:?} command for a robot driven by {robot:?}")]
    Kind {
        /// The command's kind.
        given: Actuation,
        /// The robot's.
        robot: Actuation,
    },
    /// Not one value per joint.
    #[error("{given} {what} commands for {joints} joints")]
    Length {
        /// Which list.
        what: &'static str,
        /// How many values it has.
        given: usize,
        /// How many joints the robot has.
        joints: usize,
    },
    /// A value that is not a number.
    #[error("{what} command of joint {joint} is {value}")]
    NonFinite {
        /// Which list.
        what: &'static str,
        /// The joint's index.
        joint: usize,
        /// The value.
        value: f64,
    },
}

/// Chamber pressure readings of a pneumatic robot, in volts as its sensors give them.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChamberPressures {
    /// Extension-chamber readings `p^e = ν π^e + η` (V), one per joint.
    pub ext_volts: Vec<f64>,
    /// Flexion-chamber readings `p^f` (V).
    pub flex_volts: Vec<f64>,
}

impl ChamberPressures {
    /// Measured pressure differences `d = p^e − p^f` (V), the pressure controller's input
    /// (5.7).
    pub fn difference_volts(&self) -> Vec<f64> {
        self.ext_volts
            .iter()
            .zip(&self.flex_volts)
            .map(|(e, f)| e - f)
            .collect()
    }
}

/// One control period's sensor readings, in the robot's own units: what a controller of the
/// real robot could read, never simulator truth.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorFrame {
    /// Time of the reading (s since the start).
    pub time_secs: f64,
    /// Joint positions, one per joint: potentiometer readings `q = γθ + β` (V) on the
    /// pneumatic arm, angles (rad) on a torque-driven arm.
    pub positions: Vec<f64>,
    /// Joint velocities in the positions' units per second: measured where the robot measures
    /// them, else the driver's backward difference of successive positions.
    pub velocities: Vec<f64>,
    /// Chamber pressures, on a pneumatic robot.
    pub pressures: Option<ChamberPressures>,
    /// Measured joint efforts (N m), where the robot measures them.
    pub efforts: Option<Vec<f64>>,
    /// Measured joint accelerations, where the robot measures them.
    pub accelerations: Option<Vec<f64>>,
}

impl SensorFrame {
    /// Measured pressure differences `d = p^e − p^f` (V) of (5.7), on a pneumatic robot.
    pub fn pressure_difference_volts(&self) -> Option<Vec<f64>> {
        self.pressures
            .as_ref()
            .map(ChamberPressures::difference_volts)
    }
}

/// Backward differences `(x − x_prev) / dt` of successive readings, the velocity a driver
/// reports for a robot that measures positions only; zero for the first reading or a zero
/// interval.
pub fn backward_difference(
    previous: Option<(f64, &[f64])>,
    time_secs: f64,
    now: &[f64],
) -> Vec<f64> {
    match previous {
        Some((t0, before)) if time_secs > t0 && before.len() == now.len() => now
            .iter()
            .zip(before)
            .map(|(x, x0)| (x - x0) / (time_secs - t0))
            .collect(),
        _ => vec![0.0; now.len()],
    }
}

/// A robot under control at a fixed rate: the simulated arms or a real one behind a driver.
pub trait Robot {
    /// The error type of the robot's operations.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Joint names, in the order of every per-joint vector.
    fn joint_names(&self) -> &[String];

    /// How its joints are driven, so which [`Command`] it takes.
    fn actuation(&self) -> Actuation;

    /// Length of one control period (s); the seed's rate is 100 Hz.
    fn control_period_secs(&self) -> f64;

    /// The latest sensor readings.
    fn read_sensors(&mut self) -> SensorFrame;

    /// Sets the command, held until the next call; a command of the wrong kind or length is
    /// an error.
    fn write(&mut self, command: &Command) -> Result<(), Self::Error>;

    /// Lets one control period pass.
    fn advance(&mut self) -> Result<(), Self::Error>;
}
