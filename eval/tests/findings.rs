//! The seed's findings on a reduced count (seed 5.4): experts of rods 1 and 3 trained on short
//! simulated recordings, a gate over them, then the Mounoud & Bower trial: VDNN holds rod 3 and
//! the novel rod 4 nearer the 1.4 V target than PID does, and lifts the decoy (rod 3's look, a
//! quarter of its mass) higher than PID does, which sags. And Experiment 1: DNN CT with an
//! expert of rod 4 tracks the free-holding trajectory better than PID.

use perceive::sim::ArmConfig;
use perceive_eval::suite::{run_grasp, run_tracking, GraspExperiment, Suite, TrackingExperiment};
use perceive_train::config::RunConfig;
use perceive_train::fit::Session;

#[path = "../../train/tests/support/record.rs"]
mod support;
use support::{experts_of, record, repo};

fn config() -> RunConfig {
    let mut c: RunConfig = toml::from_str(
        &r#"
[data]
block_seconds = 5.0
[training]
epochs = 12
batch = 128
patience = 4
[physics]
robot = "ROBOT"
"#
        .replace(
            "ROBOT",
            &repo("robots/pneumatic_arm.toml").display().to_string(),
        ),
    )
    .expect("config");
    c.training.seed = 3;
    c
}

#[test]
fn vdnn_anticipates_rods_3_and_4_and_over_lifts_the_decoy() {
    let dir = tempfile::tempdir().expect("temp dir");
    let config = config();
    let (experts, datasets) = experts_of(dir.path(), &["1", "3"], 90.0, &config);
    let mut gate_config = config.clone();
    gate_config.training.learning_rate = 1e-2;
    let gate = dir.path().join("gate");
    perceive_train::gating::train_gating(
        &gate_config,
        &experts,
        &datasets,
        &gate,
        Session::default(),
    )
    .expect("gate");
    let suite = Suite {
        name: "reduced".into(),
        arm: repo("robots/pneumatic_arm.toml"),
        gating: gate,
        empty_hand_expert: None,
        before_grasp: Default::default(),
        seed: 11,
        camera_frames: 6,
        grasps: Vec::new(),
        tracking: None,
    };
    let arm = ArmConfig::load(&suite.arm).expect("arm");
    let grasp = |object: &str| GraspExperiment {
        name: format!("rod {object}"),
        table: String::new(),
        scenario: repo("scenarios/mounoud_bower.toml"),
        object: object.into(),
        trials: 3,
        joint: "elbow_flexion".into(),
        window_secs: 0.5,
        target_volts: 1.4,
        features_from: None,
        seed_vdnn: None,
        seed_pid: None,
    };
    let delta = |e: &perceive_eval::suite::ExperimentResult, c: usize| {
        e.controllers[c].sample.expect("trials").mean
    };
    let three = run_grasp(&suite, &arm, &grasp("3"), &|_| {}).expect("rod 3");
    let (pid, vdnn) = (delta(&three, 0), delta(&three, 1));
    assert!(
        (vdnn - 1.4).abs() < (pid - 1.4).abs(),
        "rod 3: VDNN δ {vdnn} vs PID δ {pid}"
    );
    // Rod 4 was never seen: the gate's features extrapolate from rods 1 and 3.
    let four = run_grasp(&suite, &arm, &grasp("4"), &|_| {}).expect("rod 4");
    let (pid, vdnn) = (delta(&four, 0), delta(&four, 1));
    assert!(
        (vdnn - 1.4).abs() < (pid - 1.4).abs(),
        "rod 4: VDNN δ {vdnn} vs PID δ {pid}"
    );
    let decoy = run_grasp(&suite, &arm, &grasp("decoy"), &|_| {}).expect("decoy");
    let (pid, vdnn) = (delta(&decoy, 0), delta(&decoy, 1));
    assert!(vdnn > pid, "decoy: VDNN δ {vdnn} vs PID δ {pid}");
    assert!(pid < 1.4, "PID sags with the decoy: {pid}");
}

#[test]
fn dnn_ct_tracks_rod_4_better_than_pid() {
    let dir = tempfile::tempdir().expect("temp dir");
    let data = dir.path().join("obj4.mcap");
    record(&data, "4", 90.0, 4);
    let expert = dir.path().join("expert4");
    perceive_train::expert::train_expert(
        &config(),
        std::slice::from_ref(&data),
        &expert,
        Session::default(),
        false,
    )
    .expect("expert");
    let suite = Suite {
        name: "reduced".into(),
        arm: repo("robots/pneumatic_arm.toml"),
        gating: dir.path().join("no-gate"),
        empty_hand_expert: None,
        before_grasp: Default::default(),
        seed: 11,
        camera_frames: 0,
        grasps: Vec::new(),
        tracking: None,
    };
    let arm = ArmConfig::load(&suite.arm).expect("arm");
    let tracking = TrackingExperiment {
        name: "tracking".into(),
        table: String::new(),
        scenario: repo("scenarios/free_holding_120s.toml"),
        object: "4".into(),
        expert,
        trials: 2,
        alpha: 0.01,
        max_delay: 50,
        skip_secs: 3.0,
        seed_dnn: None,
        seed_pid: None,
    };
    let e = run_tracking(&suite, &arm, &tracking, &|_| {}).expect("tracking");
    let rho = |c: usize| e.controllers[c].sample.expect("trials").mean;
    let (pid, dnn) = (rho(0), rho(1));
    assert!(dnn < 0.7 * pid, "ρ: DNN CT {dnn} vs PID {pid}");
    // The report draws the first trials' tracking (Figure 5.11) and lists the expert's fit.
    let out = dir.path().join("report");
    let report = perceive_eval::report::SuiteReport {
        suite: "reduced".into(),
        experiments: vec![e],
    };
    perceive_eval::report::write(&out, &report).expect("report");
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    let svg = std::fs::read_to_string(out.join("tracking_1_4.svg")).expect("tracking plot");
    assert!(svg.contains("desired") && svg.contains("DNN CT"), "{svg}");
    assert!(md.contains("tracking_1_4.svg"), "{md}");
    // (On 90 s of data the network need not beat the physics model yet; the demo's experts,
    // trained on 600 s, do.)
    assert!(
        md.contains("The models' fit")
            && md.contains("the network fits better than the physics model"),
        "{md}"
    );
    let trace = &report.experiments[0].controllers[1].trials[0].tracking_trace;
    assert_eq!(trace.len(), 2000, "20 s at 100 Hz");
    assert!(report.experiments[0].controllers[1].trials[1]
        .tracking_trace
        .is_empty());
}
