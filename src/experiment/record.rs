//! Recording a scenario run into a dataset (seed 5.2.2: the 120 s recordings the experts are
//! trained on): each control period's [`Step`] becomes the recording's plain messages.

use super::scenario::Step;
use crate::dataset::messages::ObjectInfo;
use crate::dataset::writer::PneumaticPeriod;
use crate::dataset::{DatasetError, DatasetWriter};

/// Records one control period of a run on a pneumatic robot: `/joint_states` (readings and
/// measured pressure differences), `/desired`, `/pneumatics`, and `/object` when a rod is
/// presented.
pub fn record_step(
    writer: &mut DatasetWriter,
    names: &[String],
    step: &Step,
) -> Result<(), DatasetError> {
    let frame = step.frame;
    let pressures = frame
        .pressures
        .as_ref()
        .ok_or_else(|| DatasetError::Invalid {
            at: "/pneumatics".into(),
            what: "the robot gives no chamber pressures to record".into(),
        })?;
    writer.record_period(&PneumaticPeriod {
        time_secs: step.time_secs,
        names,
        positions_volts: &frame.positions,
        pressure_difference_volts: step.pressure_difference_volts,
        desired_volts: step.q_desired_volts,
        p_ext_volts: &pressures.ext_volts,
        p_flex_volts: &pressures.flex_volts,
        u_ext_volts: step.ext_volts,
        u_flex_volts: step.flex_volts,
    })?;
    if let Some(rod) = step.presented {
        let stamp_ns = (step.time_secs * 1e9).round() as u64;
        writer.object(
            stamp_ns,
            &ObjectInfo {
                label: rod.label.clone(),
                length_m: rod.length_m,
                radius_m: rod.radius_m,
                mass_kg: rod.mass_kg,
                measured: false,
            },
        )?;
    }
    Ok(())
}

/// Rate of `/tf` in recordings (Hz), robot_state_publisher's.
pub const TF_RATE_HZ: f64 = 50.0;

/// What a recording of a scenario holds besides the control periods.
#[cfg(feature = "vision")]
#[derive(Debug, Clone)]
pub struct RecordSettings {
    /// Session metadata (object, scenario, seed, software, rate).
    pub metadata: std::collections::BTreeMap<String, String>,
    /// RGBD frames to take while the arm holds the rod (0: no camera); the rod is measured from
    /// them and the measurement recorded on `/object`.
    pub camera_frames: usize,
    /// Seed of the camera's noise.
    pub seed: u64,
}

/// The camera's part of a recording.
#[cfg(feature = "vision")]
#[derive(Debug, Clone)]
pub struct CameraOutcome {
    /// Frames taken.
    pub taken: usize,
    /// The rod measured over them.
    pub summary: crate::vision::RodSummary,
}

/// What a recording wrote.
#[cfg(feature = "vision")]
#[derive(Debug, Clone)]
pub struct RecordOutcome {
    /// The recording's file.
    pub path: std::path::PathBuf,
    /// Control periods recorded.
    pub samples: usize,
    /// The camera's frames and measurement, when it ran.
    pub camera: Option<CameraOutcome>,
}

/// Records `scenario` run on `arm` (of URDF text `urdf`) with `object` presented into the MCAP
/// file `out`: every control period ([`record_step`]), `/robot_description`, the links' `/tf`
/// at [`TF_RATE_HZ`] and `/tf_static`, and, while the arm holds the rod, the camera's frames and
/// the rod they measure on `/object`. `progress` gets the fraction done. The file appears under
/// its name only once whole.
#[cfg(feature = "vision")]
pub fn record_scenario(
    arm: &mut crate::sim::PneumaticArm,
    urdf: &str,
    scenario: &super::Scenario,
    object: Option<crate::objects::Rod>,
    out: &std::path::Path,
    settings: &RecordSettings,
    progress: impl FnMut(f64),
) -> Result<RecordOutcome, super::ExperimentError> {
    use crate::dataset::messages::TfMessage;
    use crate::dataset::topics;
    use crate::dataset::transforms::RobotFrames;
    use crate::robot::Robot;
    use crate::vision::capture::{CaptureSettings, HoldCapture};

    let names = arm.joint_names().to_vec();
    let capture_settings = CaptureSettings {
        frames: settings.camera_frames.max(1),
        ..CaptureSettings::default()
    };
    let intrinsics = capture_settings.intrinsics;
    let capture = match (&object, settings.camera_frames) {
        (Some(_), n) if n > 0 => Some(HoldCapture::new(
            urdf,
            &arm.config().grasp_frame,
            capture_settings,
            settings.seed,
        )?),
        _ => None,
    };
    let mut writer = DatasetWriter::create(out, settings.metadata.clone())?;
    writer.robot_description(0, urdf)?;
    let frames = RobotFrames::new(urdf, &names)?;
    writer.transforms(
        topics::TF_STATIC,
        &TfMessage {
            stamp_ns: 0,
            transforms: frames.fixed(),
        },
    )?;
    // the links' transforms at 50 Hz, every period below it
    let tf_stride = ((1.0 / arm.control_period_secs()) / TF_RATE_HZ)
        .round()
        .max(1.0) as usize;
    let mut recorder = Recorder {
        writer,
        names,
        frames,
        tf_stride,
        periods: 0,
        tf: TfMessage {
            stamp_ns: 0,
            transforms: Vec::new(),
        },
        camera: capture.map(|capture| CameraRecorder {
            capture,
            intrinsics,
            placed: false,
            measurements: Vec::new(),
            last_frame_ns: 0,
        }),
    };
    let presented = object.clone();
    let trace =
        super::run_scenario_observed(arm, scenario, object, settings.seed, progress, |step| {
            recorder.observe(step)
        })?;
    recorder.finish(presented.as_ref(), trace.time_secs.len())
}

