//! Controllers and desired trajectories for the pneumatic arm (seed 5.2): the cascaded PID of
//! (5.6)-(5.8), minimum-jerk keyframe motions and smooth random motions, and the parametric
//! physics inverse model that the learned experts are compared with.

pub mod gain_search;
pub mod inverse_model;
pub mod physics_model;
pub mod pid;
pub mod trajectory;

pub use gain_search::{search_gains, GainGrid, JointGains};
pub use gain_search::{TunePart, TuneSettings, TuneStage};
pub use inverse_model::{InverseModel, ModelRequest, PidOnly};
pub use physics_model::{PhysicsInverseModel, PhysicsModelError};
pub use pid::{CascadedPid, PidGains};
pub use trajectory::{minimum_jerk, KeyframeTrajectory, SmoothRandomTrajectory};
