//! Any bytes: the manifest parser and checker return Ok or located diagnostics.
#![no_main]

mod inputs;

libfuzzer_sys::fuzz_target!(|data: &[u8]| inputs::manifest(data));
