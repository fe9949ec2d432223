//! perceive-eval's readers against bad input: the fuzz smoke of its harnesses
//! (perceive_eval::fuzzing) on fuzz/corpus/, and the suite files of the corrupt-input corpus.

use std::path::Path;

#[test]
fn every_evaluation_reader_survives_its_mutated_corpus() {
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz");
    let failures = perceive::robustness::smoke_all(perceive_eval::fuzzing::TARGETS, &fuzz);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_corrupt_suite_is_a_clear_error() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/corrupt");
    let (files, failures) = perceive::robustness::check_corrupt(&dir, &["suite"], |_, path| {
        perceive_eval::suite::Suite::load(path)
            .err()
            .map(|e| format!("{e:#}"))
    });
    assert!(files >= 3, "{files} files");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
