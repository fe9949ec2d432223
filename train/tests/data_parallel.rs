//! Data-parallel training (`training.devices`, `--devices`): the same seed on one device and on
//! several gives the same model up to float rounding, on CPU (Flex) workers; a run on several
//! devices repeats its bytes; a bad device list is refused by name.

use std::path::Path;
use std::process::Command;

use perceive::checkpoint::{CheckpointFile, WEIGHTS_FILE};
use perceive_train::config::RunConfig;
use perceive_train::fit::{split_rows, Session};

#[path = "support/record.rs"]
mod support;
use support::{experts_of, record, small_config_text};

fn config_on(devices: &[&str]) -> RunConfig {
    let mut config: RunConfig = toml::from_str(&small_config_text(3)).unwrap();
    config.training.devices = devices.iter().map(|d| d.to_string()).collect();
    config
}

/// The largest weight difference between two runs, relative to the largest weight.
fn relative_difference(a: &Path, b: &Path) -> f64 {
    let (a, b) = (
        CheckpointFile::open(a).unwrap(),
        CheckpointFile::open(b).unwrap(),
    );
    let (mut diff, mut scale) = (0.0f64, 0.0f64);
    for (name, ta) in &a.tensors {
        let tb = &b.tensors[name];
        assert_eq!(ta.shape, tb.shape, "{name}");
        for (x, y) in ta.values.iter().zip(&tb.values) {
            diff = diff.max(f64::from((x - y).abs()));
            scale = scale.max(f64::from(x.abs()));
        }
    }
    diff / scale
}

#[test]
fn the_batch_splits_into_near_equal_contiguous_parts() {
    let rows: Vec<usize> = (0..10).collect();
    let parts = split_rows(&rows, 3);
    assert_eq!(parts, vec![&rows[0..4], &rows[4..7], &rows[7..10]]);
    assert_eq!(
        split_rows(&rows[..2], 4).len(),
        2,
        "idle devices get no part"
    );
    assert_eq!(split_rows(&rows, 1), vec![&rows[..]]);
}

#[test]
fn several_cpu_devices_train_the_one_device_model() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("obj1.mcap");
    record(&data, "1", 40.0, 1);
    let train = |devices: &[&str], name: &str| {
        let out = dir.path().join(name);
        let r = perceive_train::expert::train_expert(
            &config_on(devices),
            std::slice::from_ref(&data),
            &out,
            Session::default(),
            false,
        )
        .unwrap();
        (out, r)
    };
    let (one, r1) = train(&[], "one");
    let (three, r3) = train(&["flex", "flex", "flex"], "three");
    let d = relative_difference(&one, &three);
    eprintln!("expert: 1 device against 3, weights differ by {d:e} of their scale");
    assert!(d < 1e-5, "weights differ by {d:e} of their scale");
    assert!(
        (r1.network.overall_r - r3.network.overall_r).abs() < 1e-3,
        "r {} against {}",
        r1.network.overall_r,
        r3.network.overall_r
    );
    // Not the same bytes as one device (the sums are split), but the same bytes every time.
    let (again, _) = train(&["flex", "flex", "flex"], "again");
    let weights = |d: &Path| std::fs::read(d.join(WEIGHTS_FILE)).unwrap();
    assert!(
        weights(&three) == weights(&again),
        "two 3-device runs differ"
    );

    // The gate trains data-parallel too.
    let (experts, datasets) = experts_of(dir.path(), &["1", "3"], 40.0, &config_on(&[]));
    let gate = |devices: &[&str], name: &str| {
        let out = dir.path().join(name);
        perceive_train::gating::train_gating(
            &config_on(devices),
            &experts,
            &datasets,
            &out,
            Session::default(),
        )
        .unwrap();
        out
    };
    let d = relative_difference(&gate(&[], "gate1"), &gate(&["flex", "flex"], "gate2"));
    eprintln!("gate: 1 device against 2, weights differ by {d:e} of their scale");
    assert!(d < 1e-5, "gate weights differ by {d:e} of their scale");
}

#[test]
fn bad_device_lists_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("run.toml");
    std::fs::write(&config, small_config_text(1)).unwrap();
    let data = dir.path().join("obj1.mcap");
    record(&data, "1", 12.0, 1);
    let run = |devices: &str| {
        Command::new(env!("CARGO_BIN_EXE_perceive-train"))
            .args(["expert", "--dataset"])
            .arg(&data)
            .arg("--config")
            .arg(&config)
            .arg("--out")
            .arg(dir.path().join("out"))
            .args(["--devices", devices])
            .output()
            .unwrap()
    };
    let out = run("flex,tpu");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("tpu"), "{err}");
    let many = vec!["flex"; 129].join(",");
    let out = run(&many);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("129 devices"),
        "{err}"
    );
    assert!(!dir.path().join("out/model.safetensors").exists());
    // Two CPU workers from the command line train.
    let out = run("flex,flex");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    CheckpointFile::open(&dir.path().join("out")).unwrap();
}
