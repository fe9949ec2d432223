//! Whole-pipeline replication on a tiny scale: two pipelines, each tuning its gains, recording
//! three rods and the decoy for 20 s, training their experts and a gate, and running a reduced
//! suite, as two shards; the merge decides every finding over the pipelines. A pipeline run
//! again gives the same bytes; a suite without `[replication]`, and a program that is not
//! there, are clear errors.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .expect("the repository")
}

fn bin_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_BIN_EXE_perceive-eval"))
        .parent()
        .expect("bin dir")
        .to_path_buf();
    for program in ["perceive", "perceive-train"] {
        assert!(
            dir.join(program).exists(),
            "{program} is not built beside perceive-eval (run the workspace's tests: cargo test --workspace)"
        );
    }
    dir
}

const SUITE: &str = r#"
name = "tiny replication"
arm = "robots/pneumatic_arm.toml"
gating = "unused"
seed = 500
camera_frames = 0

[tracking]
name = "Experiment 1: trajectory tracking"
table = "Table 5.4"
scenario = "scenarios/free_holding_40s.toml"
object = "4"
expert = "unused"
trials = 2
skip_secs = 3.0

[[grasp]]
name = "Experiment 2: anticipatory forces"
table = "Table 5.6"
scenario = "scenarios/mounoud_bower.toml"
object = "3"
trials = 3
target_volts = 1.4

[[grasp]]
name = "Experiment 4: decoy"
table = "Table 5.8"
scenario = "scenarios/mounoud_bower.toml"
object = "decoy"
trials = 3
target_volts = 1.4

[protocol]
fixed = "for the test"

[[protocol.finding]]
id = "tracking"
claim = "DNN CT tracks better"
experiment = "Experiment 1: trajectory tracking"
test = "paired_t"
expect = "negative"

[[protocol.finding]]
id = "anticipation_rod_3"
claim = "VDNN nearer the target with rod 3"
experiment = "Experiment 2: anticipatory forces"
test = "paired_t"
of = "distance_to_target"
expect = "negative"

[[protocol.finding]]
id = "decoy_lifted_higher"
claim = "VDNN lifts the decoy higher"
experiment = "Experiment 4: decoy"
test = "paired_t"
expect = "positive"

[[protocol.finding]]
id = "network_fits_better"
claim = "the network fits better"
test = "fit_paired_t"
expect = "positive"

[replication]
pipelines = 2
seed = 5
arm = "robots/pneumatic_arm.toml"
tune = ["--scenario", "scenarios/free_holding_40s.toml", "--objects", "1", "--kp", "6", "--ki", "3", "--kd", "0.3"]
record_scenario = "scenarios/free_holding_120s.toml"
record_seconds = 20
rods = ["1", "3", "4"]
gate_rods = ["1", "3"]
decoy_seconds = 20
expert_config = "train/configs/expert.toml"
gating_config = "train/configs/gating.toml"
"#;

fn eval(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_perceive-eval"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("perceive-eval runs")
}