/// The camera beside a recording.
#[cfg(feature = "vision")]
struct CameraRecorder {
    capture: crate::vision::capture::HoldCapture,
    intrinsics: crate::vision::Intrinsics,
    placed: bool,
    measurements: Vec<crate::vision::Measurement>,
    last_frame_ns: u64,
}

/// A recording being written, one control period at a time.
#[cfg(feature = "vision")]
struct Recorder {
    writer: DatasetWriter,
    names: Vec<String>,
    frames: crate::dataset::transforms::RobotFrames,
    tf_stride: usize,
    periods: usize,
    tf: crate::dataset::messages::TfMessage,
    camera: Option<CameraRecorder>,
}

#[cfg(feature = "vision")]
impl Recorder {
    /// Records one control period, its `/tf` when due, and the camera's frame when one is
    /// taken.
    fn observe(&mut self, step: &Step) -> Result<(), super::ExperimentError> {
        use crate::dataset::topics;
        record_step(&mut self.writer, &self.names, step)?;
        if self.periods.is_multiple_of(self.tf_stride) {
            let stamp_ns = (step.time_secs * 1e9).round() as u64;
            self.frames
                .moving_into(stamp_ns, step.angles_rad, &mut self.tf)?;
            self.writer.transforms(topics::TF, &self.tf)?;
        }
        self.periods += 1;
        let Some(camera) = self.camera.as_mut() else {
            return Ok(());
        };
        let Some(captured) = camera
            .capture
            .observe(step.time_secs, step.angles_rad, step.held)?
        else {
            return Ok(());
        };
        let time_ns = (captured.time_secs * 1e9).round() as u64;
        if let (false, Some(rig)) = (camera.placed, camera.capture.camera()) {
            self.writer.transforms(
                topics::TF_STATIC,
                &camera_transform(&self.frames, rig, time_ns),
            )?;
            camera.placed = true;
        }
        let intrinsics = camera.intrinsics;
        let (color, depth, info) = captured.frame.messages(time_ns, &intrinsics);
        self.writer.camera_frame(&color, &depth, &info)?;
        camera.measurements.push(crate::vision::measure_frame(
            &captured.frame,
            &intrinsics,
            crate::vision::ObjectMode::Red,
            &crate::vision::MeasureSettings::default(),
        )?);
        camera.last_frame_ns = time_ns;
        Ok(())
    }

    /// Records the camera's measurement of `rod` on `/object` (when it found the rod) and
    /// finishes the file.
    fn finish(
        mut self,
        rod: Option<&crate::objects::Rod>,
        samples: usize,
    ) -> Result<RecordOutcome, super::ExperimentError> {
        let mut outcome_camera = None;
        if let (Some(camera), Some(rod)) = (&self.camera, rod) {
            let summary = crate::vision::RodSummary::of(&camera.measurements);
            if let (Some(length), Some(radius)) = (summary.length_m, summary.radius_m) {
                self.writer.object(
                    camera.last_frame_ns + 1,
                    &ObjectInfo {
                        label: rod.label.clone(),
                        length_m: length.mean,
                        radius_m: radius.mean,
                        mass_kg: rod.mass_kg,
                        measured: true,
                    },
                )?;
            }
            outcome_camera = Some(CameraOutcome {
                taken: camera.capture.taken(),
                summary,
            });
        }
        let path = self.writer.finish()?;
        Ok(RecordOutcome {
            path,
            samples,
            camera: outcome_camera,
        })
    }
}

/// `/tf_static` of the camera's optical frame, once the rig is placed.
#[cfg(feature = "vision")]
fn camera_transform(
    frames: &crate::dataset::transforms::RobotFrames,
    rig: &crate::vision::RgbdCamera,
    stamp_ns: u64,
) -> crate::dataset::messages::TfMessage {
    use crate::dataset::messages::{FrameTransform, TfMessage};
    let (translation, rotation) = crate::dataset::transforms::pose_of(&rig.world_from_camera);
    TfMessage {
        stamp_ns,
        transforms: vec![FrameTransform {
            parent: frames.root().to_string(),
            child: crate::dataset::writer::CAMERA_FRAME.to_string(),
            translation,
            rotation,
        }],
    }
}
