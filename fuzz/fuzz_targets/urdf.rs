//! libFuzzer target `urdf` (the harness of the same name in perceive_fuzz::TARGETS).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| perceive_fuzz::run("urdf", data));
libfuzzer_sys::fuzz_mutator!(|data: &mut [u8], size: usize, max_size: usize, seed: u32| {
    perceive_fuzz::mutate("urdf", data, size, max_size, seed)
});
