//! Any bytes: parsing FLL (and TOML) must return Ok or Err, never panic; an engine that
//! builds must evaluate without panicking.
#![no_main]

mod inputs;

libfuzzer_sys::fuzz_target!(|data: &[u8]| inputs::fll(data));