fn ok(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn two_pipelines_as_shards_decide_every_finding() {
    let dir = tempfile::tempdir().expect("temp dir");
    let suite = dir.path().join("suite.toml");
    std::fs::write(&suite, SUITE).expect("suite");
    let work = dir.path().join("work");
    let bins = bin_dir();
    let run_shard = |shard: &str| {
        ok(&eval(&[
            "replicate",
            "--suite",
            suite.to_str().unwrap(),
            "--shard",
            shard,
            "--work",
            work.to_str().unwrap(),
            "--bin-dir",
            bins.to_str().unwrap(),
        ]))
    };
    run_shard("0/2");
    run_shard("1/2");
    let part = work.join("parts").join("part-1-of-2.json");
    let first = std::fs::read(&part).expect("pipeline 1's part");
    // Each pipeline kept what it made: its tuned arm, recordings, experts, gate and log.
    for k in 0..2 {
        let p = work.join(format!("pipeline-{k}"));
        for f in [
            "tuning/arm.toml",
            "free_holding_obj3.mcap",
            "free_holding_objdecoy.mcap",
            "expert_obj4/model.safetensors",
            "gating/model.safetensors",
            "pipeline.log",
        ] {
            assert!(p.join(f).exists(), "pipeline {k} has no {f}");
        }
    }
    let report = dir.path().join("report");
    ok(&eval(&[
        "replicate-merge",
        work.join("parts").to_str().unwrap(),
        "-o",
        report.to_str().unwrap(),
    ]));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(report.join("results.json")).expect("results"))
            .expect("json");
    assert_eq!(json["pipelines"], 2);
    let findings = json["findings"].as_array().expect("findings");
    assert_eq!(findings.len(), 4);
    for f in findings {
        let holding = f["pipelines_holding"].as_u64().expect("pipelines_holding");
        assert!(holding <= 2, "{f}");
        assert_eq!(f["pipelines_needed"], 2, "two thirds of 2, rounded up");
        assert_eq!(f["holds"].as_bool(), Some(holding == 2), "{f}");
        for field in ["test", "p", "p_holm", "effect_size", "ci95"] {
            assert!(f.get(field).is_some(), "{field} missing in {f}");
        }
        assert_eq!(f["per_pipeline"].as_array().map(Vec::len), Some(2), "{f}");
    }
    let md = std::fs::read_to_string(report.join("report.md")).expect("report.md");
    assert!(
        md.contains("2 independent pipelines") && md.contains("pipelines holding"),
        "{md}"
    );
    for f in [
        "pipelines_1.svg",
        "pooled/report.md",
        "pipeline-0/report.md",
        "pipeline-1/results.json",
    ] {
        assert!(report.join(f).exists(), "the report has no {f}");
    }
    // The same pipeline again: the same bytes.
    run_shard("1/2");
    assert!(
        std::fs::read(&part).expect("again") == first,
        "pipeline 1 differs when run again"
    );
    // A merge with a pipeline missing is refused, naming the count.
    std::fs::remove_file(work.join("parts").join("part-0-of-2.json")).expect("remove");
    let out = eval(&[
        "replicate-merge",
        work.join("parts").to_str().unwrap(),
        "-o",
        dir.path().join("partial").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(!dir.path().join("partial").join("results.json").exists());
}

/// `perceive-eval replicate --suite SUITE --work WORK -o OUT` and `extra`: its stderr, after
/// checking that it failed.
fn refused(suite: &Path, work: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "replicate",
        "--suite",
        suite.to_str().unwrap(),
        "--work",
        work.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let run = eval(&args);
    assert!(!run.status.success(), "{suite:?} {extra:?} was accepted");
    String::from_utf8_lossy(&run.stderr).into_owned()
}

#[test]
fn replication_errors_name_what_is_wrong() {
    let dir = tempfile::tempdir().expect("temp dir");
    let without = dir.path().join("without.toml");
    let text = SUITE.split("[replication]").next().expect("head");
    std::fs::write(&without, text).expect("suite");
    let (work, r) = (dir.path().join("work"), dir.path().join("r"));
    let err = refused(&without, &work, &r, &[]);
    assert!(err.contains("no [replication]"), "{err}");
    let with = dir.path().join("with.toml");
    std::fs::write(&with, SUITE).expect("suite");
    let err = refused(
        &with,
        &work,
        &r,
        &["--bin-dir", dir.path().to_str().unwrap()],
    );
    assert!(
        err.contains("pipeline 0") && err.contains("perceive record"),
        "{err}"
    );
    assert!(!r.exists());
    // A rule naming an experiment the suite does not run.
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        SUITE.replace(
            "experiment = \"Experiment 4: decoy\"",
            "experiment = \"Experiment 9\"",
        ),
    )
    .expect("suite");
    let err = refused(&bad, &work, &r, &[]);
    assert!(
        err.contains("Experiment 9") && err.contains("[protocol]"),
        "{err}"
    );
}
