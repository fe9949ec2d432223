//! Experiment suites on the simulated arm: a suite with seeded stand-in checkpoints (the arm's
//! nine joints, small random weights) runs PID and VDNN trials, measures δ (5.15), writes its
//! report and results, and gives the same bytes twice; a run SIGKILLed mid-way leaves only
//! whole files; bad suites are clear errors.

use std::collections::BTreeMap;
use std::path::Path;

use perceive::checkpoint::{
    to_bytes, Architecture, ExpertArchitecture, ExpertRef, GateOutput, GatingArchitecture,
    InputForm, Manifest, ModelKind, Normalisation, FORMAT,
};
use perceive::sim::{ArmConfig, PneumaticArm, Robot};

fn repo(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

fn joint_names() -> Vec<String> {
    let config = ArmConfig::load(&repo("robots/pneumatic_arm.toml")).expect("arm");
    PneumaticArm::new(config, 0)
        .expect("arm")
        .joint_names()
        .to_vec()
}

fn manifest(kind: ModelKind, architecture: Architecture, names: &[String]) -> Manifest {
    let j = names.len();
    Manifest {
        format: FORMAT.into(),
        kind,
        architecture,
        input_form: InputForm::Potentiometer,
        window_before: 2,
        window_after: 2,
        joint_names: names.to_vec(),
        feature_names: Vec::new(),
        normalisation: Normalisation {
            input_mean: vec![2.5; j * 5],
            input_std: vec![0.5; j * 5],
            target_mean: vec![0.0; j],
            target_std: vec![0.05; j],
            feature_mean: Vec::new(),
            feature_std: Vec::new(),
        },
        datasets: Vec::new(),
        experts: Vec::new(),
        git_revision: "test".into(),
        software_version: "test".into(),
        seed: 1,
        epochs: 0,
        metrics: BTreeMap::new(),
    }
}

/// Three stand-in experts under a softmax gate, in `dir`.
fn stand_in_checkpoints(dir: &Path) {
    let names = joint_names();
    let arch = ExpertArchitecture {
        joints: names.len(),
        width: 5,
        branch: vec![10, 5],
        trunk: vec![20],
        features: 0,
    };
    let mut refs = Vec::new();
    for k in 0..3u64 {
        let t = perceive_train::network::initial_values(&arch.tensors(), 20 + k);
        let m = manifest(
            ModelKind::Expert,
            Architecture::Expert(arch.clone()),
            &names,
        );
        let bytes = to_bytes(&m, &t).expect("bytes");
        let d = dir.join(format!("expert{k}"));
        std::fs::create_dir_all(&d).expect("dir");
        std::fs::write(d.join("model.safetensors"), &bytes).expect("write");
        refs.push(ExpertRef {
            dir: format!("../expert{k}"),
            sha256: perceive::checkpoint::sha256_hex(&bytes),
        });
    }
    let gate = GatingArchitecture {
        features: 2,
        hidden: vec![6],
        experts: 3,
        output: GateOutput::Softmax,
    };
    let t = perceive_train::network::initial_values(&gate.tensors(), 30);
    let mut m = manifest(ModelKind::Gating, Architecture::Gating(gate), &names);
    m.feature_names = vec!["rod_length_m".into(), "rod_radius_m".into()];
    m.normalisation.input_mean.clear();
    m.normalisation.input_std.clear();
    m.normalisation.feature_mean = vec![0.2, 0.025];
    m.normalisation.feature_std = vec![0.04, 0.002];
    m.experts = refs;
    let d = dir.join("gate");
    std::fs::create_dir_all(&d).expect("dir");
    std::fs::write(
        d.join("model.safetensors"),
        to_bytes(&m, &t).expect("bytes"),
    )
    .expect("write");
}

fn suite_text(dir: &Path, trials: usize) -> String {
    format!(
        r#"name = "test suite"
arm = "{arm}"
gating = "{gate}"
empty_hand_expert = "{empty}"
before_grasp = "empty_hand"
seed = 5
camera_frames = 4

[[grasp]]
name = "Experiment 2: anticipatory forces"
table = "Table 5.6"
scenario = "{scenario}"
object = "3"
trials = {trials}
target_volts = 1.4
seed_vdnn = {{ mean = 1.22, sd = 0.028 }}
seed_pid = {{ mean = 0.82, sd = 0.029 }}
"#,
        arm = repo("robots/pneumatic_arm.toml").display(),
        gate = dir.join("gate").display(),
        empty = dir.join("expert0").display(),
        scenario = repo("scenarios/mounoud_bower.toml").display(),
    )
}

fn run(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_perceive-eval"))
        .current_dir(repo(""))
        .args(args)
        .output()
        .expect("runs")
}

#[test]
fn a_suite_runs_pid_and_vdnn_trials_and_reports_them_the_same_twice() {
    let dir = tempfile::tempdir().expect("temp dir");
    stand_in_checkpoints(dir.path());
    let suite = dir.path().join("suite.toml");
    std::fs::write(&suite, suite_text(dir.path(), 3)).expect("suite");
    let results = |name: &str| {
        let out_dir = dir.path().join(name);
        let out = run(&[
            "run",
            "--suite",
            &suite.display().to_string(),
            "-o",
            &out_dir.display().to_string(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let md = std::fs::read_to_string(out_dir.join("report.md")).expect("report");
        assert!(md.contains("Table 5.6") && md.contains("| VDNN |"), "{md}");
        assert!(out_dir.join("elbow_1_3.svg").is_file());
        // the arm strip: six keyframes, the rod drawn once it is held
        let strip = std::fs::read_to_string(out_dir.join("arm_1_3.svg")).expect("arm strip");
        assert!(md.contains("arm_1_3.svg"), "{md}");
        assert_eq!(strip.matches("t = ").count(), 6, "six keyframes");
        assert!(strip.contains("t = -1.0 s") && strip.contains("t = +1.5 s"));
        assert!(strip.contains("#FF0000"), "the held rod is drawn in red");
        (
            std::fs::read(out_dir.join("results.json")).expect("results"),
            strip,
        )
    };
    let (a, strip) = results("a");
    assert_eq!((a.clone(), strip), results("b"));
    let json: serde_json::Value = serde_json::from_slice(&a).expect("json");
    let controllers = &json["experiments"][0]["controllers"];
    for c in 0..2 {
        let trials = controllers[c]["trials"].as_array().expect("trials");
        assert_eq!(trials.len(), 3);
        for t in trials {
            let delta = t["measure"].as_f64().expect("δ");
            assert!((0.5..2.0).contains(&delta), "δ {delta}");
            assert_eq!(t["fallbacks"].as_u64(), Some(0));
            assert_eq!(t["around_grasp"].as_array().map(Vec::len), Some(300));
        }
    }
    // The camera measured rod 3 for the gate.
    let features = json["experiments"][0]["features"]
        .as_array()
        .expect("features");
    assert!((features[0].as_f64().expect("length") - 0.23).abs() < 0.005);
}

#[test]
fn bad_suites_are_clear_errors() {
    let dir = tempfile::tempdir().expect("temp dir");
    let bad = |text: &str, expected: &str| {
        let suite = dir.path().join("bad.toml");
        std::fs::write(&suite, text).expect("suite");
        let out = run(&[
            "run",
            "--suite",
            &suite.display().to_string(),
            "-o",
            "/tmp/unused",
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(expected), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    };
    let good = suite_text(dir.path(), 3);
    bad(
        &good.replace("trials = 3", "trials = 1"),
        "at least 2 trials",
    );
    bad(
        &good.replace("object = \"3\"", "object = \"9\""),
        "unknown rod",
    );
    bad(
        &good.replace("target_volts = 1.4\n", ""),
        "missing field `target_volts`",
    );
    bad(&good, "gate");
}

#[test]
fn a_killed_suite_run_leaves_only_whole_files() {
    use rand::{Rng, SeedableRng};
    let dir = tempfile::tempdir().expect("temp dir");
    stand_in_checkpoints(dir.path());
    let suite = dir.path().join("suite.toml");
    std::fs::write(&suite, suite_text(dir.path(), 2)).expect("suite");
    let command = |out: &Path| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_perceive-eval"));
        c.current_dir(repo(""))
            .arg("run")
            .arg("--suite")
            .arg(&suite)
            .arg("-o")
            .arg(out);
        c
    };
    let whole = dir.path().join("whole");
    let start = std::time::Instant::now();
    assert!(command(&whole).status().expect("runs").success());
    let took = start.elapsed();
    let killed = dir.path().join("killed");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
    let mut kills = 0;
    for round in 0..4 {
        let after = took.mul_f64(rng.random_range(0.2..1.0));
        let ended = perceive::robustness::run_killed(&mut command(&killed), after).expect("runs");
        kills += usize::from(ended.is_none());
        let (_, failures) = perceive::robustness::check_outputs(&killed);
        assert!(
            failures.is_empty(),
            "round {round}, killed after {after:?}: {}",
            failures.join("\n")
        );
    }
    assert!(kills >= 1, "no run was killed (one takes {took:?})");
    // A run after the kills writes the uninterrupted run's results.
    assert!(command(&killed).status().expect("runs").success());
    let results = |d: &Path| std::fs::read(d.join("results.json")).expect("results");
    assert!(results(&whole) == results(&killed));
}
