//! `perceive record --scenario FILE --object N --seconds S --seed K -o datasets/NAME.mcap`:
//! runs the simulated arm under the baseline controller and records the dataset topics at the
//! control rate (100 Hz) into an MCAP file (ROS 2 schemas, CDR, lz4 chunks).

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use perceive::dataset::messages::{FrameTransform, ObjectInfo, TfMessage};
use perceive::dataset::transforms::{pose_of, RobotFrames};
use perceive::dataset::writer::CAMERA_FRAME;

/// Rate of `/tf` in recordings (Hz).
const TF_RATE_HZ: f64 = 50.0;
use perceive::dataset::{topics, DatasetWriter};
use perceive::experiment::scenario::run_scenario_observed;
use perceive::experiment::Scenario;
use perceive::robot::Robot;
use perceive::sim::{parse_object, ArmConfig, PneumaticArm};
use perceive::vision::capture::{CaptureSettings, HoldCapture};
use perceive::vision::{measure_frame, MeasureSettings, ObjectMode, RodSummary};

/// Arguments of `perceive record`.
#[derive(Debug, Args)]
pub struct RecordArgs {
    /// Scenario file (TOML).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Rod presented: 1, 2, 3, decoy, 4, or none.
    #[arg(long, default_value = "none")]
    pub object: String,
    /// Length (s); the scenario's own duration if absent.
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Seed of sensor noise, calibration offsets and free motions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Arm configuration (TOML).
    #[arg(long, default_value = "robots/pneumatic_arm.toml")]
    pub arm: PathBuf,
    /// Output file (.mcap).
    #[arg(short, long)]
    pub out: PathBuf,
    /// RGBD frames to record while the arm holds the rod (30 fps, after the grasp settles);
    /// the rod is measured from them and the measurement recorded on `/object`. 0: no camera.
    #[arg(long, default_value_t = 60)]
    pub camera_frames: usize,
}

/// Runs the subcommand.
pub fn run(args: RecordArgs) -> Result<()> {
    let object = parse_object(&args.object).map_err(anyhow::Error::msg)?;
    let mut scenario = Scenario::load(&args.scenario).context("loading the scenario")?;
    if let Some(s) = args.seconds {
        anyhow::ensure!(s.is_finite() && s > 0.0, "--seconds {s} must be positive");
        scenario.duration_secs = s;
    }
    let config = ArmConfig::load(&args.arm).context("loading the arm configuration")?;
    let urdf = perceive::io::read_text(&config.urdf)
        .with_context(|| format!("reading {}", config.urdf.display()))?;
    let mut arm = PneumaticArm::new(config, args.seed)
        .with_context(|| format!("building the arm of {}", args.arm.display()))?;
    let names = arm.joint_names().to_vec();
    let metadata = BTreeMap::from([
        ("object".to_string(), args.object.clone()),
        ("scenario".to_string(), scenario.name.clone()),
        (
            "scenario_file".to_string(),
            args.scenario.display().to_string(),
        ),
        ("arm".to_string(), args.arm.display().to_string()),
        ("seed".to_string(), args.seed.to_string()),
        (
            "software".to_string(),
            format!("perceive {}", env!("CARGO_PKG_VERSION")),
        ),
        (
            "rate_hz".to_string(),
            format!("{}", 1.0 / arm.control_period_secs()),
        ),
    ]);
    let capture_settings = CaptureSettings {
        frames: args.camera_frames.max(1),
        ..CaptureSettings::default()
    };
    let intrinsics = capture_settings.intrinsics;
    let mut capture = match (&object, args.camera_frames) {
        (Some(_), n) if n > 0 => Some(HoldCapture::new(
            &urdf,
            &arm.config().grasp_frame,
            capture_settings,
            args.seed,
        )?),
        _ => None,
    };
    let measure_settings = MeasureSettings::default();
    let mut measurements = Vec::new();
    let mut last_frame_ns = 0;
    let presented = object.clone();
    let mut writer = DatasetWriter::create(&args.out, metadata)?;
    writer.robot_description(0, &urdf)?;
    let mut frames = RobotFrames::new(&urdf, &names)?;
    writer.transforms(
        topics::TF_STATIC,
        &TfMessage {
            stamp_ns: 0,
            transforms: frames.fixed(),
        },
    )?;
    let mut camera_placed = false;
    // the links' transforms at 50 Hz (robot_state_publisher's rate), every period below it
    let tf_stride = ((1.0 / arm.control_period_secs()) / TF_RATE_HZ)
        .round()
        .max(1.0) as usize;
    let mut periods = 0usize;
    let mut tf = TfMessage {
        stamp_ns: 0,
        transforms: Vec::new(),
    };
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent}% ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(format!("record {}", scenario.name));
    let trace = run_scenario_observed(
        &mut arm,
        &scenario,
        object,
        args.seed,
        |f| bar.set_position((f * 1000.0) as u64),
        |step| -> Result<()> {
            perceive::experiment::record::record_step(&mut writer, &names, step)?;
            if periods.is_multiple_of(tf_stride) {
                let stamp_ns = (step.time_secs * 1e9).round() as u64;
                frames.moving_into(stamp_ns, step.angles_rad, &mut tf)?;
                writer.transforms(topics::TF, &tf)?;
            }
            periods += 1;
            let Some(capture) = capture.as_mut() else {
                return Ok(());
            };
            if let Some(captured) = capture.observe(step.time_secs, step.angles_rad, step.held)? {
                let time_ns = (captured.time_secs * 1e9).round() as u64;
                if let (false, Some(camera)) = (camera_placed, capture.camera()) {
                    let (translation, rotation) = pose_of(&camera.world_from_camera);
                    writer.transforms(
                        topics::TF_STATIC,
                        &TfMessage {
                            stamp_ns: time_ns,
                            transforms: vec![FrameTransform {
                                parent: frames.root().to_string(),
                                child: CAMERA_FRAME.to_string(),
                                translation,
                                rotation,
                            }],
                        },
                    )?;
                    camera_placed = true;
                }
                let (color, depth, info) = captured.frame.messages(time_ns, &intrinsics);
                writer.camera_frame(&color, &depth, &info)?;
                measurements.push(measure_frame(
                    &captured.frame,
                    &intrinsics,
                    ObjectMode::Red,
                    &measure_settings,
                )?);
                last_frame_ns = time_ns;
            }
            Ok(())
        },
    )
    .with_context(|| format!("recording scenario {:?}", scenario.name))?;
    bar.finish_and_clear();
    if let (Some(capture), Some(rod)) = (&capture, &presented) {
        let summary = RodSummary::of(&measurements);
        match (summary.length_m, summary.radius_m) {
            (Some(length), Some(radius)) => {
                writer.object(
                    last_frame_ns + 1,
                    &ObjectInfo {
                        label: rod.label.clone(),
                        length_m: length.mean,
                        radius_m: radius.mean,
                        mass_kg: rod.mass_kg,
                        measured: true,
                    },
                )?;
                println!(
                    "camera: {} of {} frames, rod found in {}: length {:.2} cm, radius {:.2} cm",
                    capture.taken(),
                    args.camera_frames,
                    summary.found,
                    100.0 * length.mean,
                    100.0 * radius.mean
                );
            }
            _ => eprintln!(
                "warning: camera: {} of {} frames, no rod measured; /object keeps the presented size",
                capture.taken(),
                args.camera_frames
            ),
        }
    }
    let path = writer.finish()?;
    println!(
        "recorded {} samples ({:.1} s at 100 Hz) to {}",
        trace.time_secs.len(),
        scenario.duration_secs,
        path.display()
    );
    Ok(())
}
