//! The seed's findings on a reduced count (seed 5.4): experts of rods 1 and 3 trained on short
//! simulated recordings, a gate over them, then the Mounoud & Bower trial: VDNN holds rod 3 and
//! the novel rod 4 nearer the 1.4 V target than PID does, and lifts the decoy (rod 3's look, a
//! quarter of its mass) higher than PID does, which sags.

use perceive::sim::ArmConfig;
use perceive_eval::suite::{run_grasp, GraspExperiment, Suite};
use perceive_train::config::RunConfig;
use perceive_train::fit::Session;

#[path = "../../train/tests/support/record.rs"]
mod support;
use support::{experts_of, repo};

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
