//! The messages of a perceive recording, their ROS 2 `.msg` schemas (the text Foxglove and ROS 2
//! tools decode with) and their CDR encoding.

use super::cdr::{CdrReader, CdrWriter};
use super::DatasetError;

const SEPARATOR: &str =
    "================================================================================\n";

const HEADER_DEPS: &str = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
const TIME_DEPS: &str = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

/// `sensor_msgs/msg/JointState` schema (ros2msg, with its dependencies).
pub fn joint_state_schema() -> String {
    format!(
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n{SEPARATOR}{HEADER_DEPS}{SEPARATOR}{TIME_DEPS}"
    )
}

/// `perceive_msgs/msg/PneumaticState` schema: per joint the chamber pressure readings and the
/// valve commands, all in volts as on the robot (seed 5.1, 5.3).
pub fn pneumatic_state_schema() -> String {
    format!(
        "# Chamber pressure readings p = nu*pi + eta (V) and valve commands u_e, u_f (0-10 V) per joint.\nstd_msgs/Header header\nstring[] name\nfloat64[] p_ext_volts\nfloat64[] p_flex_volts\nfloat64[] u_ext_volts\nfloat64[] u_flex_volts\n{SEPARATOR}{HEADER_DEPS}{SEPARATOR}{TIME_DEPS}"
    )
}

/// `perceive_msgs/msg/ObjectInfo` schema: the presented object (ground truth mass only in
/// simulation).
pub fn object_info_schema() -> String {
    "# The object presented to the hand.\nstring label\nfloat64 length_m\nfloat64 radius_m\nfloat64 mass_kg\n".to_string()
}

/// `std_msgs/msg/String` schema.
pub fn string_schema() -> String {
    "string data\n".to_string()
}

fn write_header(w: &mut CdrWriter, stamp_ns: u64, frame_id: &str) {
    w.i32((stamp_ns / 1_000_000_000) as i32);
    w.u32((stamp_ns % 1_000_000_000) as u32);
    w.string(frame_id);
}

fn read_header(r: &mut CdrReader) -> Result<u64, DatasetError> {
    let sec = r.i32()?;
    let nanosec = r.u32()?;
    let _frame = r.string()?;
    if sec < 0 || nanosec >= 1_000_000_000 {
        return Err(DatasetError::Decode {
            what: format!("header stamp {sec} s {nanosec} ns is not a valid time"),
        });
    }
    Ok(sec as u64 * 1_000_000_000 + nanosec as u64)
}

/// `sensor_msgs/msg/JointState`.
#[derive(Debug, Clone, PartialEq)]
pub struct JointState {
    /// Header stamp (ns).
    pub stamp_ns: u64,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions: potentiometer readings (V).
    pub position: Vec<f64>,
    /// Velocities (empty: the robot has no velocity sensors).
    pub velocity: Vec<f64>,
    /// Efforts: measured pressure differences (V).
    pub effort: Vec<f64>,
}

/// CDR bytes of a `sensor_msgs/msg/JointState` from borrowed fields.
pub fn encode_joint_state(
    stamp_ns: u64,
    name: &[String],
    position: &[f64],
    velocity: &[f64],
    effort: &[f64],
) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_header(&mut w, stamp_ns, "");
    w.strings(name);
    w.f64s(position);
    w.f64s(velocity);
    w.f64s(effort);
    w.finish()
}

impl JointState {
    /// CDR bytes.
    pub fn encode(&self) -> Vec<u8> {
        encode_joint_state(
            self.stamp_ns,
            &self.name,
            &self.position,
            &self.velocity,
            &self.effort,
        )
    }

    /// From CDR bytes.
    pub fn decode(bytes: &[u8]) -> Result<Self, DatasetError> {
        let mut r = CdrReader::new(bytes)?;
        Ok(Self {
            stamp_ns: read_header(&mut r)?,
            name: r.strings()?,
            position: r.f64s()?,
            velocity: r.f64s()?,
            effort: r.f64s()?,
        })
    }
}

/// `perceive_msgs/msg/PneumaticState`.
#[derive(Debug, Clone, PartialEq)]
pub struct PneumaticState {
    /// Header stamp (ns).
    pub stamp_ns: u64,
    /// Joint names.
    pub name: Vec<String>,
    /// Extension-chamber readings (V).
    pub p_ext_volts: Vec<f64>,
    /// Flexion-chamber readings (V).
    pub p_flex_volts: Vec<f64>,
    /// Extension valve commands (V).
    pub u_ext_volts: Vec<f64>,
    /// Flexion valve commands (V).
    pub u_flex_volts: Vec<f64>,
}

/// CDR bytes of a `perceive_msgs/msg/PneumaticState` from borrowed fields.
pub fn encode_pneumatic_state(
    stamp_ns: u64,
    name: &[String],
    p_ext_volts: &[f64],
    p_flex_volts: &[f64],
    u_ext_volts: &[f64],
    u_flex_volts: &[f64],
) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_header(&mut w, stamp_ns, "");
    w.strings(name);
    w.f64s(p_ext_volts);
    w.f64s(p_flex_volts);
    w.f64s(u_ext_volts);
    w.f64s(u_flex_volts);
    w.finish()
}

impl PneumaticState {
    /// CDR bytes.
    pub fn encode(&self) -> Vec<u8> {
        encode_pneumatic_state(
            self.stamp_ns,
            &self.name,
            &self.p_ext_volts,
            &self.p_flex_volts,
            &self.u_ext_volts,
            &self.u_flex_volts,
        )
    }

    /// From CDR bytes.
    pub fn decode(bytes: &[u8]) -> Result<Self, DatasetError> {
        let mut r = CdrReader::new(bytes)?;
        Ok(Self {
            stamp_ns: read_header(&mut r)?,
            name: r.strings()?,
            p_ext_volts: r.f64s()?,
            p_flex_volts: r.f64s()?,
            u_ext_volts: r.f64s()?,
            u_flex_volts: r.f64s()?,
        })
    }
}

/// `perceive_msgs/msg/ObjectInfo`.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectInfo {
    /// Label ("1", "2", "3", "decoy", "4").
    pub label: String,
    /// Length (m).
    pub length_m: f64,
    /// Radius (m).
    pub radius_m: f64,
    /// Mass (kg), simulation ground truth.
    pub mass_kg: f64,
}

impl ObjectInfo {
    /// CDR bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        w.string(&self.label);
        w.f64(self.length_m);
        w.f64(self.radius_m);
        w.f64(self.mass_kg);
        w.finish()
    }

    /// From CDR bytes.
    pub fn decode(bytes: &[u8]) -> Result<Self, DatasetError> {
        let mut r = CdrReader::new(bytes)?;
        Ok(Self {
            label: r.string()?,
            length_m: r.f64()?,
            radius_m: r.f64()?,
            mass_kg: r.f64()?,
        })
    }
}

/// `std_msgs/msg/String` bytes.
pub fn encode_string(s: &str) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.string(s);
    w.finish()
}

/// `std_msgs/msg/String` from bytes.
pub fn decode_string(bytes: &[u8]) -> Result<String, DatasetError> {
    CdrReader::new(bytes)?.string()
}
