//! Controllers for robots that meet [`crate::robot::Robot`] (seed 5.2): the cascaded PID of
//! (5.6)-(5.8), the control loop that adds an inverse model's feed-forward to it (computed
//! torque, DNN computed torque, VCT), the parametric physics inverse model that the learned
//! experts are compared with, and the desired trajectories (minimum-jerk keyframe motions,
//! smooth random motions). Nothing here knows a simulator: the experiments
//! (`crate::experiment`) run these on the simulated arms.

pub mod physics_model;
pub mod pid;
pub mod run;
pub mod trajectory;

pub use crate::robot::{InverseModel, ModelRequest, PidOnly};
pub use physics_model::{PhysicsInverseModel, PhysicsModelError};
pub use pid::{CascadedPid, PidGains};
pub use run::{ControlError, ControlLoop, Period};
pub use trajectory::{minimum_jerk, KeyframeTrajectory, SmoothRandomTrajectory};
