//! Writes a recording: an MCAP file with ROS 2 schemas (ros2msg) and CDR messages, lz4
//! chunks, session metadata. The file is written under a temporary name beside the target and
//! renamed when finished, so an interrupted recording never leaves a half-written file under
//! its final name.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use super::messages::{
    camera_info_schema, encode_joint_state, encode_pneumatic_state, image_schema,
    joint_state_schema, object_info_schema, pneumatic_state_schema, string_schema,
    tf_message_schema, CameraInfo, Image, JointState, ObjectInfo, PneumaticState, TfMessage,
};
use super::{topics, DatasetError};

/// The camera's optical frame (x right, y down, z forward), the images' `frame_id`.
pub const CAMERA_FRAME: &str = "camera_color_optical_frame";

/// One control period of a pneumatic robot as a recording holds it, borrowed from the
/// controller's own values: `/joint_states` (potentiometer readings and measured pressure
/// differences), `/desired` and `/pneumatics` (chamber readings and valve commands).
#[derive(Debug, Clone, Copy)]
pub struct PneumaticPeriod<'a> {
    /// Time of the sensor reading (s).
    pub time_secs: f64,
    /// Joint names.
    pub names: &'a [String],
    /// Potentiometer readings (V).
    pub positions_volts: &'a [f64],
    /// Measured pressure differences (V).
    pub pressure_difference_volts: &'a [f64],
    /// Desired potentiometer readings (V).
    pub desired_volts: &'a [f64],
    /// Extension-chamber readings (V).
    pub p_ext_volts: &'a [f64],
    /// Flexion-chamber readings (V).
    pub p_flex_volts: &'a [f64],
    /// Extension valve commands (V).
    pub u_ext_volts: &'a [f64],
    /// Flexion valve commands (V).
    pub u_flex_volts: &'a [f64],
}

/// An open recording.
pub struct DatasetWriter {
    writer: mcap::Writer<BufWriter<tempfile::NamedTempFile>>,
    path: PathBuf,
    channels: BTreeMap<&'static str, u16>,
    sequence: u32,
}

