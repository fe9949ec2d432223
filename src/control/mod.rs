//! Controllers and desired trajectories for the pneumatic arm (seed 5.2): the cascaded PID of
//! (5.6)-(5.8), minimum-jerk keyframe motions and smooth random motions.

pub mod pid;
pub mod trajectory;

pub use pid::{CascadedPid, PidGains};
pub use trajectory::{minimum_jerk, KeyframeTrajectory, SmoothRandomTrajectory};
