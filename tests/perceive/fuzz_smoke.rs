//! The fuzz smoke of `make test`: each core reader's harness (perceive::robustness) on its
//! committed corpus (fuzz/corpus/NAME/) and seeded mutants of it, without panic or hang, and
//! each with its cargo-fuzz binary.

use std::path::Path;

#[test]
fn every_core_reader_survives_its_mutated_corpus() {
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let failures = perceive::robustness::smoke_all(perceive::robustness::TARGETS, &fuzz);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