fn mcap_err(path: &Path) -> impl Fn(mcap::McapError) -> DatasetError + '_ {
    move |e| DatasetError::Mcap {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

impl DatasetWriter {
    /// Starts a recording to `path`, with session `metadata` (object, scenario, seed, version).
    pub fn create(path: &Path, metadata: BTreeMap<String, String>) -> Result<Self, DatasetError> {
        let io = |e: std::io::Error| DatasetError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        let tmp = tempfile::Builder::new()
            .prefix(".partial-")
            .suffix(".mcap")
            .tempfile_in(dir)
            .map_err(io)?;
        let mut writer = mcap::WriteOptions::new()
            // lz4 rather than zstd: 15 % larger files, half the recording overhead
            // (benches/dataset.rs).
            .compression(Some(mcap::Compression::Lz4))
            .profile("ros2")
            .library(format!("perceive {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(tmp))
            .map_err(mcap_err(path))?;
        let mut channels = BTreeMap::new();
        let specs: [(&'static str, &str, String); 10] = [
            (
                topics::JOINT_STATES,
                "sensor_msgs/msg/JointState",
                joint_state_schema(),
            ),
            (
                topics::DESIRED,
                "sensor_msgs/msg/JointState",
                joint_state_schema(),
            ),
            (
                topics::PNEUMATICS,
                "perceive_msgs/msg/PneumaticState",
                pneumatic_state_schema(),
            ),
            (
                topics::OBJECT,
                "perceive_msgs/msg/ObjectInfo",
                object_info_schema(),
            ),
            (
                topics::ROBOT_DESCRIPTION,
                "std_msgs/msg/String",
                string_schema(),
            ),
            (
                topics::CAMERA_COLOR,
                "sensor_msgs/msg/Image",
                image_schema(),
            ),
            (
                topics::CAMERA_DEPTH,
                "sensor_msgs/msg/Image",
                image_schema(),
            ),
            (
                topics::CAMERA_INFO,
                "sensor_msgs/msg/CameraInfo",
                camera_info_schema(),
            ),
            (topics::TF, "tf2_msgs/msg/TFMessage", tf_message_schema()),
            (
                topics::TF_STATIC,
                "tf2_msgs/msg/TFMessage",
                tf_message_schema(),
            ),
        ];
        let mut schema_ids: BTreeMap<&str, u16> = BTreeMap::new();
        for (topic, name, text) in &specs {
            let schema = match schema_ids.get(name) {
                Some(&id) => id,
                None => {
                    let id = writer
                        .add_schema(name, "ros2msg", text.as_bytes())
                        .map_err(mcap_err(path))?;
                    schema_ids.insert(name, id);
                    id
                }
            };
            let ch = writer
                .add_channel(schema, topic, "cdr", &BTreeMap::new())
                .map_err(mcap_err(path))?;
            channels.insert(*topic, ch);
        }
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "session".into(),
                metadata,
            })
            .map_err(mcap_err(path))?;
        Ok(Self {
            writer,
            path: path.to_path_buf(),
            channels,
            sequence: 0,
        })
    }

    fn write(
        &mut self,
        topic: &'static str,
        time_ns: u64,
        data: &[u8],
    ) -> Result<(), DatasetError> {
        let channel_id = self.channels[topic];
        self.sequence += 1;
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id,
                    sequence: self.sequence,
                    log_time: time_ns,
                    publish_time: time_ns,
                },
                data,
            )
            .map_err(mcap_err(&self.path))
    }

    fn check_finite(&self, topic: &str, values: &[&[f64]]) -> Result<(), DatasetError> {
        for v in values {
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(DatasetError::NonFinite {
                    topic: topic.to_string(),
                    value: *x,
                });
            }
        }
        Ok(())
    }

    /// `/joint_states` (or `/desired`) at `msg.stamp_ns`.
    pub fn joint_states(
        &mut self,
        topic: &'static str,
        msg: &JointState,
    ) -> Result<(), DatasetError> {
        self.check_finite(topic, &[&msg.position, &msg.velocity, &msg.effort])?;
        self.write(topic, msg.stamp_ns, &msg.encode())
    }

    /// Records one control period: `/joint_states`, `/desired` and `/pneumatics`, stamped
    /// with the period's time; non-finite values are refused before anything is written.
    pub fn record_period(&mut self, period: &PneumaticPeriod) -> Result<(), DatasetError> {
        let stamp_ns = (period.time_secs * 1e9).round() as u64;
        let names = period.names;
        let (positions, difference) = (period.positions_volts, period.pressure_difference_volts);
        self.check_finite(topics::JOINT_STATES, &[positions, difference])?;
        self.check_finite(topics::DESIRED, &[period.desired_volts])?;
        let joint_states = encode_joint_state(stamp_ns, names, positions, &[], difference);
        self.write(topics::JOINT_STATES, stamp_ns, &joint_states)?;
        let desired = encode_joint_state(stamp_ns, names, period.desired_volts, &[], &[]);
        self.write(topics::DESIRED, stamp_ns, &desired)?;
        let (p_ext, p_flex) = (period.p_ext_volts, period.p_flex_volts);
        let (u_ext, u_flex) = (period.u_ext_volts, period.u_flex_volts);
        self.check_finite(topics::PNEUMATICS, &[p_ext, p_flex, u_ext, u_flex])?;
        let pneumatics = encode_pneumatic_state(stamp_ns, names, p_ext, p_flex, u_ext, u_flex);
        self.write(topics::PNEUMATICS, stamp_ns, &pneumatics)
    }

    /// `/pneumatics`.
    pub fn pneumatics(&mut self, msg: &PneumaticState) -> Result<(), DatasetError> {
        self.check_finite(
            topics::PNEUMATICS,
            &[
                &msg.p_ext_volts,
                &msg.p_flex_volts,
                &msg.u_ext_volts,
                &msg.u_flex_volts,
            ],
        )?;
        self.write(topics::PNEUMATICS, msg.stamp_ns, &msg.encode())
    }

    /// `/object` at `time_ns`.
    pub fn object(&mut self, time_ns: u64, msg: &ObjectInfo) -> Result<(), DatasetError> {
        self.write(topics::OBJECT, time_ns, &msg.encode())
    }

    /// One RGBD frame: `/camera/color/image_raw`, `/camera/depth/image_raw` and
    /// `/camera/camera_info`, each at its own stamp (`vision::RgbdFrame::messages` makes
    /// them).
    pub fn camera_frame(
        &mut self,
        color: &Image,
        depth: &Image,
        info: &CameraInfo,
    ) -> Result<(), DatasetError> {
        self.write(topics::CAMERA_COLOR, color.stamp_ns, &color.encode())?;
        self.write(topics::CAMERA_DEPTH, depth.stamp_ns, &depth.encode())?;
        self.write(topics::CAMERA_INFO, info.stamp_ns, &info.encode())
    }

    /// Writes transforms on `/tf` or `/tf_static`; non-finite values are refused.
    pub fn transforms(&mut self, topic: &'static str, msg: &TfMessage) -> Result<(), DatasetError> {
        for t in &msg.transforms {
            self.check_finite(topic, &[&t.translation, &t.rotation])?;
        }
        self.write(topic, msg.stamp_ns, &msg.encode())
    }

    /// `/robot_description` (the URDF) at `time_ns`.
    pub fn robot_description(&mut self, time_ns: u64, urdf: &str) -> Result<(), DatasetError> {
        self.write(
            topics::ROBOT_DESCRIPTION,
            time_ns,
            &super::messages::encode_string(urdf),
        )
    }

    /// Finishes the file (summary, indexes) and moves it to its final name.
    pub fn finish(mut self) -> Result<PathBuf, DatasetError> {
        self.writer.finish().map_err(mcap_err(&self.path))?;
        let buffered = self.writer.into_inner();
        let tmp = buffered.into_inner().map_err(|e| DatasetError::Io {
            path: self.path.display().to_string(),
            message: e.error().to_string(),
        })?;
        tmp.as_file().sync_all().map_err(|e| DatasetError::Io {
            path: self.path.display().to_string(),
            message: e.to_string(),
        })?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = tmp
                .as_file()
                .set_permissions(std::fs::Permissions::from_mode(0o644));
        }
        tmp.persist(&self.path).map_err(|e| DatasetError::Io {
            path: self.path.display().to_string(),
            message: e.error.to_string(),
        })?;
        Ok(self.path)
    }
}
