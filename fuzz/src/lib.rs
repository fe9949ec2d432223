//! The fuzz targets of all three crates under one name each, for the libFuzzer binaries.

use perceive::robustness::Target;

/// Every target: the core's, perceive-train's and perceive-eval's.
pub fn targets() -> impl Iterator<Item = &'static Target> {
    perceive::robustness::TARGETS
        .iter()
        .chain(perceive_train::fuzzing::TARGETS)
        .chain(perceive_eval::fuzzing::TARGETS)
}

/// Runs the target `name` on `data`; an unknown name is a bug of the binary, so it panics.
pub fn run(name: &str, data: &[u8]) {
    match targets().find(|t| t.name == name) {
        Some(target) => (target.run)(data),
        None => panic!("no fuzz target {name:?}"),
    }
}
