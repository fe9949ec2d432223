//! Recorded datasets (seed 5.2.2: D = {θ, θ', θ'', τ} at 100 Hz, moved for 120 s, recorded while
//! holding each object) as ROS 2 bags in MCAP: ros2msg schemas, CDR messages, lz4 chunks,
//! session metadata. They open in Foxglove and `ros2 bag`.
//!
//! | part | file |
//! |---|---|
//! | CDR encoding | [`cdr`] |
//! | messages and their `.msg` schemas | [`messages`] |
//! | the writer (temporary file, then rename) | [`writer`] |
//! | the checking reader | [`reader`] |
//! | training windows and the block split | [`windows`] |
//!
//! Topics (potentiometer readings and pressure differences in volts, as on the robot):
//! `/joint_states` (sensor_msgs/JointState: position = potentiometer V, effort = measured
//! pressure difference V), `/desired` (the desired readings, JointState), `/pneumatics`
//! (perceive_msgs/PneumaticState: chamber readings and valve commands), `/object`
//! (perceive_msgs/ObjectInfo) and `/robot_description` (std_msgs/String, the URDF).

pub mod cdr;
pub mod messages;
pub mod reader;
pub mod transforms;
pub mod windows;
pub mod writer;

pub use reader::{ReadOptions, Recording};
pub use windows::Windows;
pub use writer::DatasetWriter;

/// Topic names.
pub mod topics {
    /// Measured joint states.
    pub const JOINT_STATES: &str = "/joint_states";
    /// Desired potentiometer readings.
    pub const DESIRED: &str = "/desired";
    /// Chamber readings and valve commands.
    pub const PNEUMATICS: &str = "/pneumatics";
    /// The presented object.
    pub const OBJECT: &str = "/object";
    /// The URDF.
    pub const ROBOT_DESCRIPTION: &str = "/robot_description";
    /// Colour frames of the RGBD camera (`rgb8`).
    pub const CAMERA_COLOR: &str = "/camera/color/image_raw";
    /// Depth frames registered to the colour (`16UC1`, millimetres, 0 = none).
    pub const CAMERA_DEPTH: &str = "/camera/depth/image_raw";
    /// The camera's intrinsics, one per frame.
    pub const CAMERA_INFO: &str = "/camera/camera_info";
    /// The moving joints' transforms, one message per control period.
    pub const TF: &str = "/tf";
    /// The fixed links' and the camera's transforms.
    pub const TF_STATIC: &str = "/tf_static";
}

/// Errors of datasets, each naming the file and where in it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DatasetError {
    /// The file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// Path.
        path: String,
        /// OS error.
        message: String,
    },
    /// The MCAP container is broken (truncated, bad CRC, bad magic).
    #[error("{path}: {message}")]
    Mcap {
        /// Path.
        path: String,
        /// What the MCAP reader said.
        message: String,
    },
    /// A topic carries an unexpected schema.
    #[error("{path}: topic {topic} has schema {found}, expected {expected}")]
    Schema {
        /// Path.
        path: String,
        /// Topic.
        topic: String,
        /// Expected schema.
        expected: String,
        /// Found schema.
        found: String,
    },
    /// A needed topic is absent.
    #[error("{path}: no messages on {topic}")]
    MissingTopic {
        /// Path.
        path: String,
        /// Topic.
        topic: String,
    },
    /// A message could not be decoded.
    #[error("cannot decode {what}")]
    Decode {
        /// What and where.
        what: String,
    },
    /// Data breaks a rule (names, lengths, NaN, time order).
    #[error("{at}: {what}")]
    Invalid {
        /// Where.
        at: String,
        /// What.
        what: String,
    },
    /// A value to be written is NaN or infinite.
    #[error("refusing to write {value} on {topic}")]
    NonFinite {
        /// Topic.
        topic: String,
        /// The value.
        value: f64,
    },
}

impl DatasetError {
    /// Adds the file, topic and message number to a decode error.
    pub(crate) fn at(self, path: &std::path::Path, topic: &str, index: usize) -> Self {
        match self {
            DatasetError::Decode { what } => DatasetError::Invalid {
                at: format!("{} {topic} message {index}", path.display()),
                what: format!("cannot decode: {what}"),
            },
            other => other,
        }
    }
}
