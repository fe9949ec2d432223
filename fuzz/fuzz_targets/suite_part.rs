//! libFuzzer target `suite_part` (the harness of the same name in perceive_fuzz::TARGETS).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| perceive_fuzz::run("suite_part", data));
libfuzzer_sys::fuzz_mutator!(|data: &mut [u8], size: usize, max_size: usize, seed: u32| {
    perceive_fuzz::mutate("suite_part", data, size, max_size, seed)
});
