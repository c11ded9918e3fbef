//! Any bytes: the MCAP reader loads typed tracks or refuses, never panics.
#![no_main]

mod inputs;

libfuzzer_sys::fuzz_target!(|data: &[u8]| inputs::mcap(data));
