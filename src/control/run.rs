//! The control loop of Chapter 5 (seed 5.2, Figure 5.5), generic over any [`Robot`] driven by
//! valves: each period it reads the robot, builds the feed-forward model's window of desired
//! readings ([`ModelWindow`], the builder training uses), asks the model for its pressure
//! differences, runs the cascaded PID with them and writes the valves. What a period saw and
//! did comes back as a [`Period`] for the caller to record.

use super::pid::CascadedPid;
use crate::pneumatics::valve_voltages;
use crate::robot::{
    Command, InverseModel, ModelRequest, ModelWindow, PidGains, Robot, SensorFrame,
};

/// Why a control period could not run.
#[derive(Debug, thiserror::Error)]
pub enum ControlError<E: std::error::Error + 'static> {
    /// The robot refused a command or could not advance.
    #[error(transparent)]
    Robot(E),
    /// The robot gives no chamber pressures, which the cascaded pressure PID needs.
    #[error("the cascaded PID needs chamber pressure readings, which this robot does not give")]
    NoPressures,
}

/// What one control period saw and did.
#[derive(Debug, Clone, PartialEq)]
pub struct Period {
    /// The sensor readings.
    pub frame: SensorFrame,
    /// Desired potentiometer readings now (V).
    pub q_desired_volts: Vec<f64>,
    /// Measured pressure differences (V).
    pub pressure_difference_volts: Vec<f64>,
    /// The PID's commands `u` (V) of (5.7).
    pub u_volts: Vec<f64>,
    /// The valve voltages sent, `5 ± u` (5.8).
    pub command: Command,
}

/// The cascaded PID with an inverse model's feed-forward: computed torque (5.12), DNN computed
/// torque (5.13) or VCT. A model that fails, or answers with the wrong length or a non-finite
/// value, leaves PID alone for that period, counted in [`ControlLoop::fallbacks`].
pub struct ControlLoop<'m> {
    pid: CascadedPid,
    model: &'m mut dyn InverseModel,
    shape: ModelWindow,
    window: Vec<f64>,
    period_secs: f64,
    fallbacks: usize,
}

impl<'m> ControlLoop<'m> {
    /// A loop for joints with `gains`, run every `period_secs`, feeding `model` forward.
    pub fn new(gains: Vec<PidGains>, period_secs: f64, model: &'m mut dyn InverseModel) -> Self {
        let (before, after) = model.window();
        let shape = ModelWindow::new(gains.len(), before, after);
        Self {
            pid: CascadedPid::new(gains, period_secs),
            model,
            shape,
            window: vec![0.0; shape.len()],
            period_secs,
            fallbacks: 0,
        }
    }

    /// Periods in which the model gave no usable answer and PID ran alone.
    pub fn fallbacks(&self) -> usize {
        self.fallbacks
    }

    /// The model's window at time `t` of the desired readings `desired` (V, of a time ≥ 0):
    /// its samples `k − b` control periods from `t` (the centre is `now`, given).
    pub fn desired_window(&mut self, t: f64, now: &[f64], desired: &dyn Fn(f64) -> Vec<f64>) {
        let (before, period) = (self.shape.before, self.period_secs);
        let samples = (0..self.shape.width()).map(|k| {
            if k == before {
                // The centre sample is now's desired reading; PID alone needs no other.
                now.to_vec()
            } else {
                desired((t + (k as f64 - before as f64) * period).max(0.0))
            }
        });
        self.shape.fill(samples, &mut self.window);
    }

    /// One control period at time `t`: reads `robot`, feeds the model the window of the
    /// desired readings `desired` (V) and the readings, writes the valves.
    pub fn step<R: Robot>(
        &mut self,
        robot: &mut R,
        t: f64,
        desired: &dyn Fn(f64) -> Vec<f64>,
    ) -> Result<Period, ControlError<R::Error>> {
        let frame = robot.read_sensors();
        let q_desired = desired(t);
        self.desired_window(t, &q_desired, desired);
        let joints = self.shape.joints;
        let ff = match self.model.pressure_differences(&ModelRequest {
            time_secs: t,
            desired_window_volts: &self.window,
            desired_now_volts: &q_desired,
            sensors: &frame,
        }) {
            Ok(Some(f)) if f.len() == joints && f.iter().all(|v| v.is_finite()) => Some(f),
            Ok(None) => None,
            Ok(Some(_)) | Err(_) => {
                self.fallbacks += 1;
                None
            }
        };
        let d = frame
            .pressure_difference_volts()
            .ok_or(ControlError::NoPressures)?;
        let u = self
            .pid
            .step(&q_desired, &frame.positions, &d, ff.as_deref());
        let (ext, flex): (Vec<f64>, Vec<f64>) = u.iter().map(|&u| valve_voltages(u)).unzip();
        let command = Command::Valves {
            ext_volts: ext,
            flex_volts: flex,
        };
        robot.write(&command).map_err(ControlError::Robot)?;
        Ok(Period {
            frame,
            q_desired_volts: q_desired,
            pressure_difference_volts: d,
            u_volts: u,
            command,
        })
    }
}
