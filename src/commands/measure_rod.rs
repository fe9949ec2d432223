//! `perceive measure-rod`: the rod's radius and length from RGBD (seed 5.2.4, Table 5.3).
//!
//! - `--scenario FILE --rod N [--frames 60]`: runs the scenario on the simulated arm, renders
//!   the simulated Kinect while the arm holds rod N, and measures every frame.
//! - `--pcd FILE`: one real or exported cloud (ascii, binary or binary_compressed).
//! - `--color A.png --depth B.png --intrinsics C.toml`: one real RGBD pair.
//! - `--dataset FILE.mcap`: every frame of a recording's camera topics.
//!
//! `--object red` segments the red rod by colour first; `--object any` finds the largest
//! cylinder after removing the supporting plane. With `-o DIR` it writes `report.md`,
//! `measurements.json`, `frames.svg` (radius and length per frame) and the first frame's
//! images with the mask drawn over them.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::*;
use serde::Serialize;

use perceive::experiment::capture::capture_holding;
use perceive::experiment::Scenario;
use perceive::sim::{rod, ArmConfig, PneumaticArm, Rod};
use perceive::vision::capture::CaptureSettings;
use perceive::vision::measure::back_project;
use perceive::vision::recorded::for_each_recorded_frame;
use perceive::vision::{
    measure_cloud, measure_frame, segment_red, ColorImage, DepthImage, Intrinsics, MeasureSettings,
    Measurement, ObjectMode, PointCloud, RgbdFrame, RodSummary,
};

/// Arguments of `perceive measure-rod`.
#[derive(Debug, Args)]
pub struct MeasureRodArgs {
    /// A PCD file to measure.
    #[arg(long, conflicts_with_all = ["color", "scenario", "dataset"])]
    pub pcd: Option<PathBuf>,
    /// A recording (.mcap) whose camera topics to measure, frame by frame.
    #[arg(long, conflicts_with_all = ["color", "scenario"])]
    pub dataset: Option<PathBuf>,
    /// Colour PNG of an RGBD pair.
    #[arg(long, requires_all = ["depth", "intrinsics"], conflicts_with = "scenario")]
    pub color: Option<PathBuf>,
    /// 16-bit depth PNG of an RGBD pair.
    #[arg(long, requires = "color")]
    pub depth: Option<PathBuf>,
    /// Intrinsics (TOML: width, height, fx, fy, cx, cy, depth_units_per_metre).
    #[arg(long, requires = "color")]
    pub intrinsics: Option<PathBuf>,
    /// Scenario to run on the simulated arm, capturing while it holds the rod.
    #[arg(long, requires = "rod")]
    pub scenario: Option<PathBuf>,
    /// The simulated rods: one or more of 1, 2, 3, decoy, 4 (several write Table 5.3).
    #[arg(long, num_args = 1..)]
    pub rod: Vec<String>,
    /// Frames to capture in simulation.
    #[arg(long, default_value_t = 60)]
    pub frames: usize,
    /// Seed of the simulation's sensor and camera noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Arm configuration (TOML) for simulation.
    #[arg(long, default_value = "robots/pneumatic_arm.toml")]
    pub arm: PathBuf,
    /// What to look for: the red rod, or any cylinder.
    #[arg(long, value_enum, default_value = "red")]
    pub object: ObjectMode,
    /// Measurement settings (TOML, the fields of `MeasureSettings`); defaults otherwise.
    #[arg(long)]
    pub settings: Option<PathBuf>,
    /// Simulated camera settings (TOML, the fields of `CaptureSettings`: rig, noise,
    /// intrinsics, fps, settle_secs); defaults otherwise. `--frames` sets the frame count.
    #[arg(long, requires = "scenario")]
    pub capture: Option<PathBuf>,
    /// Output directory for the report.
    #[arg(short, long)]
    pub out: Option<PathBuf>,
}

/// What `measurements.json` holds.
#[derive(Debug, Serialize)]
struct Report<'a> {
    source: String,
    object: ObjectMode,
    truth: Option<&'a Rod>,
    summary: &'a RodSummary,
    frames: &'a [FrameRecord],
    settings: &'a MeasureSettings,
    capture: Option<&'a CaptureSettings>,
}

#[derive(Debug, Clone, Serialize)]
struct FrameRecord {
    time_secs: Option<f64>,
    measurement: Measurement,
}

