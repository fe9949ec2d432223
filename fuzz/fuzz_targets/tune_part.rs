//! libFuzzer target `tune_part` (the harness of the same name in perceive_fuzz::TARGETS).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| perceive_fuzz::run("tune_part", data));
