//! perceive-train's readers against bad input: the training configurations of the corrupt-input
//! corpus (its fuzz harness runs in fuzz/harness's smoke).

use std::path::Path;

#[test]
fn every_corrupt_training_config_is_a_clear_error() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/corrupt");
    let (files, failures) =
        perceive_test_support::check_corrupt(&dir, &["trainconfig"], |_, path| {
            perceive_train::config::RunConfig::load(path)
                .err()
                .map(|e| format!("{e:#}"))
        });
    assert!(files >= 3, "{files} files");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn an_endless_training_config_is_refused_at_the_bound() {
    let error = format!(
        "{:#}",
        perceive_train::config::RunConfig::load(Path::new("/dev/zero")).expect_err("accepted")
    );
    assert!(
        error.contains("/dev/zero") && error.contains("larger than 256 MiB"),
        "{error}"
    );
}

#[test]
fn device_lists_are_checked_when_the_config_is_read() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/corrupt");
    for (file, says) in [
        (
            "trainconfig_more_devices_than_rows.toml",
            "training.devices lists 3 devices, more than a minibatch of 2 rows",
        ),
        ("trainconfig_unknown_device.toml", "training.devices"),
        ("trainconfig_unknown_device.toml", "unknown device \"tpu\""),
    ] {
        let error = perceive_train::config::RunConfig::load(&dir.join(file))
            .err()
            .map(|e| format!("{e:#}"))
            .unwrap_or_default();
        assert!(
            error.contains(says),
            "{file}: {error:?} does not say {says:?}"
        );
    }
    let valid = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz/corpus/train_config/expert_data_parallel.toml");
    let text = std::fs::read(&valid).expect("the data-parallel seed");
    let tmp = tempfile::NamedTempFile::with_suffix(".toml").expect("a temporary file");
    std::fs::write(tmp.path(), &text[1..]).expect("writing the config");
    let config = perceive_train::config::RunConfig::load(tmp.path()).expect("a valid config");
    assert_eq!(config.training.devices, ["flex", "cpu", "cuda:1", "wgpu:0"]);
}
