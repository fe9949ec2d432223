//! The inverse-model interface of computed-torque control (seed 5.2.2): each control period a
//! model is shown the desired trajectory's window and the robot's sensor readings, and answers
//! with the pressure differences to feed forward. A model sees only what a real controller
//! has: its own commands (the desired trajectory, the hand's closure among them) and its
//! sensors; never the simulator's state (whether the hand holds the rod, true angles): when
//! the grasp happens it learns from a [`super::GraspCue`] on those signals.
//! `control::ControlLoop` runs the cascaded PID with one; `perceive-eval` implements it with
//! candle (DNN computed torque, VDNN) and `control::PhysicsInverseModel` with the rigid-body
//! regressor.

/// What a feed-forward model is given each control period (seed 5.13): the controller's own
/// desired trajectory and the robot's readings, nothing else.
#[derive(Debug)]
pub struct ModelRequest<'a> {
    /// Time (s).
    pub time_secs: f64,
    /// Desired potentiometer readings (V) over the model's window, joint-major: per joint
    /// `before + after + 1` samples one control period apart, centred on now
    /// ([`super::ModelWindow`]).
    pub desired_window_volts: &'a [f64],
    /// Desired potentiometer readings now (V), one per joint: among them the hand's closure
    /// command.
    pub desired_now_volts: &'a [f64],
    /// This period's sensor readings, as the robot reported them ([`super::Robot::read_sensors`]).
    pub sensors: &'a super::SensorFrame,
}

/// Why an inverse model gave no answer this period (the controller then runs PID alone and
/// counts the fallback).
#[derive(Debug, thiserror::Error)]
pub enum InverseModelError {
    /// The request does not fit the model (window length, features).
    #[error("the inverse model's input: {0}")]
    Input(String),
    /// The model itself failed (a network's forward pass, a solver).
    #[error(transparent)]
    Model(Box<dyn std::error::Error + Send + Sync>),
}

/// An inverse model at control time, the feed-forward of computed torque: the desired
/// pressure differences `p_j` of (5.13) (or `d^c` of (5.12)) the cascaded PID adds to its own.
pub trait InverseModel {
    /// Samples of the desired trajectory it needs before and after now.
    fn window(&self) -> (usize, usize);
    /// Desired pressure differences (V) per joint; `Ok(None)` for PID alone this period by
    /// design, an error when the model failed (PID alone, counted).
    fn pressure_differences(
        &mut self,
        request: &ModelRequest,
    ) -> Result<Option<Vec<f64>>, InverseModelError>;
}

/// No feed-forward: the baseline PID.
#[derive(Debug, Clone, Copy, Default)]
pub struct PidOnly;

impl InverseModel for PidOnly {
    fn window(&self) -> (usize, usize) {
        (0, 0)
    }

    fn pressure_differences(
        &mut self,
        _: &ModelRequest,
    ) -> Result<Option<Vec<f64>>, InverseModelError> {
        Ok(None)
    }
}
