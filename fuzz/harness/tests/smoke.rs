//! The fuzz smoke of `make test`: every reader's harness on its committed seed corpus
//! (fuzz/corpus/NAME/) and seeded mutants of it, then on every input of its grown corpus
//! (fuzz/grown/NAME.tar.gz), without panic or hang, and each with its cargo-fuzz binary.

use std::path::{Path, PathBuf};

/// The repository root, made the working directory as under `make fuzz`, so that the paths
/// inside inputs (a tune part's arm, `robots/pneumatic_arm.urdf`) resolve as they do there.
fn repository_root() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    std::env::set_current_dir(&root).expect("the repository root");
    root
}

#[test]
fn every_reader_survives_its_mutated_and_grown_corpus() {
    let fuzz = repository_root().join("fuzz");
    let failures = perceive_fuzz_harness::smoke_all(perceive_fuzz_harness::TARGETS, &fuzz);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_target_has_a_seed_corpus_and_every_archive_a_target() {
    let fuzz = repository_root().join("fuzz");
    for target in perceive_fuzz_harness::TARGETS {
        assert!(
            fuzz.join("corpus").join(target.name).is_dir(),
            "target {} has no seed corpus",
            target.name
        );
    }
    for entry in std::fs::read_dir(fuzz.join("grown")).expect("fuzz/grown") {
        let name = entry
            .expect("entry")
            .file_name()
            .to_string_lossy()
            .into_owned();
        let target = name.strip_suffix(".tar.gz").unwrap_or(&name);
        assert!(
            perceive_fuzz_harness::TARGETS
                .iter()
                .any(|t| t.name == target),
            "fuzz/grown/{name} is not the archive of a fuzz target"
        );
    }
}
