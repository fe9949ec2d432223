//! perceive-train's readers against bad input: the fuzz smoke of its harnesses
//! (perceive_train::fuzzing) on fuzz/corpus/, and the training configurations of the
//! corrupt-input corpus.

use std::path::Path;

#[test]
fn every_training_reader_survives_its_mutated_corpus() {
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz");
    let failures = perceive::robustness::smoke_all(perceive_train::fuzzing::TARGETS, &fuzz);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_corrupt_training_config_is_a_clear_error() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/corrupt");
    let (files, failures) =
        perceive::robustness::check_corrupt(&dir, &["trainconfig"], |_, path| {
            perceive_train::config::RunConfig::load(path)
                .err()
                .map(|e| format!("{e:#}"))
        });
    assert!(files >= 3, "{files} files");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
