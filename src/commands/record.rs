//! `perceive record --scenario FILE --object N --seconds S --seed K -o datasets/NAME.mcap`:
//! runs the simulated arm under the baseline controller and records the dataset topics at the
//! control rate (100 Hz) into an MCAP file (ROS 2 schemas, CDR, lz4 chunks).

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use perceive::experiment::record::{record_scenario, RecordOutcome, RecordSettings};
use perceive::experiment::Scenario;
use perceive::robot::Robot;
use perceive::sim::{parse_object, ArmConfig, PneumaticArm};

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
    let object = parse_object(&args.object)?;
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
    let settings = RecordSettings {
        metadata: metadata(&args, &scenario, arm.control_period_secs()),
        camera_frames: args.camera_frames,
        seed: args.seed,
    };
    let bar = super::progress_bar(1000, "{msg} [{bar:40}] {percent}% ETA {eta}");
    bar.set_message(format!("record {}", scenario.name));
    let outcome = record_scenario(
        &mut arm,
        &urdf,
        &scenario,
        object,
        &args.out,
        &settings,
        |f| bar.set_position((f * 1000.0) as u64),
    )
    .with_context(|| format!("recording scenario {:?}", scenario.name))?;
    bar.finish_and_clear();
    print_outcome(&outcome, &args, &scenario);
    Ok(())
}

/// The session metadata of a recording.
fn metadata(args: &RecordArgs, scenario: &Scenario, period_secs: f64) -> BTreeMap<String, String> {
    BTreeMap::from([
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
        ("rate_hz".to_string(), format!("{}", 1.0 / period_secs)),
    ])
}

/// What the recording wrote, and what the camera measured.
fn print_outcome(outcome: &RecordOutcome, args: &RecordArgs, scenario: &Scenario) {
    if let Some(camera) = &outcome.camera {
        match (camera.summary.length_m, camera.summary.radius_m) {
            (Some(length), Some(radius)) => println!(
                "camera: {} of {} frames, rod found in {}: length {:.2} cm, radius {:.2} cm",
                camera.taken,
                args.camera_frames,
                camera.summary.found,
                100.0 * length.mean,
                100.0 * radius.mean
            ),
            _ => eprintln!(
                "warning: camera: {} of {} frames, no rod measured; /object keeps the presented size",
                camera.taken, args.camera_frames
            ),
        }
    }
    println!(
        "recorded {} samples ({:.1} s at 100 Hz) to {}",
        outcome.samples,
        scenario.duration_secs,
        outcome.path.display()
    );
}
