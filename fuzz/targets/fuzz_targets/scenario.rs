#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| emergent_fuzz_harness::files::scenario(data));
