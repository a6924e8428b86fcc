#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| emergent_fuzz_harness::life_state_blob(data));