fn load_toml<T: serde::de::DeserializeOwned + Default>(
    path: Option<&Path>,
    what: &str,
) -> Result<T> {
    let Some(path) = path else {
        return Ok(T::default());
    };
    let text =
        perceive::io::read_text(path).with_context(|| format!("reading {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("{}: {what}", path.display()))
}

/// One source measured: its frames and what is known about it.
struct Measured {
    source: String,
    truth: Option<Rod>,
    capture: Option<CaptureSettings>,
    frames: Vec<FrameRecord>,
    first: Option<(RgbdFrame, Intrinsics)>,
}

/// The seed's Table 5.3 (cm): estimated radius mean (sd), estimated length mean (sd).
const SEED_TABLE_5_3: [(&str, f64, f64, f64, f64); 5] = [
    ("1", 2.61, 0.37, 14.1, 1.3),
    ("2", 2.59, 0.40, 19.1, 0.9),
    ("3", 2.62, 0.31, 23.8, 2.2),
    ("decoy", 2.58, 0.34, 23.2, 1.4),
    ("4", 2.54, 0.48, 27.5, 1.8),
];

/// Runs the subcommand.
pub fn run(args: MeasureRodArgs) -> Result<()> {
    let settings: MeasureSettings = load_toml(args.settings.as_deref(), "measurement settings")?;
    if let Some(pcd) = &args.pcd {
        let cloud = PointCloud::read_pcd(pcd)?;
        let measured = single(pcd, None, || measure_cloud(&cloud, args.object, &settings))?;
        return finish(&measured, args.out.as_deref(), &args, &settings).map(|_| ());
    }
    if let Some(color) = &args.color {
        let measured = color_and_depth(color, &args, &settings)?;
        return finish(&measured, args.out.as_deref(), &args, &settings).map(|_| ());
    }
    if let Some(dataset) = &args.dataset {
        let measured = recorded(dataset, &args, &settings)?;
        return finish(&measured, args.out.as_deref(), &args, &settings).map(|_| ());
    }
    let Some(scenario) = &args.scenario else {
        bail!("say what to measure: --pcd FILE, --color/--depth/--intrinsics, --dataset FILE.mcap, or --scenario FILE --rod N");
    };
    let rods: Vec<Rod> = args
        .rod
        .iter()
        .map(|label| {
            rod(label).with_context(|| format!("--rod {label:?}: not one of 1, 2, 3, decoy, 4"))
        })
        .collect::<Result<_>>()?;
    let many = rods.len() > 1;
    let mut rows = Vec::new();
    for truth in rods {
        let (frames, first, capture) = simulate(&args, scenario, &truth, &settings)?;
        let measured = Measured {
            source: format!("{} with rod {}", scenario.display(), truth.label),
            truth: Some(truth.clone()),
            capture: Some(capture),
            frames,
            first,
        };
        let dir = args.out.as_ref().map(|d| {
            if many {
                d.join(format!("rod_{}", truth.label))
            } else {
                d.clone()
            }
        });
        rows.push((truth, finish(&measured, dir.as_deref(), &args, &settings)?));
    }
    if let (true, Some(dir)) = (many, &args.out) {
        write_table(dir, &rows)?;
        println!("Table 5.3 in {}", dir.join("report.md").display());
    }
    Ok(())
}

/// The rod measured from a colour PNG (`color`) and the depth PNG and intrinsics of the
/// arguments.
fn color_and_depth(
    color: &Path,
    args: &MeasureRodArgs,
    settings: &MeasureSettings,
) -> Result<Measured> {
    let (Some(depth), Some(intrinsics)) = (&args.depth, &args.intrinsics) else {
        bail!("--color needs --depth and --intrinsics");
    };
    let k = Intrinsics::load(intrinsics)?;
    let frame = RgbdFrame::new(
        ColorImage::read_png(color)?,
        DepthImage::read_png(depth, k.depth_units_per_metre)?,
    )
    .with_context(|| format!("pairing {} with {}", color.display(), depth.display()))?;
    let measurement = || measure_frame(&frame, &k, args.object, settings);
    single(color, Some((frame.clone(), k)), measurement)
}

/// Every camera frame of a recording, measured; the truth is the presented rod named on its
/// `/object` topic, when there is one.
fn recorded(path: &Path, args: &MeasureRodArgs, settings: &MeasureSettings) -> Result<Measured> {
    let truth = perceive::dataset::reader::read_objects(path)
        .with_context(|| format!("reading {}", path.display()))?
        .into_iter()
        .find(|(_, o)| !o.measured)
        .and_then(|(_, o)| rod(&o.label));
    let mut frames = Vec::new();
    let mut first = None;
    let mut elapsed = Vec::new();
    let count = for_each_recorded_frame(path, |stamp, frame, k| {
        let started = Instant::now();
        let measurement = measure_frame(&frame, &k, args.object, settings)?;
        elapsed.push(started.elapsed().as_secs_f64() * 1e3);
        frames.push(FrameRecord {
            time_secs: Some(stamp as f64 * 1e-9),
            measurement,
        });
        if first.is_none() {
            first = Some((frame, k));
        }
        Ok(())
    })?;
    if count == 0 {
        bail!(
            "{} has no camera frames ({}, {} and {} at one stamp)",
            path.display(),
            perceive::dataset::topics::CAMERA_COLOR,
            perceive::dataset::topics::CAMERA_DEPTH,
            perceive::dataset::topics::CAMERA_INFO
        );
    }
    print_timing(&elapsed);
    Ok(Measured {
        source: path.display().to_string(),
        truth,
        capture: None,
        frames,
        first,
    })
}

/// One capture from a file, measured and timed.
fn single(
    path: &Path,
    first: Option<(RgbdFrame, Intrinsics)>,
    measure: impl FnOnce() -> Result<Measurement, perceive::vision::VisionError>,
) -> Result<Measured> {
    let started = Instant::now();
    let measurement = measure()?;
    print_timing(&[started.elapsed().as_secs_f64() * 1e3]);
    Ok(Measured {
        source: path.display().to_string(),
        truth: None,
        capture: None,
        frames: vec![FrameRecord {
            time_secs: None,
            measurement,
        }],
        first,
    })
}

/// Prints the summary, writes the report to `dir` if given, and fails if no frame found a rod.
fn finish(
    measured: &Measured,
    dir: Option<&Path>,
    args: &MeasureRodArgs,
    settings: &MeasureSettings,
) -> Result<RodSummary> {
    let measurements: Vec<Measurement> = measured
        .frames
        .iter()
        .map(|f| f.measurement.clone())
        .collect();
    let summary = RodSummary::of(&measurements);
    println!(
        "{}",
        summary_line(&measured.source, &summary, measured.truth.as_ref())
    );
    if let Some(dir) = dir {
        let report = Report {
            source: measured.source.clone(),
            object: args.object,
            truth: measured.truth.as_ref(),
            summary: &summary,
            frames: &measured.frames,
            settings,
            capture: measured.capture.as_ref(),
        };
        write_report(dir, &report, measured.first.as_ref(), settings)?;
        println!("report in {}", dir.display());
    }
    if summary.found == 0 {
        let reason = measurements
            .iter()
            .find_map(|m| match m {
                Measurement::NoRod { reason } => Some(reason.clone()),
                Measurement::Found { .. } => None,
            })
            .unwrap_or_else(|| "no frames".into());
        bail!("no rod found in {}: {reason}", measured.source);
    }
    Ok(summary)
}

/// Table 5.3 of the seed beside ours: `report.md` and `summary.json` in `dir`.
fn write_table(dir: &Path, rows: &[(Rod, RodSummary)]) -> Result<()> {
    let mut md = String::from(
        "# Object radius and length, mean (standard deviation) in cm (seed Table 5.3)\n\n\
         Simulated Kinect v1 frames of the arm holding each rod; OpenCV red segmentation, PCL \
         cylinder fit with geometric refinement. The seed's estimates (a real Kinect and PCL) \
         beside ours.\n\n\
         | object | radius (ours) | length (ours) | radius (seed) | length (seed) | actual radius | actual length | frames |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for (truth, summary) in rows {
        let seed = SEED_TABLE_5_3
            .iter()
            .find(|s| s.0 == truth.label)
            .map(|s| {
                (
                    format!("{:.2} ({:.2})", s.1, s.2),
                    format!("{:.1} ({:.1})", s.3, s.4),
                )
            })
            .unwrap_or_else(|| ("-".into(), "-".into()));
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.2} | {:.2} | {}/{} |\n",
            truth.label,
            cm(summary.radius_m),
            cm(summary.length_m),
            seed.0,
            seed.1,
            100.0 * truth.radius_m,
            100.0 * truth.length_m,
            summary.found,
            summary.frames
        ));
    }
    md.push_str("\nEach object's frames, plots and images are in `rod_<object>/`.\n");
    perceive::io::write_atomic(&dir.join("report.md"), md.as_bytes())?;
    let json: Vec<serde_json::Value> = rows
        .iter()
        .map(|(truth, summary)| serde_json::json!({ "truth": truth, "summary": summary }))
        .collect();
    perceive::io::write_atomic(
        &dir.join("summary.json"),
        &serde_json::to_vec_pretty(&json)?,
    )?;
    Ok(())
}

