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
use perceive::robot::Robot;
use perceive::sim::{ArmConfig, PneumaticArm};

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
        assert!(
            md.contains("## Visual features (Table 5.3)") && md.contains("| 3 | 2"),
            "{md}"
        );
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
        let ended = perceive_test_support::run_killed(&mut command(&killed), after).expect("runs");
        kills += usize::from(ended.is_none());
        let (_, failures) = perceive_test_support::check_outputs(&killed);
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

/// Every file under `dir` (relative path → bytes).
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for entry in std::fs::read_dir(dir).expect("dir") {
        let path = entry.expect("entry").path();
        let name = path
            .file_name()
            .expect("name")
            .to_string_lossy()
            .to_string();
        out.insert(name, std::fs::read(&path).expect("file"));
    }
    out
}

#[test]
fn a_suite_run_as_three_shards_merges_into_the_whole_runs_report() {
    let dir = tempfile::tempdir().expect("temp dir");
    stand_in_checkpoints(dir.path());
    // Two experiments, so the shards' trials cross from one to the next.
    let decoy = suite_text(dir.path(), 3)
        .split("[[grasp]]")
        .nth(1)
        .expect("grasp")
        .replace("Experiment 2: anticipatory forces", "Experiment 4: decoy")
        .replace("object = \"3\"", "object = \"decoy\"");
    let text = format!("{}[[grasp]]{decoy}", suite_text(dir.path(), 3));
    let suite = dir.path().join("suite.toml");
    std::fs::write(&suite, text).expect("suite");
    let suite_arg = suite.display().to_string();
    let path = |name: &str| dir.path().join(name).display().to_string();
    let ok = |out: std::process::Output| {
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        out
    };
    ok(run(&["run", "--suite", &suite_arg, "-o", &path("whole")]));
    for k in 0..3 {
        let shard = format!("{k}/3");
        let out = ok(run(&[
            "run",
            "--suite",
            &suite_arg,
            "--shard",
            &shard,
            "-o",
            &path("parts"),
        ]));
        assert!(String::from_utf8_lossy(&out.stdout).contains(&format!("part-{k}-of-3.json")));
    }
    // 2 experiments × 2 controllers × 3 trials = 12 trials, four per shard.
    for k in 0..3 {
        let part: serde_json::Value = serde_json::from_slice(
            &std::fs::read(dir.path().join(format!("parts/part-{k}-of-3.json"))).expect("part"),
        )
        .expect("json");
        let trials: usize = part["part"]["experiments"]
            .as_array()
            .expect("experiments")
            .iter()
            .flat_map(|e| e["trials"].as_array().expect("trials").iter())
            .map(|c| c.as_array().expect("trials").len())
            .sum();
        assert_eq!(trials, 4, "shard {k}");
    }
    ok(run(&["merge", &path("parts"), "-o", &path("merged")]));
    let (whole, merged) = (
        tree(&dir.path().join("whole")),
        tree(&dir.path().join("merged")),
    );
    assert_eq!(
        whole.keys().collect::<Vec<_>>(),
        merged.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in &whole {
        assert!(
            merged[name] == *bytes,
            "{name} differs between the whole and the merged run"
        );
    }

    // What merge refuses, naming the problem.
    let refused = |args: &[&str], expected: &str| {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(expected), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    };
    let part = |k: usize| path(&format!("parts/part-{k}-of-3.json"));
    refused(
        &["merge", &part(0), &part(1), "-o", &path("m1")],
        "shard 2/3 is missing",
    );
    refused(
        &["merge", &part(0), &path("parts"), "-o", &path("m2")],
        "are both shard 0/3",
    );
    ok(run(&[
        "run",
        "--suite",
        &suite_arg,
        "--trials",
        "2",
        "--shard",
        "1/3",
        "-o",
        &path("other"),
    ]));
    refused(
        &[
            "merge",
            &part(0),
            &path("other/part-1-of-3.json"),
            &part(2),
            "-o",
            &path("m3"),
        ],
        "differ",
    );
    std::fs::write(
        dir.path().join("torn.json"),
        b"{\"format\": \"perceive-eval suite",
    )
    .expect("torn");
    refused(
        &["merge", &path("torn.json"), "-o", &path("m4")],
        "torn.json",
    );
    refused(
        &["merge", &path("whole"), "-o", &path("m5")],
        "no part-*.json",
    );
    for bad in ["3/3", "1", "a/2", "0/0"] {
        refused(
            &[
                "run",
                "--suite",
                &suite_arg,
                "--shard",
                bad,
                "-o",
                &path("m6"),
            ],
            "expected K/N",
        );
    }
    assert!(!dir.path().join("m1").exists() && !dir.path().join("m6").exists());
}

/// The fenced code block of `docs/cluster.md` whose first line is `# NAME…`.
fn cluster_example(name: &str) -> String {
    let doc = std::fs::read_to_string(repo("docs/cluster.md")).expect("docs/cluster.md");
    let blocks: Vec<&str> = doc.split("```").skip(1).step_by(2).collect();
    let block = blocks
        .iter()
        .find_map(|b| {
            let body = b.split_once('\n')?.1;
            let lines: Vec<&str> = body.lines().collect();
            let first = lines.iter().find(|l| !l.starts_with("#!"))?;
            first.starts_with(&format!("# {name}")).then_some(body)
        })
        .unwrap_or_else(|| panic!("docs/cluster.md has no example {name}"));
    block.to_string()
}

/// Runs `script` with `shell` (as the job runner would) in the repository, with the binaries
/// on PATH and `env` set.
fn run_example(shell: &str, script: &str, env: &[(&str, String)]) {
    let bin = Path::new(env!("CARGO_BIN_EXE_perceive-eval"))
        .parent()
        .expect("bin dir")
        .to_path_buf();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = std::process::Command::new(shell)
        .arg("-c")
        .arg(script)
        .current_dir(repo(""))
        .env("PATH", path)
        .envs(env.iter().map(|(k, v)| (*k, v.as_str())))
        .output()
        .expect("bash");
    assert!(
        out.status.success(),
        "{script}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_cluster_examples_run_shards_and_merge_into_the_whole_runs_report() {
    let dir = tempfile::tempdir().expect("temp dir");
    stand_in_checkpoints(dir.path());
    let suite = dir.path().join("suite.toml");
    std::fs::write(&suite, suite_text(dir.path(), 3)).expect("suite");
    let at = |name: &str| dir.path().join(name).display().to_string();
    let whole = run(&["run", "--suite", &at("suite.toml"), "-o", &at("whole")]);
    assert!(
        whole.status.success(),
        "{}",
        String::from_utf8_lossy(&whole.stderr)
    );
    let same_as_whole = |report: &str| {
        let (a, b) = (
            tree(&dir.path().join("whole")),
            tree(&dir.path().join(report)),
        );
        assert!(a == b, "{report} differs from the whole run's report");
    };

    // Slurm: the array's size from its #SBATCH line, each task with its id and the count.
    let shards = cluster_example("suite-shards.sbatch");
    let array = shards
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --array="))
        .expect("an #SBATCH --array line");
    let (first, last) = array.split_once('-').expect("a range");
    assert_eq!(first, "0", "Slurm task ids must count from 0 as shards do");
    let tasks: usize = last.parse::<usize>().expect("a number") + 1;
    for task in 0..tasks {
        run_example(
            "bash",
            &shards,
            &[
                ("SLURM_ARRAY_TASK_ID", task.to_string()),
                ("SLURM_ARRAY_TASK_COUNT", tasks.to_string()),
                ("SUITE", at("suite.toml")),
                ("PARTS", at("slurm_parts")),
            ],
        );
    }
    run_example(
        "bash",
        &cluster_example("suite-merge.sbatch"),
        &[("PARTS", at("slurm_parts")), ("REPORT", at("slurm_report"))],
    );
    same_as_whole("slurm_report");
    let doc = std::fs::read_to_string(repo("docs/cluster.md")).expect("doc");
    assert!(doc.contains("sbatch --dependency=afterok:\"$array\" suite-merge.sbatch"));

    // Kubernetes: an indexed Job's pods with JOB_COMPLETION_INDEX, then the merge Job.
    let job = |name: &str| -> serde_yaml::Value {
        serde_yaml::from_str(&cluster_example(name)).expect("YAML")
    };
    let container = |v: &serde_yaml::Value| v["spec"]["template"]["spec"]["containers"][0].clone();
    let env_of = |c: &serde_yaml::Value, overrides: &[(&str, String)]| -> Vec<(String, String)> {
        let mut env: Vec<(String, String)> = c["env"]
            .as_sequence()
            .expect("env")
            .iter()
            .map(|e| {
                let name = e["name"].as_str().expect("name").to_string();
                let value = overrides.iter().find(|(k, _)| *k == name).map_or_else(
                    || e["value"].as_str().expect("value").to_string(),
                    |(_, v)| v.clone(),
                );
                (name, value)
            })
            .collect();
        env.sort();
        env
    };
    let script_of = |c: &serde_yaml::Value| {
        assert_eq!(
            c["command"].as_sequence().map(|s| s.len()),
            Some(2),
            "command is a shell and -c"
        );
        c["args"][0].as_str().expect("the script").to_string()
    };
    let shards = job("suite-shards.yaml");
    assert_eq!(shards["kind"].as_str(), Some("Job"));
    assert_eq!(shards["spec"]["completionMode"].as_str(), Some("Indexed"));
    let completions = shards["spec"]["completions"].as_u64().expect("completions") as usize;
    let pod = container(&shards);
    let overrides = [("SUITE", at("suite.toml")), ("PARTS", at("k8s_parts"))];
    let env = env_of(&pod, &overrides);
    assert!(
        env.iter()
            .any(|(k, v)| k == "SHARDS" && *v == completions.to_string()),
        "SHARDS must equal completions: {env:?}"
    );
    for index in 0..completions {
        let mut vars: Vec<(&str, String)> =
            env.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
        vars.push(("JOB_COMPLETION_INDEX", index.to_string()));
        run_example("sh", &script_of(&pod), &vars);
    }
    let merge = job("suite-merge.yaml");
    let pod = container(&merge);
    let env = env_of(
        &pod,
        &[("PARTS", at("k8s_parts")), ("REPORT", at("k8s_report"))],
    );
    let vars: Vec<(&str, String)> = env.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
    run_example("sh", &script_of(&pod), &vars);
    same_as_whole("k8s_report");
}

#[test]
fn trials_that_blow_up_are_reported_as_failures_not_crashes() {
    // An elbow gain far past stability: every trial blows up. The suite reports the failures,
    // with no sample and no test, and writes its report.
    let dir = tempfile::tempdir().expect("temp dir");
    stand_in_checkpoints(dir.path());
    let arm_text = std::fs::read_to_string(repo("robots/pneumatic_arm.toml")).expect("arm");
    let unstable = arm_text
        .replace(
            "urdf = \"pneumatic_arm.urdf\"",
            &format!(
                "urdf = {:?}",
                repo("robots/pneumatic_arm.urdf").display().to_string()
            ),
        )
        .replace("kp = 6\n", "kp = 900\n");
    assert_ne!(unstable, arm_text, "the arm file sets kp = 6");
    let arm = dir.path().join("unstable.toml");
    std::fs::write(&arm, unstable).expect("arm");
    // The rod's features from a recording on the stable arm (the camera measures it there).
    let recording = dir.path().join("rod3.mcap");
    let perceive = Path::new(env!("CARGO_BIN_EXE_perceive-eval")).with_file_name("perceive");
    let recorded = std::process::Command::new(&perceive)
        .current_dir(repo(""))
        .args([
            "record",
            "--scenario",
            "scenarios/mounoud_bower.toml",
            "--object",
            "3",
        ])
        .args(["--camera-frames", "4", "-o"])
        .arg(&recording)
        .output()
        .expect("perceive record (built with the workspace)");
    assert!(
        recorded.status.success(),
        "{}",
        String::from_utf8_lossy(&recorded.stderr)
    );
    let suite = dir.path().join("suite.toml");
    let text = suite_text(dir.path(), 2)
        .replace(
            &format!("arm = \"{}\"", repo("robots/pneumatic_arm.toml").display()),
            &format!("arm = \"{}\"", arm.display()),
        )
        .replace(
            "target_volts = 1.4\n",
            &format!(
                "target_volts = 1.4\nfeatures_from = {:?}\n",
                recording.display().to_string()
            ),
        );
    std::fs::write(&suite, text).expect("suite");
    let out_dir = dir.path().join("report");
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
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("results.json")).expect("results"))
            .expect("json");
    let trials = json["experiments"][0]["controllers"][0]["trials"]
        .as_array()
        .expect("trials");
    assert!(
        trials.iter().all(
            |t| t["failure"].as_str().is_some_and(|f| f.contains("blew up"))
                && t["measure"].is_null()
        ),
        "{trials:?}"
    );
    assert!(json["experiments"][0]["controllers"][0]["sample"].is_null());
    let md = std::fs::read_to_string(out_dir.join("report.md")).expect("report");
    assert!(md.contains("failed (blew up)"), "{md}");
}
