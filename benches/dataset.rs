//! Reading plus windowing a recording (target: at least 1 million joint samples per second),
//! and what recording costs the simulation (target: at most 20 % slower).

use std::collections::BTreeMap;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use criterion::{Criterion, Throughput};
use perceive::dataset::messages::{JointState, TfMessage};
use perceive::dataset::transforms::RobotFrames;
use perceive::dataset::{topics, DatasetWriter, Recording, Windows};
use perceive::experiment::scenario::run_scenario_observed;
use perceive::experiment::Scenario;
use perceive::sim::{ArmConfig, PneumaticArm, SimError};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

const MESSAGES: usize = 30_000;
const JOINTS: usize = 9;

fn synthetic(path: &std::path::Path) {
    let mut w = DatasetWriter::create(path, BTreeMap::new()).expect("writer");
    let names: Vec<String> = (0..JOINTS).map(|j| format!("joint_{j}")).collect();
    for i in 0..MESSAGES {
        let t = i as f64 * 0.01;
        w.joint_states(
            topics::JOINT_STATES,
            &JointState {
                stamp_ns: (i as u64) * 10_000_000,
                name: names.clone(),
                position: (0..JOINTS).map(|j| 2.5 + (t + j as f64).sin()).collect(),
                velocity: Vec::new(),
                effort: (0..JOINTS).map(|j| (2.0 * t - j as f64).cos()).collect(),
            },
        )
        .expect("write");
    }
    w.finish().expect("finish");
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("bench.mcap");
    synthetic(&path);
    let mut group = c.benchmark_group("dataset");
    group.throughput(Throughput::Elements((MESSAGES * JOINTS) as u64));
    group.sample_size(20);
    group.bench_function("read_and_window_joint_samples", |b| {
        b.iter(|| {
            let rec = Recording::read(&path).expect("read");
            black_box(Windows::from_recording(&rec, 2, 2).expect("windows").len())
        })
    });
    group.finish();

    // Recording overhead: the same 120 s recording with and without writing every period, as
    // `perceive record` does: joint states, desired, pneumatics and the links' /tf at 50 Hz (both runs
    // create and finish a file, so the fixed cost of its fsync is in both).
    let config = ArmConfig::load(&root().join("robots/pneumatic_arm.toml")).expect("arm");
    let scenario =
        Scenario::load(&root().join("scenarios/free_holding_120s.toml")).expect("scenario");
    let run = |write: bool| {
        let mut arm = PneumaticArm::new(config.clone(), 1).expect("arm");
        let out = dir.path().join("overhead.mcap");
        let mut writer = DatasetWriter::create(&out, BTreeMap::new()).expect("writer");
        let names: Vec<String> = perceive::robot::Robot::joint_names(&arm).to_vec();
        let urdf = std::fs::read_to_string(root().join(&config.urdf)).expect("urdf");
        let mut frames = RobotFrames::new(&urdf, &names).expect("frames");
        let mut periods = 0usize;
        let mut tf = TfMessage {
            stamp_ns: 0,
            transforms: Vec::new(),
        };
        let started = Instant::now();
        run_scenario_observed(
            &mut arm,
            &scenario,
            perceive::sim::rod("3"),
            1,
            |_| {},
            |s| {
                if write {
                    let failed = |e: perceive::dataset::DatasetError| SimError::Command {
                        reason: e.to_string(),
                    };
                    perceive::experiment::record::record_step(&mut writer, &names, s)
                        .map_err(failed)?;
                    if periods.is_multiple_of(2) {
                        let stamp_ns = (s.time_secs * 1e9).round() as u64;
                        frames
                            .moving_into(stamp_ns, s.angles_rad, &mut tf)
                            .map_err(failed)?;
                        writer.transforms(topics::TF, &tf).map_err(failed)?;
                    }
                    periods += 1;
                }
                Ok::<(), SimError>(())
            },
        )
        .expect("run");
        writer.finish().expect("finish");
        started.elapsed().as_secs_f64()
    };
    // Interleaved pairs, so drift of a shared machine falls on both sides alike.
    let (mut plain, mut recording): (Vec<f64>, Vec<f64>) =
        (0..5).map(|_| (run(false), run(true))).unzip();
    plain.sort_by(f64::total_cmp);
    recording.sort_by(f64::total_cmp);
    let (plain, recording) = (plain[2], recording[2]);
    println!(
        "\nrecording overhead: {:.3} s without, {:.3} s with writing for 120 s simulated: {:+.1} % (target ≤ 20 %)",
        plain,
        recording,
        100.0 * (recording / plain - 1.0)
    );
}

fn main() {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"));
    let mut c = Criterion::default()
        .output_directory(&target.join("criterion"))
        .configure_from_args();
    bench(&mut c);
    c.final_summary();
}
