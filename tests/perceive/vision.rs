//! Rod measurement (seed 5.2.4, Table 5.3): the simulated Kinect's frames of the five rods
//! measure within 2 mm (radius) and 5 mm (length) of the truth, the decoy measures as object 3;
//! PCL's real mug capture reads the same from its PCD and from its PNG pair; bad input is a
//! clear error, never a panic.

use std::process::Command;

use perceive::experiment::capture::measure_holding;
use perceive::experiment::Scenario;
use perceive::sim::{rod, ArmConfig, PneumaticArm};
use perceive::vision::capture::CaptureSettings;
use perceive::vision::{
    measure_cloud, measure_frame, ColorImage, DepthImage, Intrinsics, MeasureSettings, Measurement,
    ObjectMode, PointCloud, RgbdFrame, RodSummary,
};

use super::common::repo_path;

const FRAMES: usize = 10;

fn measure_simulated(label: &str, seed: u64) -> RodSummary {
    let truth = rod(label).expect("a seed rod");
    let config = ArmConfig::load(&repo_path("robots/pneumatic_arm.toml")).expect("arm config");
    let urdf = std::fs::read_to_string(repo_path("robots/pneumatic_arm.urdf")).expect("urdf");
    let mut arm = PneumaticArm::new(config, seed).expect("arm");
    let scenario = Scenario::load(&repo_path("scenarios/mounoud_bower.toml")).expect("scenario");
    let settings = CaptureSettings {
        frames: FRAMES,
        ..CaptureSettings::default()
    };
    measure_holding(&mut arm, &urdf, &scenario, &truth, &settings, seed).expect("capture")
}

fn assert_within_target(label: &str) {
    let truth = rod(label).expect("a seed rod");
    let summary = measure_simulated(label, 1);
    assert_eq!(summary.found, FRAMES, "rod {label}: {summary:?}");
    let radius = summary.radius_m.expect("found").mean;
    let length = summary.length_m.expect("found").mean;
    assert!(
        (radius - truth.radius_m).abs() < 0.002,
        "rod {label}: radius {radius} vs {}",
        truth.radius_m
    );
    assert!(
        (length - truth.length_m).abs() < 0.005,
        "rod {label}: length {length} vs {}",
        truth.length_m
    );
}

#[test]
fn rod_1_measures_within_target() {
    assert_within_target("1");
}

#[test]
fn rod_2_measures_within_target() {
    assert_within_target("2");
}

#[test]
fn rod_3_measures_within_target() {
    assert_within_target("3");
}

#[test]
fn rod_4_measures_within_target() {
    assert_within_target("4");
}

#[test]
fn the_decoy_measures_as_object_3() {
    assert_within_target("decoy");
    let decoy = measure_simulated("decoy", 2);
    let three = measure_simulated("3", 2);
    let gap = |a: Option<perceive::vision::measure::MeanSd>,
               b: Option<perceive::vision::measure::MeanSd>| {
        (a.expect("found").mean - b.expect("found").mean).abs()
    };
    assert!(gap(decoy.radius_m, three.radius_m) < 0.001);
    assert!(gap(decoy.length_m, three.length_m) < 0.002);
}

fn mug(path: &str) -> std::path::PathBuf {
    repo_path(&format!("tests/fixtures/pcl-table-cylinders/{path}"))
}

fn found(m: &Measurement) -> (&perceive::vision::CylinderFit, [f64; 4]) {
    match m {
        Measurement::Found {
            cylinder,
            supporting_plane: Some(plane),
            ..
        } => (cylinder, *plane),
        other => panic!("expected a cylinder on a plane: {other:?}"),
    }
}

#[test]
fn the_real_mug_reads_the_same_from_its_pcd_and_its_png_pair() {
    let cloud = PointCloud::read_pcd(&mug("table_scene_mug_stereo_textured.pcd")).expect("pcd");
    assert_eq!((cloud.width, cloud.height), (640, 480));
    assert_eq!(cloud.valid_points(), 209_280);
    let settings = MeasureSettings::default();
    let from_pcd = measure_cloud(&cloud, ObjectMode::Any, &settings).expect("measure");
    let (cylinder, plane) = found(&from_pcd);
    // A mug: about 8 cm across and 10 cm tall, standing on the table.
    assert!((0.035..0.045).contains(&cylinder.radius_m), "{cylinder:?}");
    assert!((0.08..0.12).contains(&cylinder.length_m), "{cylinder:?}");
    let normal = nalgebra::Vector3::new(plane[0], plane[1], plane[2]).normalize();
    let axis = nalgebra::Vector3::from(cylinder.axis);
    assert!(
        normal.dot(&axis).abs() > 10f64.to_radians().cos(),
        "the mug stands on the table: axis {axis:?}, table normal {normal:?}"
    );

    let k = Intrinsics::load(&mug("table_scene_mug_intrinsics.toml")).expect("intrinsics");
    let frame = RgbdFrame::new(
        ColorImage::read_png(&mug("table_scene_mug_stereo_textured_color.png")).expect("color"),
        DepthImage::read_png(
            &mug("table_scene_mug_stereo_textured_depth.png"),
            k.depth_units_per_metre,
        )
        .expect("depth"),
    )
    .expect("pair");
    assert_eq!(frame.depth.valid_pixels(), 209_280);
    let from_png = measure_frame(&frame, &k, ObjectMode::Any, &settings).expect("measure");
    let (other, _) = found(&from_png);
    assert!(
        (other.radius_m - cylinder.radius_m).abs() < 0.001,
        "{other:?} vs {cylinder:?}"
    );
    assert!(
        (other.length_m - cylinder.length_m).abs() < 0.002,
        "{other:?} vs {cylinder:?}"
    );
    // Nothing red in the scene: a clear "no rod", not an error.
    let red = measure_cloud(&cloud, ObjectMode::Red, &settings).expect("measure");
    assert!(red.cylinder().is_none(), "{red:?}");
}

