//! The fuzz targets of all three crates under one name each, for the libFuzzer binaries.

use perceive_fuzz_harness::{Target, TARGETS};

/// The target `name`; an unknown name is a bug of the binary, so it panics.
fn target(name: &str) -> &'static Target {
    match TARGETS.iter().find(|t| t.name == name) {
        Some(target) => target,
        None => panic!("no fuzz target {name:?}"),
    }
}

/// Runs the target `name` on `data`.
pub fn run(name: &str, data: &[u8]) {
    (target(name).run)(data)
}

/// libFuzzer's custom mutator for the text targets (`fuzz_mutator!` in their binaries): three
/// times in four a structure-aware mutant of the input (`perceive_fuzz_harness::
/// structured_mutant`: values changed in a document that still parses), else, or when the
/// input does not parse or the mutant is too long, libFuzzer's own byte-level mutation (which
/// uses the dictionary).
pub fn mutate(name: &str, data: &mut [u8], size: usize, max_size: usize, seed: u32) -> usize {
    let structure = target(name).structure;
    if seed % 4 != 0 {
        if let Some(mutant) =
            perceive_fuzz_harness::structured_mutant(structure, &data[..size], u64::from(seed))
        {
            if mutant.len() <= max_size {
                data[..mutant.len()].copy_from_slice(&mutant);
                return mutant.len();
            }
        }
    }
    libfuzzer_sys::fuzzer_mutate(data, size, max_size)
}
