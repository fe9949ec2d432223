//! The `Robot` trait: what a controller sees of a robot, the simulated arm or a real one —
//! sensor readings in volts, valve commands in volts, one control period at a time (seed 5.1).

/// One control period's sensor readings, in volts as on the robot.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorFrame {
    /// Time of the reading (s since the start).
    pub time_secs: f64,
    /// Potentiometer readings `q = γθ + β` (V), one per joint.
    pub q_volts: Vec<f64>,
    /// Extension-chamber pressure readings `p^e = ν π^e + η` (V).
    pub p_ext_volts: Vec<f64>,
    /// Flexion-chamber pressure readings `p^f` (V).
    pub p_flex_volts: Vec<f64>,
}

impl SensorFrame {
    /// Measured pressure differences `d = p^e − p^f` (V), the pressure controller's input (5.7).
    pub fn pressure_difference_volts(&self) -> Vec<f64> {
        self.p_ext_volts
            .iter()
            .zip(&self.p_flex_volts)
            .map(|(e, f)| e - f)
            .collect()
    }
}

/// A robot driven through pneumatic valves at a fixed control rate.
pub trait Robot {
    /// The error type of the robot's operations.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Joint names, in the order of every per-joint vector.
    fn joint_names(&self) -> &[String];

    /// Length of one control period (s); the seed's rate is 100 Hz.
    fn control_period_secs(&self) -> f64;

    /// The latest sensor readings.
    fn read_sensors(&mut self) -> SensorFrame;

    /// Sets the valve voltages `(u^e, u^f)` per joint (0-10 V each), held until the next call.
    fn write_valves(&mut self, ext_volts: &[f64], flex_volts: &[f64]) -> Result<(), Self::Error>;

    /// Lets one control period pass.
    fn advance(&mut self) -> Result<(), Self::Error>;
}