fn perceive() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_perceive"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// Runs `perceive` with `args`, which must succeed; its stdout.
fn succeeds(args: &[&str]) -> String {
    let out = perceive().args(args).output().expect("runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn fails_with(args: &[&str], expected: &str) {
    let out = perceive().args(args).output().expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(err.contains(expected), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
}

fn pair_fails_with(color: &str, depth: &str, intrinsics: &str, expected: &str) {
    fails_with(
        &[
            "measure-rod",
            "--color",
            color,
            "--depth",
            depth,
            "--intrinsics",
            intrinsics,
        ],
        expected,
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).expect("write");
        p.display().to_string()
    };
    let no_z = write(
        "no_z.pcd",
        b"FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2\n",
    );
    fails_with(&["measure-rod", "--pcd", &no_z], "no z field");
    fails_with(
        &["measure-rod", "--pcd", "missing.pcd"],
        "reading missing.pcd",
    );
    let empty = write(
        "empty.pcd",
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\nPOINTS 0\nDATA binary\n",
    );
    fails_with(
        &["measure-rod", "--pcd", &empty, "--object", "any"],
        "no rod found",
    );
    let color = mug("table_scene_mug_stereo_textured_color.png");
    let depth = mug("table_scene_mug_stereo_textured_depth.png");
    let small = dir.path().join("small.png");
    ColorImage::new(320, 240).write_png(&small).expect("png");
    let k = mug("table_scene_mug_intrinsics.toml");
    let (color, depth, small, k) = (
        color.display().to_string(),
        depth.display().to_string(),
        small.display().to_string(),
        k.display().to_string(),
    );
    pair_fails_with(&small, &depth, &k, "colour is 320×240 but depth is 640×480");
    pair_fails_with(&color, &color, &k, "16-bit grayscale");
    let bad_k = write(
        "k.toml",
        b"width = 640\nheight = 480\nfx = 525.0\nfy = -1\ncx = 1\ncy = 1\n",
    );
    pair_fails_with(
        &color,
        &depth,
        &bad_k,
        "fy = -1 must be finite and positive",
    );
    let missing_k = write("k2.toml", b"width = 640\nheight = 480\nfx = 525.0\n");
    pair_fails_with(&color, &depth, &missing_k, "missing field");
    let not_png = write("x.png", b"not a png");
    pair_fails_with(&not_png, &depth, &k, "not a readable PNG");
    pair_fails_with(&color, &depth, &k, "no red blob");
    fails_with(
        &[
            "measure-rod",
            "--scenario",
            "scenarios/mounoud_bower.toml",
            "--rod",
            "9",
        ],
        "--rod \"9\"",
    );
}

#[test]
fn measure_rod_writes_the_same_report_twice() {
    let dir = tempfile::tempdir().expect("temp dir");
    let run = |sub: &str| {
        let out_dir = dir.path().join(sub);
        let out_arg = out_dir.display().to_string();
        let stdout = succeeds(&[
            "measure-rod",
            "--scenario",
            "scenarios/mounoud_bower.toml",
            "--rod",
            "2",
            "--frames",
            "3",
            "--seed",
            "4",
            "-o",
            &out_arg,
        ]);
        assert!(stdout.contains("rod found in 3/3 frames"), "{stdout}");
        for f in [
            "report.md",
            "frames.svg",
            "frame_mask.png",
            "frame_depth_view.png",
        ] {
            assert!(out_dir.join(f).is_file(), "{f} missing");
        }
        (
            std::fs::read(out_dir.join("measurements.json")).expect("json"),
            std::fs::read(out_dir.join("frame_depth.png")).expect("depth"),
        )
    };
    assert_eq!(run("a"), run("b"));
}

#[test]
fn a_recordings_camera_frames_measure_the_rod() {
    let dir = tempfile::tempdir().expect("temp dir");
    let record = |name: &str, frames: &str| {
        let path = dir.path().join(name).display().to_string();
        succeeds(&[
            "record",
            "--scenario",
            "scenarios/mounoud_bower.toml",
            "--object",
            "4",
            "--seed",
            "2",
            "--camera-frames",
            frames,
            "-o",
            &path,
        ]);
        path
    };
    let with_camera = record("camera.mcap", "8");
    let stdout = succeeds(&["measure-rod", "--dataset", &with_camera]);
    assert!(stdout.contains("rod found in 8/8 frames"), "{stdout}");
    assert!(
        stdout.contains("truth radius 2.50 cm, length 27.00 cm"),
        "{stdout}"
    );
    let without = record("no_camera.mcap", "0");
    fails_with(
        &["measure-rod", "--dataset", &without],
        "has no camera frames",
    );
}