type Simulated = (
    Vec<FrameRecord>,
    Option<(RgbdFrame, Intrinsics)>,
    CaptureSettings,
);

fn simulate(
    args: &MeasureRodArgs,
    scenario_path: &Path,
    truth: &Rod,
    settings: &MeasureSettings,
) -> Result<Simulated> {
    let scenario = Scenario::load(scenario_path).context("loading the scenario")?;
    let config = ArmConfig::load(&args.arm).context("loading the arm configuration")?;
    let urdf = perceive::io::read_text(&config.urdf)
        .with_context(|| format!("reading {}", config.urdf.display()))?;
    let mut arm = PneumaticArm::new(config, args.seed)
        .with_context(|| format!("building the arm of {}", args.arm.display()))?;
    let capture_settings = CaptureSettings {
        frames: args.frames,
        ..load_toml(args.capture.as_deref(), "capture settings")?
    };
    let intrinsics = capture_settings.intrinsics;
    let bar = ProgressBar::new(args.frames as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(format!("measure rod {}", truth.label));
    let mut records = Vec::new();
    let mut first = None;
    let mut elapsed = Vec::new();
    capture_holding(
        &mut arm,
        &urdf,
        &scenario,
        truth,
        &capture_settings,
        args.seed,
        |captured| {
            let started = Instant::now();
            let measurement = measure_frame(&captured.frame, &intrinsics, args.object, settings)?;
            elapsed.push(started.elapsed().as_secs_f64() * 1e3);
            records.push(FrameRecord {
                time_secs: Some(captured.time_secs),
                measurement,
            });
            if first.is_none() {
                first = Some((captured.frame, intrinsics));
            }
            bar.inc(1);
            Ok(())
        },
    )
    .with_context(|| format!("capturing scenario {:?}", scenario.name))?;
    bar.finish_and_clear();
    print_timing(&elapsed);
    Ok((records, first, capture_settings))
}

/// Measurement times go to the terminal only, so that the outputs are the same bytes for
/// the same command.
fn print_timing(milliseconds: &[f64]) {
    if let Some(t) = perceive::vision::measure::MeanSd::of(milliseconds) {
        println!(
            "measurement time per frame: {:.1} ms (sd {:.1}) over {} frames",
            t.mean,
            t.sd,
            milliseconds.len()
        );
    }
}

fn cm(v: Option<perceive::vision::measure::MeanSd>) -> String {
    v.map(|m| format!("{:.2} ({:.2})", 100.0 * m.mean, 100.0 * m.sd))
        .unwrap_or_else(|| "-".into())
}

fn summary_line(source: &str, summary: &RodSummary, truth: Option<&Rod>) -> String {
    let mut line = format!(
        "{source}: rod found in {}/{} frames; radius {} cm, length {} cm (mean (sd))",
        summary.found,
        summary.frames,
        cm(summary.radius_m),
        cm(summary.length_m)
    );
    if let Some(t) = truth {
        line.push_str(&format!(
            "; truth radius {:.2} cm, length {:.2} cm",
            100.0 * t.radius_m,
            100.0 * t.length_m
        ));
    }
    line
}

fn write_report(
    dir: &Path,
    report: &Report,
    first: Option<&(RgbdFrame, Intrinsics)>,
    settings: &MeasureSettings,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let json = serde_json::to_vec_pretty(report)?;
    perceive::io::write_atomic(&dir.join("measurements.json"), &json)?;
    let mut md = format!(
        "# Rod measurement\n\nSource: {}\n\nObject mode: {:?}\n\n| | frames found | radius (cm) | length (cm) |\n|---|---|---|---|\n| measured | {}/{} | {} | {} |\n",
        report.source,
        report.object,
        report.summary.found,
        report.summary.frames,
        cm(report.summary.radius_m),
        cm(report.summary.length_m)
    );
    if let Some(t) = report.truth {
        md.push_str(&format!(
            "| truth | | {:.2} | {:.2} |\n",
            100.0 * t.radius_m,
            100.0 * t.length_m
        ));
        if let (Some(r), Some(l)) = (report.summary.radius_m, report.summary.length_m) {
            md.push_str(&format!(
                "| error | | {:+.2} mm | {:+.2} mm |\n",
                1e3 * (r.mean - t.radius_m),
                1e3 * (l.mean - t.length_m)
            ));
        }
    }
    md.push_str("\nMean (standard deviation) over the frames where a rod was found, as the seed's Table 5.3.\n");
    if report.frames.len() > 1 {
        let svg = plot_frames(report.frames, report.truth)?;
        perceive::io::write_atomic(&dir.join("frames.svg"), svg.as_bytes())?;
        md.push_str("\n![radius and length per frame](frames.svg)\n");
    }
    if let Some((frame, k)) = first {
        md.push_str(&write_first_frame(dir, report.object, frame, k, settings)?);
    }
    perceive::io::write_atomic(&dir.join("report.md"), md.as_bytes())?;
    Ok(())
}

/// The first frame's colour and depth images and, in red mode, its mask over the colour: the
/// report's line that shows them.
fn write_first_frame(
    dir: &Path,
    object: ObjectMode,
    frame: &RgbdFrame,
    k: &Intrinsics,
    settings: &MeasureSettings,
) -> Result<String> {
    frame.color.write_png(&dir.join("frame_color.png"))?;
    frame
        .depth
        .write_png(&dir.join("frame_depth.png"), k.depth_units_per_metre)?;
    frame
        .depth
        .to_view()
        .write_png(&dir.join("frame_depth_view.png"))?;
    if object == ObjectMode::Red {
        if let Some(mask) = segment_red(&frame.color, &settings.red)? {
            let mut overlay = frame.color.clone();
            let points = back_project(frame, k, Some(&mask))?.len();
            for (i, &m) in mask.data.iter().enumerate() {
                if m != 0 {
                    overlay.rgb[3 * i..3 * i + 3].copy_from_slice(&[0, 255, 0]);
                }
            }
            overlay.write_png(&dir.join("frame_mask.png"))?;
            return Ok(format!(
                "\nFirst frame: ![colour](frame_color.png) ![depth](frame_depth_view.png) ![red mask, {} px, {points} with depth](frame_mask.png)\n",
                mask.area()
            ));
        }
    }
    Ok(String::new())
}

fn plot_frames(frames: &[FrameRecord], truth: Option<&Rod>) -> Result<String> {
    let rows: Vec<(f64, f64, f64)> = frames
        .iter()
        .enumerate()
        .filter_map(|(i, f)| {
            f.measurement
                .cylinder()
                .map(|c| (i as f64, 100.0 * c.radius_m, 100.0 * c.length_m))
        })
        .collect();
    let n = frames.len().max(2) as f64;
    perceive::report::render_svg((900, 500), |root| {
        let (top, bottom) = root.split_vertically(250);
        for (area, title, pick, truth_value) in [
            (
                &top,
                "radius (cm)",
                0usize,
                truth.map(|t| 100.0 * t.radius_m),
            ),
            (
                &bottom,
                "length (cm)",
                1usize,
                truth.map(|t| 100.0 * t.length_m),
            ),
        ] {
            let values: Vec<f64> = rows
                .iter()
                .map(|r| if pick == 0 { r.1 } else { r.2 })
                .chain(truth_value)
                .collect();
            let (lo, hi) = values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
            let pad = 0.1 * (hi - lo).max(0.2);
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(50)
                .build_cartesian_2d(0.0..n, (lo - pad)..(hi + pad))?;
            chart.configure_mesh().x_desc("frame").draw()?;
            chart.draw_series(rows.iter().map(|r| {
                Circle::new((r.0, if pick == 0 { r.1 } else { r.2 }), 3, BLUE.filled())
            }))?;
            if let Some(t) = truth_value {
                chart.draw_series(LineSeries::new([(0.0, t), (n, t)], RED))?;
            }
        }
        Ok(())
    })
}
