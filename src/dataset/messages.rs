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
    "# The object presented to the hand. When measured is false, length and radius are as presented\n# (the simulation's truth); when true, as measured from the camera's frames (seed Table 5.3).\nstring label\nfloat64 length_m\nfloat64 radius_m\nfloat64 mass_kg\nbool measured\n".to_string()
}

const ROI_DEPS: &str = "MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n";

/// `sensor_msgs/msg/Image` schema.
pub fn image_schema() -> String {
    format!(
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n{SEPARATOR}{HEADER_DEPS}{SEPARATOR}{TIME_DEPS}"
    )
}

/// `sensor_msgs/msg/CameraInfo` schema.
pub fn camera_info_schema() -> String {
    format!(
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nRegionOfInterest roi\n{SEPARATOR}{HEADER_DEPS}{SEPARATOR}{TIME_DEPS}{SEPARATOR}{ROI_DEPS}"
    )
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
    Ok(read_header_and_frame(r)?.0)
}

fn read_header_and_frame(r: &mut CdrReader) -> Result<(u64, String), DatasetError> {
    let sec = r.i32()?;
    let nanosec = r.u32()?;
    let frame = r.string()?;
    if sec < 0 || nanosec >= 1_000_000_000 {
        return Err(DatasetError::Decode {
            what: format!("header stamp {sec} s {nanosec} ns is not a valid time"),
        });
    }
    Ok((sec as u64 * 1_000_000_000 + nanosec as u64, frame))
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
    /// Whether length and radius were measured by the camera (else: as presented).
    pub measured: bool,
}

impl ObjectInfo {
    /// CDR bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        w.string(&self.label);
        w.f64(self.length_m);
        w.f64(self.radius_m);
        w.f64(self.mass_kg);
        w.u8(u8::from(self.measured));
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
            measured: r.u8()? != 0,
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

/// The start Image and CameraInfo share: header, height, width.
fn read_image_start(bytes: &[u8]) -> Result<(CdrReader<'_>, u64, String, u32, u32), DatasetError> {
    let mut r = CdrReader::new(bytes)?;
    let (stamp_ns, frame_id) = read_header_and_frame(&mut r)?;
    let height = r.u32()?;
    let width = r.u32()?;
    Ok((r, stamp_ns, frame_id, height, width))
}

/// `sensor_msgs/msg/Image`: `rgb8` colour or `16UC1` depth in millimetres (REP 118, 0 = none).
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Header stamp (ns).
    pub stamp_ns: u64,
    /// Frame of the optical axes.
    pub frame_id: String,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// `rgb8`, `16UC1`, ….
    pub encoding: String,
    /// Row length in bytes.
    pub step: u32,
    /// Pixels, little-endian for 16-bit encodings.
    pub data: Vec<u8>,
}

impl Image {
    /// CDR bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        write_header(&mut w, self.stamp_ns, &self.frame_id);
        w.u32(self.height);
        w.u32(self.width);
        w.string(&self.encoding);
        w.u8(0);
        w.u32(self.step);
        w.bytes(&self.data);
        w.finish()
    }

    /// From CDR bytes; the data must fill height × step.
    pub fn decode(bytes: &[u8]) -> Result<Self, DatasetError> {
        let (mut r, stamp_ns, frame_id, height, width) = read_image_start(bytes)?;
        let encoding = r.string()?;
        let big_endian = r.u8()?;
        let step = r.u32()?;
        let data = r.bytes()?.to_vec();
        if big_endian != 0 {
            return Err(DatasetError::Decode {
                what: "big-endian images are not read".into(),
            });
        }
        if data.len() as u64 != u64::from(height) * u64::from(step) {
            return Err(DatasetError::Decode {
                what: format!(
                    "image data holds {} bytes, not height {height} × step {step}",
                    data.len()
                ),
            });
        }
        Ok(Self {
            stamp_ns,
            frame_id,
            height,
            width,
            encoding,
            step,
            data,
        })
    }
}

/// `sensor_msgs/msg/CameraInfo` of an undistorted pinhole camera (plumb_bob, d = 0).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraInfo {
    /// Header stamp (ns).
    pub stamp_ns: u64,
    /// Frame of the optical axes.
    pub frame_id: String,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// Intrinsic matrix K, row-major.
    pub k: [f64; 9],
}

impl CameraInfo {
    /// CDR bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        write_header(&mut w, self.stamp_ns, &self.frame_id);
        w.u32(self.height);
        w.u32(self.width);
        w.string("plumb_bob");
        w.f64s(&[0.0; 5]);
        w.f64_array(&self.k);
        w.f64_array(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
        let k = &self.k;
        w.f64_array(&[
            k[0], k[1], k[2], 0.0, k[3], k[4], k[5], 0.0, k[6], k[7], k[8], 0.0,
        ]);
        w.u32(0);
        w.u32(0);
        for _ in 0..4 {
            w.u32(0);
        }
        w.u8(0);
        w.finish()
    }

