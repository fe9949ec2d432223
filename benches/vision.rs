//! Rod measurement (seed 5.2.4): one simulated 640×480 Kinect frame of rod 3 (the first frame
//! `perceive measure-rod --scenario scenarios/mounoud_bower.toml --rod 3 --seed 1` captures)
//! measured in red mode (OpenCV segmentation + PCL cylinder + refinement), on one OpenCV
//! thread (PCL's calls are single-threaded); PCL's real mug cloud in colour-free mode; and the
//! simulated camera's render of a frame. Prints the median beside the C++ peer
//! (benches/peers/rod_measure.cpp: the same frame through OpenCV + PCL's cylinder-tutorial
//! recipe, built and run by `make bench` into `$PERCEIVE_PEER_DIR/rod_measure.json`) and the
//! issue's target of 30 ms per frame.

use std::path::PathBuf;

use std::hint::black_box;

use criterion::Criterion;
use perceive::experiment::capture::capture_holding;
use perceive::experiment::Scenario;
use perceive::sim::{rod, ArmConfig, PneumaticArm};
use perceive::vision::capture::CaptureSettings;
use perceive::vision::{
    measure_cloud, measure_frame, MeasureSettings, ObjectMode, PointCloud, RgbdFrame,
};

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

#[path = "common/criterion_median.rs"]
mod criterion_median;
use criterion_median::{median_ns, target_dir};

fn first_frame_of_rod_3() -> RgbdFrame {
    let config = ArmConfig::load(&repo("robots/pneumatic_arm.toml")).expect("arm config");
    let urdf = std::fs::read_to_string(repo("robots/pneumatic_arm.urdf")).expect("urdf");
    let mut arm = PneumaticArm::new(config, 1).expect("arm");
    let scenario = Scenario::load(&repo("scenarios/mounoud_bower.toml")).expect("scenario");
    let settings = CaptureSettings {
        frames: 1,
        ..CaptureSettings::default()
    };
    let mut frame = None;
    capture_holding(
        &mut arm,
        &urdf,
        &scenario,
        &rod("3").expect("rod 3"),
        &settings,
        1,
        |captured| {
            frame = Some(captured.frame);
            Ok(())
        },
    )
    .expect("capture");
    frame.expect("one frame")
}

fn median_ms(group: &str, name: &str) -> Option<f64> {
    Some(median_ns(group, name)? / 1e6)
}

fn main() {
    if let Err(e) = opencv::core::set_num_threads(1) {
        eprintln!("could not set OpenCV's thread count: {e}");
    }
    let mut c = Criterion::default()
        .output_directory(&target_dir().join("criterion"))
        .configure_from_args();
    let frame = first_frame_of_rod_3();
    let k = CaptureSettings::default().intrinsics;
    let settings = MeasureSettings::default();
    let cloud = PointCloud::read_pcd(&repo(
        "tests/fixtures/pcl-table-cylinders/table_scene_mug_stereo_textured.pcd",
    ))
    .expect("mug cloud");
    let mut group = c.benchmark_group("vision");
    group.sample_size(30);
    group.bench_function("rod_frame_red", |b| {
        b.iter(|| measure_frame(black_box(&frame), &k, ObjectMode::Red, &settings).expect("ok"))
    });
    group.bench_function("mug_pcd_any", |b| {
        b.iter(|| measure_cloud(black_box(&cloud), ObjectMode::Any, &settings).expect("ok"))
    });
    group.finish();
    c.final_summary();

    let peer_dir = std::env::var_os("PERCEIVE_PEER_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| target_dir().join("peers"));
    let peer_file = peer_dir.join("rod_measure.json");
    let peer: Option<serde_json::Value> = std::fs::read(&peer_file)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok());
    let mine = median_ms("vision", "rod_frame_red");
    let theirs = peer.as_ref().and_then(|p| p["median_ms"].as_f64());
    let fmt = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.2}"));
    println!("\none 640×480 frame of rod 3, red mode, one thread (median, ms):");
    println!(
        "{:<16} {:>10} {:>22} {:>8} {:>8}",
        "", "perceive", "OpenCV+PCL C++ peer", "ratio", "target"
    );
    let ratio = match (mine, theirs) {
        (Some(a), Some(b)) => format!("{:.2}", a / b),
        _ => "—".into(),
    };
    println!(
        "{:<16} {:>10} {:>22} {ratio:>8} {:>8}",
        "rod_frame_red",
        fmt(mine),
        fmt(theirs),
        "30"
    );
    println!(
        "mug_pcd_any      {:>10}   (PCL's real 640×480 stereo cloud, plane + clusters + cylinder)",
        fmt(median_ms("vision", "mug_pcd_any"))
    );
    if peer.is_none() {
        println!(
            "(no peer figures in {}: `make bench` builds and runs the OpenCV + PCL peer)",
            peer_file.display()
        );
    }
}