    /// From CDR bytes (distortion, rectification and projection are read and not kept).
    pub fn decode(bytes: &[u8]) -> Result<Self, DatasetError> {
        let (mut r, stamp_ns, frame_id, height, width) = read_image_start(bytes)?;
        let _model = r.string()?;
        let _d = r.f64s()?;
        let k = r.f64_array(9)?;
        let _r = r.f64_array(9)?;
        let _p = r.f64_array(12)?;
        let mut out = [0.0; 9];
        out.copy_from_slice(&k);
        Ok(Self {
            stamp_ns,
            frame_id,
            height,
            width,
            k: out,
        })
    }
}

/// `tf2_msgs/msg/TFMessage` schema (ros2msg, with its dependencies): what Foxglove's 3D panel
/// and Rerun's MCAP import read the robot's frames from.
pub fn tf_message_schema() -> String {
    format!(
        "geometry_msgs/TransformStamped[] transforms\n{SEPARATOR}MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\nTransform transform\n{SEPARATOR}{HEADER_DEPS}{SEPARATOR}{TIME_DEPS}{SEPARATOR}MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n{SEPARATOR}MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n{SEPARATOR}MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
    )
}

/// One `geometry_msgs/msg/TransformStamped`: the placement of `child` in `parent`.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTransform {
    /// Parent frame (`header.frame_id`).
    pub parent: String,
    /// Child frame (`child_frame_id`).
    pub child: String,
    /// Child origin in parent coordinates (m).
    pub translation: [f64; 3],
    /// Child orientation in the parent as a unit quaternion `[x, y, z, w]`.
    pub rotation: [f64; 4],
}

/// `tf2_msgs/msg/TFMessage`: transforms sharing one stamp.
#[derive(Debug, Clone, PartialEq)]
pub struct TfMessage {
    /// Stamp (ns).
    pub stamp_ns: u64,
    /// The transforms.
    pub transforms: Vec<FrameTransform>,
}

impl TfMessage {
    /// CDR bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        w.u32(self.transforms.len() as u32);
        for t in &self.transforms {
            write_header(&mut w, self.stamp_ns, &t.parent);
            w.string(&t.child);
            for v in t.translation.iter().chain(&t.rotation) {
                w.f64(*v);
            }
        }
        w.finish()
    }

    /// From CDR bytes.
    pub fn decode(bytes: &[u8]) -> Result<Self, DatasetError> {
        let mut r = CdrReader::new(bytes)?;
        let n = r.u32()? as usize;
        let mut stamp_ns = 0;
        let mut transforms = Vec::with_capacity(n.min(1024));
        for _ in 0..n {
            let (sec, nanosec) = (r.i32()?, r.u32()?);
            stamp_ns = sec.max(0) as u64 * 1_000_000_000 + u64::from(nanosec);
            let parent = r.string()?;
            let child = r.string()?;
            let mut v = [0.0; 7];
            for x in &mut v {
                *x = r.f64()?;
            }
            transforms.push(FrameTransform {
                parent,
                child,
                translation: [v[0], v[1], v[2]],
                rotation: [v[3], v[4], v[5], v[6]],
            });
        }
        Ok(Self {
            stamp_ns,
            transforms,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn images_and_camera_info_round_trip_and_short_data_is_refused() {
        let image = Image {
            stamp_ns: 1_500_000_000,
            frame_id: "camera".into(),
            height: 2,
            width: 3,
            encoding: "rgb8".into(),
            step: 9,
            data: (0..18).collect(),
        };
        assert_eq!(Image::decode(&image.encode()).expect("decode"), image);
        let short = Image {
            data: vec![0; 10],
            ..image
        };
        let err = Image::decode(&short.encode()).expect_err("10 bytes for 2 × 9");
        assert!(err.to_string().contains("height 2 × step 9"), "{err}");
        let info = CameraInfo {
            stamp_ns: 7,
            frame_id: "camera".into(),
            height: 480,
            width: 640,
            k: [525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0],
        };
        assert_eq!(CameraInfo::decode(&info.encode()).expect("decode"), info);
    }

    #[test]
    fn transforms_round_trip_and_truncation_is_refused() {
        let tf = TfMessage {
            stamp_ns: 2_000_000_123,
            transforms: vec![
                FrameTransform {
                    parent: "base_link".into(),
                    child: "upper_arm".into(),
                    translation: [0.1, -0.2, 0.3],
                    rotation: [0.0, 0.0, 0.6, 0.8],
                },
                FrameTransform {
                    parent: "upper_arm".into(),
                    child: "forearm".into(),
                    translation: [0.0, 0.0, -0.25],
                    rotation: [0.0, 0.0, 0.0, 1.0],
                },
            ],
        };
        let bytes = tf.encode();
        assert_eq!(TfMessage::decode(&bytes).expect("decode"), tf);
        assert!(TfMessage::decode(&bytes[..bytes.len() - 3]).is_err());
    }
}
